#include "app/dry_run.hpp"

#include <fmt/format.h>
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <iostream>
#include <nlohmann/json.hpp>

#include "app/case_file.hpp"
#include "app/impact_recorder.hpp"
#include "app/impact_run.hpp"
#include "app/model_builder.hpp"
#include "app/packing.hpp"
#include "app/packing_file.hpp"
#include "app/simulation.hpp"
#include "app/spec_json.hpp"

namespace fiberdem {

using nlohmann::json;

namespace {

/// Peak resident size of this process, bytes.
double resident_bytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return 1024.0 * static_cast<double>(usage.ru_maxrss);  // Linux: kilobytes
}

json finite_or_null(double x) {
  return std::isfinite(x) ? json(x) : json(nullptr);
}

/// Advances a fresh integrator from the initial state: a few steps to set it up (the first
/// Newton matrix, the first contact list), then, timed, until 50 more steps or 2 s of wall time
/// have passed; returns the timed part {simulated s, wall s, steps}.
json trial(const BuiltModel& model, double duration) {
  using clock = std::chrono::steady_clock;
  DemSystem& sys = *model.system;
  const State initial = sys.initial_state();
  auto integrator = make_integrator(model.integrator, sys, initial, 0.0);
  double h = sys.critical_steps().min() * model.integrator.safety;
  if (sys.has_explicit_forces()) h = std::min(h, sys.explicit_step_limit(initial));
  if (!std::isfinite(h) || h <= 0.0) h = duration / 1000.0;
  const double t0 = std::min(0.5 * duration, 5.0 * h);
  integrator->advance_to(t0);
  const std::int64_t steps0 = integrator->stats().steps;
  double t = t0;
  const auto start = clock::now();
  double wall = 0.0;
  do {
    t = std::min(duration, t + std::max(5.0 * h, t - t0));
    integrator->advance_to(t);
    wall = std::chrono::duration<double>(clock::now() - start).count();
  } while (t < duration && wall < 2.0 && integrator->stats().steps - steps0 < 50);
  return {{"simulated_s", t - t0}, {"wall_s", wall}, {"steps", integrator->stats().steps - steps0}};
}

}  // namespace

int dry_run_command(const RunCommandOptions& options) {
  json out;
  try {
    const CaseSpec spec = read_case_file(options.case_path, options.overrides);
    out["case"] = case_json(spec);
    BuiltModel model;
    CaseSpec run_case = spec;
    bool have_model = true;
    if (spec.impact) {
      if (spec.bed) {
        const Packing packing = read_packing_file(spec.bed->file);
        check_packing_inputs(packing, spec, spec.bed->file);
        model = build_impact_model(spec, packing, run_case);
      } else {
        have_model = false;
        const PackingSpec& p = *spec.packing;
        out["packing"] = {
            {"fibers", p.count},
            {"elements", static_cast<long long>(p.count) * p.elements_per_fiber},
            {"note", fmt::format("the run packs first (no [bed] file): up to {} s of settling per "
                                 "stage, not estimated; `fiberdem pack` makes the bed once",
                                 p.max_time)}};
      }
    } else {
      model = build_model(spec);
    }
    if (have_model) {
      const DemSystem& sys = *model.system;
      make_integrator(model.integrator, *model.system, sys.initial_state());  // validates
      const CriticalSteps c = sys.critical_steps();
      out["model"] = {
          {"bodies", sys.body_count()},
          {"bonds", sys.bonds().size()},
          {"fibers", sys.fibers().size()},
          {"contacts", model.contacts != nullptr},
          {"critical_step_bond_s", finite_or_null(c.bond)},
          {"contact_step_limit_s",
           finite_or_null(sys.has_explicit_forces() ? sys.explicit_step_limit(sys.initial_state())
                                                    : CriticalSteps::none)}};
      const double interval = spec.run.output_interval;
      const double samples = std::ceil(spec.run.duration / interval) + 1.0;
      std::size_t columns = timeseries_columns(model).size();
      if (spec.impact) columns += ImpactRecorder(model, 0.0, spec.impact->layers).columns().size();
      const json t = trial(model, spec.run.duration);
      const double rate = t["wall_s"].get<double>() / t["simulated_s"].get<double>();
      const double steps_rate = t["steps"].get<double>() / t["simulated_s"].get<double>();
      out["estimate"] = {
          {"memory_bytes", resident_bytes() + 2.0 * 8.0 * samples * static_cast<double>(columns)},
          {"samples", samples},
          {"wall_s", rate * spec.run.duration},
          {"steps", steps_rate * spec.run.duration},
          {"trial", t},
          {"threads", std::getenv("OMP_NUM_THREADS") ? std::getenv("OMP_NUM_THREADS") : "default"}};
    }
  } catch (const std::exception& e) {
    std::cerr << "fiberdem: error: " << e.what() << '\n';
    return 1;
  }
  std::cout << out.dump(2) << '\n';
  if (!options.quiet && out.contains("estimate")) {
    const json& e = out["estimate"];
    std::cerr << fmt::format(
        "[fiberdem] dry run: {} bodies; about {:.3g} steps and {:.3g} s of wall time (from a "
        "trial of {} steps), {:.3g} MB of memory; nothing was written\n",
        out["model"]["bodies"].get<std::size_t>(), e["steps"].get<double>(),
        e["wall_s"].get<double>(), e["trial"]["steps"].get<long long>(),
        e["memory_bytes"].get<double>() / 1e6);
  }
  return 0;
}

}  // namespace fiberdem
