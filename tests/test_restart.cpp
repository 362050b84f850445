// Restart equivalence (issue #11): a run stopped at an output sample and continued from its
// checkpoint (written to a file and read back) reproduces the uninterrupted run: bit for bit for
// explicit, to the integrator's tolerance for the others. The case has every kind of contact
// history a bed has (fiber-fiber, fiber-floor, fiber-wall, with friction) and the contacts are
// active at the checkpoint.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "app/case_file.hpp"
#include "app/checkpoint.hpp"
#include "app/model_builder.hpp"
#include "app/simulation.hpp"
#include "tests/falling_fibers.hpp"

namespace fiberdem {
namespace {

using test::kFallingFibers;

struct Runs {
  SimulationResult full, first, continued;
  RunCheckpoint checkpoint;
};

/// imex with its bonds implicit in every step (its soft-bond steps here would be explicit ones,
/// which continue bit for bit as `explicit` does).
Runs stop_and_continue(const std::string& method, int stop_after_samples) {
  const CaseSpec spec =
      parse_case(kFallingFibers, "falling.toml",
                 {"integrator.method=" + method, "integrator.implicit_bonds=\"always\""});
  Runs r;
  {
    BuiltModel model = build_model(spec);
    r.full = simulate(spec, model);
  }
  {
    BuiltModel model = build_model(spec);
    RunOptions options;
    int samples = 0;
    options.stop_requested = [&] { return ++samples == stop_after_samples; };
    r.first = simulate(spec, model, options);
  }
  const auto file =
      std::filesystem::temp_directory_path() / ("fiberdem_restart_" + method + "_checkpoint.json");
  write_checkpoint_file(file, r.first.checkpoint);
  r.checkpoint = read_checkpoint_file(file);
  std::filesystem::remove(file);
  BuiltModel model = build_model(spec);
  RunOptions options;
  options.restart = &r.checkpoint;
  r.continued = simulate(spec, model, options);
  return r;
}

TEST(Restart, ExplicitContinuesBitForBit) {
  const Runs r = stop_and_continue("explicit", 12);
  ASSERT_FALSE(r.full.failed) << r.full.error;
  ASSERT_TRUE(r.first.interrupted);
  EXPECT_EQ(r.checkpoint.reason, "interrupted");
  EXPECT_EQ(r.checkpoint.next_frame, 13);
  EXPECT_GT(r.checkpoint.contacts.size(), 3u) << "the checkpoint should carry contact history";
  ASSERT_FALSE(r.continued.failed) << r.continued.error;
  ASSERT_EQ(r.continued.rows.size(), r.full.rows.size());
  for (std::size_t k = 0; k < r.full.rows.size(); ++k)
    ASSERT_EQ(r.continued.rows[k], r.full.rows[k]) << "row " << k;
  EXPECT_EQ(r.continued.stats.steps, r.full.stats.steps);
  EXPECT_EQ(r.continued.final_state.x, r.full.final_state.x);
  EXPECT_EQ(r.continued.max_energy_imbalance, r.full.max_energy_imbalance);
}

/// Largest difference of a column between two runs over the largest magnitude in it.
double relative_column_difference(const SimulationResult& a, const SimulationResult& b,
                                  std::size_t column) {
  double diff = 0.0, scale = 0.0;
  for (std::size_t k = 0; k < a.rows.size(); ++k) {
    diff = std::max(diff, std::abs(a.rows[k][column] - b.rows[k][column]));
    scale = std::max(scale, std::abs(a.rows[k][column]));
  }
  return scale > 0.0 ? diff / scale : diff;
}

class RestartToTolerance : public ::testing::TestWithParam<std::string> {};

TEST_P(RestartToTolerance, ContinuesWithinTheIntegratorTolerance) {
  const std::string method = GetParam();
  const Runs r = stop_and_continue(method, 12);
  ASSERT_FALSE(r.full.failed) << r.full.error;
  ASSERT_TRUE(r.first.interrupted);
  EXPECT_GT(r.checkpoint.contacts.size(), 3u);
  ASSERT_FALSE(r.continued.failed) << r.continued.error;
  ASSERT_EQ(r.continued.rows.size(), r.full.rows.size());
  // Up to the checkpoint the rows are the checkpoint's own: identical.
  for (int k = 0; k < r.checkpoint.next_frame; ++k)
    ASSERT_EQ(r.continued.rows[static_cast<std::size_t>(k)],
              r.full.rows[static_cast<std::size_t>(k)]);
  // After it, they follow the uninterrupted run to the tolerance's order (rtol = 1e-6 of the
  // case), amplified by the collisions still going on. The bouncing fibers are chaotic: at the
  // same rtol the methods' tips differ from each other by 0.1 to 0.8 of their range by the end,
  // and the restart's perturbation grows from 1e-8 .. 9e-5 in the first 1.2 ms (three samples)
  // to 6e-7 .. 1.3e-3 at the end (imex, arkode, cvode, ida). So the tips are held to 2e-4 over
  // those first samples (a tangential contact history 10 % off gives 1.4e-4 .. 2.1e-4 there) and
  // to 3e-3 over the run.
  double worst_tip = 0.0, worst_other = 0.0, early_tip = 0.0;
  const auto early_end = static_cast<std::size_t>(r.checkpoint.next_frame + 3);
  for (std::size_t c = 1; c < r.full.columns.size(); ++c) {
    const std::string& name = r.full.columns[c];
    if (name == "energy.balance") continue;  // the error itself, not a solution component
    const double d = relative_column_difference(r.full, r.continued, c);
    std::printf("%s: %s differs by %.3g\n", method.c_str(), name.c_str(), d);
    const bool tip = name.find(".tip.") != std::string::npos;
    (tip ? worst_tip : worst_other) = std::max(d, tip ? worst_tip : worst_other);
    if (!tip) continue;
    double scale = 0.0, early = 0.0;
    for (std::size_t k = 0; k < r.full.rows.size(); ++k) {
      scale = std::max(scale, std::abs(r.full.rows[k][c]));
      if (k < early_end)
        early = std::max(early, std::abs(r.full.rows[k][c] - r.continued.rows[k][c]));
    }
    early_tip = std::max(early_tip, early / scale);
  }
  EXPECT_LT(early_tip, 2e-4);
  EXPECT_LT(worst_tip, 3e-3);
  EXPECT_LT(worst_other, 1e-2);
  EXPECT_GT(worst_tip, 0.0) << "a method that restarts its history cannot be bit for bit";
  EXPECT_GT(r.continued.stats.steps, r.checkpoint.stats.steps);
}

INSTANTIATE_TEST_SUITE_P(Methods, RestartToTolerance,
                         ::testing::Values("imex", "cvode", "ida", "arkode"));

TEST(Restart, ACheckpointOfAFinishedRunContinuesALongerRun) {
  const CaseSpec spec = parse_case(kFallingFibers, "falling.toml", {"integrator.method=explicit"});
  const CaseSpec shorter = parse_case(kFallingFibers, "falling.toml",
                                      {"integrator.method=explicit", "run.duration=0.006"});
  SimulationResult full, first;
  {
    BuiltModel model = build_model(spec);
    full = simulate(spec, model);
  }
  {
    BuiltModel model = build_model(shorter);
    first = simulate(shorter, model);
  }
  ASSERT_EQ(first.checkpoint.reason, "final");
  BuiltModel model = build_model(spec);
  RunOptions options;
  options.restart = &first.checkpoint;
  const SimulationResult continued = simulate(spec, model, options);
  EXPECT_EQ(continued.rows, full.rows);
  // Nothing left to run is an error, not a silent copy.
  BuiltModel again = build_model(shorter);
  EXPECT_THROW(simulate(shorter, again, options), std::runtime_error);
}

TEST(Restart, ACheckpointThatDoesNotFitTheModelIsRefused) {
  const CaseSpec spec = parse_case(kFallingFibers, "falling.toml", {"integrator.method=explicit"});
  SimulationResult first;
  {
    BuiltModel model = build_model(spec);
    RunOptions options;
    int samples = 0;
    options.stop_requested = [&] { return ++samples == 5; };
    first = simulate(spec, model, options);
  }
  // Another method: its integrator state is explicit's.
  {
    const CaseSpec imex = parse_case(kFallingFibers, "falling.toml", {"integrator.method=imex"});
    BuiltModel model = build_model(imex);
    RunOptions options;
    options.restart = &first.checkpoint;
    EXPECT_THROW(simulate(imex, model, options), std::invalid_argument);
  }
  // Another bed: fewer bodies.
  {
    RunCheckpoint c = first.checkpoint;
    c.integrator.state = State(3);
    BuiltModel model = build_model(spec);
    RunOptions options;
    options.restart = &c;
    EXPECT_THROW(simulate(spec, model, options), std::runtime_error);
  }
  // The inputs: another contact modulus is another run; another rtol is allowed.
  nlohmann::json inputs = first.checkpoint.inputs;
  inputs["integrator"]["rtol"] = 1e-3;
  EXPECT_NO_THROW(check_restart_inputs(first.checkpoint, inputs, "c.json"));
  inputs["materials"]["fiber"]["youngs_modulus"] = 2e7;
  try {
    check_restart_inputs(first.checkpoint, inputs, "c.json");
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("inputs.materials.fiber.youngs_modulus"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace fiberdem
