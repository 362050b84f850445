// A run that blows up must not exit 0 (issue #6, item 5): simulate() stops as failed once
// energy.balance exceeds run.energy_tolerance times the run's energy scale (app/simulation.hpp),
// names the time and the body with the largest kinetic energy, and keeps the last good sample
// for the checkpoint; `fiberdem run` then exits 2 as for any failed result. Today's code runs
// these blow-ups to the end (failed = false).
//
// The blow-up is an energy source the ledger does not know of: an "explicit force model" that
// pushes one fiber element along its own velocity (negative damping, F = +gamma m v), so its
// kinetic energy grows as exp(2 gamma t) under every method. That needs no unstable step (whose
// explicit `dt` is being made an error elsewhere) and blows up the same way for all four methods.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include <fmt/format.h>

#include "app/case_file.hpp"
#include "app/model_builder.hpp"
#include "app/run_output.hpp"
#include "app/simulation.hpp"

namespace fiberdem {
namespace {

const std::vector<std::string> kMethods = {"explicit", "cvode", "ida", "arkode"};
constexpr double kGamma = 400.0;  ///< 1/s, growth rate of the driven element's speed

/// F = +gamma m v on one body; reports neither power nor energy.
class EnergySource final : public ExplicitForceModel {
 public:
  EnergySource(int body, double mass, double gamma) : body_(body), mass_(mass), gamma_(gamma) {}
  void add_forces(double, const State& s, Forces& out) const override {
    out.force[static_cast<std::size_t>(body_)] +=
        gamma_ * mass_ * s.v[static_cast<std::size_t>(body_)];
  }
  void commit_step(double, double, const State&) override {}
  double step_limit(const State&) const override { return CriticalSteps::none; }
  double elastic_energy(const State&) const override { return 0.0; }

