/// The restitution benchmark: the damped normal impact of a steel ball on a steel plane over
/// two decades of impact speed, against the input coefficient of restitution.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "verification/contact_suite.hpp"

namespace fiberdem::verification::contact_suite {

void restitution(const Grid& grid, Runner& runner) {
  const std::string name = "restitution";
  runner.report().add_note(
      name,
      "The steel ball (R 2 cm, rho 7800, E 200 GPa) on a fixed steel plane with the ball's "
      "restitution e (the plane has e = 1; mixing takes the minimum), no friction, no gravity, at "
      "impact speeds over two decades. Achieved e = |v_out/v_in| from an unsampled run (a single "
      "output at the end: default steps), asserted within 0.01 (absolute) of the input. The law "
      "clamps the total normal force at zero and calibrates the Tsuji coefficient for the clamp, "
      "so e should not depend on the speed.");
  struct Job {
    double e, v;
    std::string method;
  };
  std::vector<Job> jobs;
  for (double e : grid.params)
    for (double v : grid.moduli)
      for (const std::string& m : grid.methods) jobs.push_back({e, v, m});
  std::map<std::tuple<double, std::string>, std::vector<std::pair<double, double>>> achieved;
  std::mutex mutex;
  runner.for_each(jobs.size(), [&](std::size_t i) {
    const Job& j = jobs[i];
    Mat ball = kSteel;
    ball.e = j.e;
    Mat plane = kSteel;
    plane.name = "steel_plane";
    Scenario sc = sphere_plane(fmt::format("e={} v={} m/s", trimmed(j.e), trimmed(j.v)), ball,
                               plane, 0.02, j.v);
    const ImpactRun run = run_scenario(sc, j.method, false, default_duration(sc));
    const double e = normal_velocity(sc, run.result.final_state) / j.v;
    const RunKey key = key_of(name, sc, j.method);
    Check c = make_check(key, "achieved e", e, j.e, e - j.e, kRestitutionTolerance);
    c.note = fmt::format("{} steps", run.result.stats.steps);
    {
      std::lock_guard lock(mutex);
      achieved[{j.e, j.method}].emplace_back(j.v, e);
    }
    finish(runner, key, run.result, sc.ref.duration(), {c});
  });
  // Curve: achieved e against speed, one series per (e, method).
  Curve c;
  c.name = name;
  c.x_label = "log10(impact speed / (m/s))";
  std::vector<double> speeds = grid.moduli;
  std::sort(speeds.begin(), speeds.end());
  for (double v : speeds) c.x.push_back(std::log10(v));
  for (auto& [k, pts] : achieved) {
    c.series.push_back(fmt::format("e={} {}", trimmed(std::get<0>(k)), std::get<1>(k)));
    std::vector<double> y(c.x.size(), kNaN);
    for (const auto& [v, e] : pts)
      y[static_cast<std::size_t>(std::find(speeds.begin(), speeds.end(), v) - speeds.begin())] = e;
    c.y.push_back(y);
  }
  runner.report().add_curve(c);
}

}  // namespace fiberdem::verification::contact_suite