 private:
  int body_;
  double mass_, gamma_;
};

/// A free, very soft 5-element fiber drifting sideways at 0.1 m/s, no gravity, no walls.
const std::string kDriftingFiber = R"(
[run]
duration = 0.02
output_interval = 1e-4
[materials.soft]
density = 1000.0
youngs_modulus = 1e2
bond_damping = 0.1
[[fibers]]
material = "soft"
radius = 5e-4
start = [0.0, 0.0, 0.0]
end = [0.01, 0.0, 0.0]
elements = 5
velocity = [0.0, 0.1, 0.0]
)";

TEST(BlowupStop, AnUnaccountedEnergySourceStopsTheRunNamingTimeAndBody) {
  for (const std::string& method : kMethods) {
    SCOPED_TRACE(method);
    const CaseSpec spec = parse_case(kDriftingFiber, "drift.toml", {"integrator.method=" + method});
    BuiltModel model = build_model(spec);
    ASSERT_EQ(model.contacts, nullptr);  // nothing else uses the explicit slot
    const int driven = model.system->fibers()[0].first_body + 2;
    const double mass = model.system->inertia()[static_cast<std::size_t>(driven)].mass;
    model.system->set_explicit_model(std::make_unique<EnergySource>(driven, mass, kGamma));

    const SimulationResult r = simulate(spec, model);
    std::printf("%s: %s\n", method.c_str(), r.error.c_str());
    ASSERT_TRUE(r.failed);
    // The driven element's kinetic energy grows as exp(800 t) (the soft bonds pass little of it
    // on): the balance passes half the scale within a few samples, long before anything is
    // non-finite.
    EXPECT_LT(r.final_time, 5e-3);
    EXPECT_NE(r.error.find("energy balance"), std::string::npos);
    EXPECT_NE(r.error.find("exceeds 0.5 x energy scale"), std::string::npos);
    EXPECT_NE(r.error.find(fmt::format("at t = {:.9g} s", r.final_time)), std::string::npos);
    EXPECT_NE(r.error.find("largest kinetic energy in fiber 0 element 2"), std::string::npos);
    // The failing sample is in the time series; the checkpoint is the last periodic one: with
    // none written, the start.
    EXPECT_DOUBLE_EQ(r.rows.back()[0], r.final_time);
    EXPECT_EQ(r.checkpoint_time, 0.0);
    EXPECT_EQ(r.checkpoint.reason, "failed");
    EXPECT_GT(r.max_energy_imbalance, spec.run.energy_tolerance);
  }
}

TEST(BlowupStop, WithCheckpointsAtEverySampleTheCheckpointIsTheLastGoodSample) {
  const CaseSpec spec = parse_case(kDriftingFiber, "drift.toml", {"integrator.method=cvode"});
  BuiltModel model = build_model(spec);
  const int driven = model.system->fibers()[0].first_body + 2;
  const double mass = model.system->inertia()[static_cast<std::size_t>(driven)].mass;
  model.system->set_explicit_model(std::make_unique<EnergySource>(driven, mass, kGamma));
  const auto file = std::filesystem::temp_directory_path() / "fiberdem_blowup_checkpoint.json";
  RunOptions options;
  options.checkpoint_file = file;
  options.checkpoint_interval = 0.0;
  const SimulationResult r = simulate(spec, model, options);
  ASSERT_TRUE(r.failed);
  EXPECT_NEAR(r.checkpoint_time, r.final_time - 1e-4, 1e-12);
  ASSERT_EQ(r.checkpoint.rows.size() + 1, r.rows.size());
  // The file written at that sample is the checkpoint the run leaves.
  const RunCheckpoint written = read_checkpoint_file(file);
  std::filesystem::remove(file);
  EXPECT_EQ(written.time, r.checkpoint_time);
  EXPECT_EQ(written.rows, r.checkpoint.rows);
  const auto d = static_cast<std::size_t>(driven);
  EXPECT_EQ(written.integrator.state.v[d], r.checkpoint.integrator.state.v[d]);
  EXPECT_LT(written.integrator.state.v[d].norm(), r.final_state.v[d].norm());
}

/// The drifting fiber with the energy source (or sink, gamma < 0), run by cvode.
SimulationResult driven_run(double gamma, const std::vector<std::string>& overrides = {}) {
  std::vector<std::string> o{"integrator.method=cvode"};
  o.insert(o.end(), overrides.begin(), overrides.end());
  const CaseSpec spec = parse_case(kDriftingFiber, "drift.toml", o);
  BuiltModel model = build_model(spec);
  const int driven = model.system->fibers()[0].first_body + 2;
  const double mass = model.system->inertia()[static_cast<std::size_t>(driven)].mass;
  model.system->set_explicit_model(std::make_unique<EnergySource>(driven, mass, gamma));
  return simulate(spec, model);
}

TEST(BlowupStop, ALooserToleranceLetsTheSameRunGoFurther) {
  const SimulationResult strict = driven_run(kGamma, {"run.energy_tolerance=0.1"});
  const SimulationResult loose = driven_run(kGamma, {"run.energy_tolerance=0.9"});
  ASSERT_TRUE(strict.failed);
  ASSERT_TRUE(loose.failed);
  EXPECT_NE(strict.error.find("exceeds 0.1 x energy scale"), std::string::npos);
  EXPECT_NE(loose.error.find("exceeds 0.9 x energy scale"), std::string::npos);
  EXPECT_LT(strict.final_time, driven_run(kGamma).final_time);  // default 0.5
  EXPECT_GT(loose.final_time, driven_run(kGamma).final_time);
}

// An unrecorded loss (here an unreported damper; in practice BDF's numerical damping of
// undamped modes) is an accuracy matter, not a blow-up: it does not stop the run.
TEST(BlowupStop, LostEnergyDoesNotStopTheRun) {
  const SimulationResult r = driven_run(-kGamma, {"run.energy_tolerance=0.05"});
  EXPECT_FALSE(r.failed) << r.error;
  EXPECT_LT(r.series("energy.balance").back(), -0.2 * r.energy_scale);
  EXPECT_GT(r.max_energy_imbalance, 0.2);  // reported all the same
}

// The shipped cases (shortened) under every method stay far below the bound.
TEST(BlowupStop, NormalRunsDoNotTripIt) {
  const std::string dir = FIBERDEM_SOURCE_DIR "/cases/";
  for (const auto& [name, duration] : std::vector<std::pair<std::string, std::string>>{
           {"cantilever", "0.02"}, {"sphere_impact", "2e-4"}}) {
    for (const std::string& method : kMethods) {
      SCOPED_TRACE(name + " " + method);
      const CaseSpec spec = read_case_file(
          dir + name + ".toml", {"integrator.method=" + method, "run.duration=" + duration});
      BuiltModel model = build_model(spec);
      const SimulationResult r = simulate(spec, model);
      std::printf("%s %s: max |balance| / E_s = %.3g (E_s = %.3g J)\n", name.c_str(),
                  method.c_str(), r.max_energy_imbalance, r.energy_scale);
      EXPECT_FALSE(r.failed) << r.error;
      EXPECT_LT(r.max_energy_imbalance, 0.3 * spec.run.energy_tolerance);
    }
  }
}

TEST(BlowupStop, BodiesAreNamedAsTheCaseFileNamesThem) {
  const CaseSpec spec = read_case_file(FIBERDEM_SOURCE_DIR "/cases/impact_demo.toml");
  const BuiltModel model = build_model(spec);
  const DemSystem& sys = *model.system;
  EXPECT_EQ(body_label(model, static_cast<std::size_t>(sys.fibers()[1].first_body + 3)),
            "fiber 1 element 3");
  EXPECT_EQ(body_label(model, static_cast<std::size_t>(model.sphere_bodies[0])), "sphere 0");
  EXPECT_EQ(body_label(model, sys.body_count() - 1), "plane 'top'");  // the one plate
}

TEST(BlowupStop, EnergyToleranceKey) {
  const std::string head = "[run]\nduration = 1\n";
  EXPECT_DOUBLE_EQ(parse_case(head, "c.toml").run.energy_tolerance, 0.5);
  EXPECT_DOUBLE_EQ(parse_case(head + "energy_tolerance = 0.02\n", "c.toml").run.energy_tolerance,
                   0.02);
  const auto error_of = [&](const std::string& text) -> std::string {
    try {
      parse_case(text, "c.toml");
    } catch (const CaseError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(error_of(head + "energy_tolerance = 0\n"),
            "c.toml:3: run.energy_tolerance: must be > 0 (got 0)");
  EXPECT_EQ(error_of(head + "energy_tolerance = \"loose\"\n"),
            "c.toml:3: run.energy_tolerance: expected a number, got a string");
  EXPECT_NE(error_of(head + "energy_tolerence = 0.2\n").find("did you mean 'energy_tolerance'?"),
            std::string::npos);
}

}  // namespace
}  // namespace fiberdem
