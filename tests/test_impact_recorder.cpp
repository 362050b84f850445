// ImpactRecorder (app/impact_recorder.hpp): the plate forces and the layer sums of an impact on
// the tiny packed bed of test_packing.cpp.
#include "app/impact_recorder.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "app/bed_case.hpp"
#include "app/model_builder.hpp"
#include "app/packing.hpp"
#include "app/simulation.hpp"

namespace fiberdem::test {

// Defined in test_packing.cpp: the tiny packing case and its packing, made once per process.
CaseSpec tiny_packing_case(const std::vector<std::string>& overrides);
const Packing& tiny_packing();

namespace {

/// Kinetic energy (J) of the fiber elements of a bed model at s.
double fiber_kinetic_energy(const DemSystem& sys, const State& s) {
  double k = 0.0;
  for (const FiberRecord& f : sys.fibers())
    for (int e = 0; e < f.elements; ++e) {
      const auto b = static_cast<std::size_t>(f.first_body + e);
      const BodyInertia& in = sys.inertia()[b];
      k += 0.5 * in.mass * s.v[b].squaredNorm() +
           0.5 * s.w[b].dot(world_inertia(s.q[b], in.moments) * s.w[b]);
    }
  return k;
}

struct LayerRow {
  double t = 0.0;
  int layer = 0;
  double z_bottom = 0.0, z_top = 0.0, F_c = 0.0, K = 0.0, U = 0.0, dF_c = 0.0, dK = 0.0, dU = 0.0;
};

std::vector<LayerRow> read_layers(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "t,layer,z_bottom,z_top,F_c,K,U,dF_c,dK,dU");
  std::vector<LayerRow> rows;
  while (std::getline(in, line)) {
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream ss(line);
    LayerRow r;
    ss >> r.t >> r.layer >> r.z_bottom >> r.z_top >> r.F_c >> r.K >> r.U >> r.dF_c >> r.dK >> r.dU;
    EXPECT_TRUE(ss && ss.eof()) << line;
    rows.push_back(r);
  }
  return rows;
}

}  // namespace

TEST(ImpactRecorder, LayerSumsAreTheTotals) {
  CaseSpec spec = tiny_packing_case({});
  spec.run.duration = 1.5e-3;  // the ball (0.1 mm above the plate at 0.4 m/s) hits at 0.25 ms
  spec.run.output_interval = 5e-5;
  const Packing& packing = tiny_packing();
  const int layers = 20;

  // The impact scene, as app/impact_run.cpp builds it.
  const CaseSpec run_case = bed_case(spec, packing, true);
  BuiltModel model = build_model(run_case);
  model.record_fiber_tips = false;
  model.plane_targets.clear();
  apply_packing(packing, model);
  ImpactRecorder recorder(model, packing.floor_z, layers);
  ASSERT_TRUE(packing.plate);
  EXPECT_DOUBLE_EQ(recorder.height(), packing.plate->z - packing.floor_z);

  std::vector<double> fiber_kinetic;  // at each sample, from its state
  RunOptions run;
  run.extra_columns = recorder.columns();
  run.extra_sample = [&](const State& s, double t) { return recorder.sample(s, t); };
  run.on_output = [&](const State& s, double, int) {
    fiber_kinetic.push_back(fiber_kinetic_energy(*model.system, s));
  };
  const SimulationResult result = simulate(run_case, model, run);
  ASSERT_FALSE(result.failed) << result.error;
  const std::size_t samples = result.rows.size();
  ASSERT_EQ(fiber_kinetic.size(), samples);
  EXPECT_DOUBLE_EQ(fiber_kinetic.back(), fiber_kinetic_energy(*model.system, result.final_state));

  EXPECT_LT(recorder.layer_sum_mismatch(), 1e-12);

  const auto dir = std::filesystem::temp_directory_path() /
                   fmt::format("fiberdem_ImpactRecorder_layers_{}", ::getpid());
  std::filesystem::create_directories(dir);
  recorder.write_layers_csv(dir / "layers.csv");
  const std::vector<LayerRow> rows = read_layers(dir / "layers.csv");
  std::filesystem::remove_all(dir);
  ASSERT_EQ(rows.size(), layers * samples);

  const std::vector<double> t = result.series("t");
  const std::vector<double> bond = result.series("energy.bond");
  const double H = recorder.height();
  // The CSV holds 9 significant digits: sums of non-negative terms agree to ~1e-9 relative.
  const double rel = 1e-8;
  double force0 = 0.0, largest_change = 0.0;  // N: sum of F_c at t = 0, largest |dF_c| sum
  for (std::size_t k = 0; k < samples; ++k) {
    double change = 0.0;
    double K = 0.0, U = 0.0;
    for (int l = 0; l < layers; ++l) {
      const LayerRow& r = rows[k * layers + static_cast<std::size_t>(l)];
      ASSERT_EQ(r.layer, l);
      EXPECT_NEAR(r.t, t[k], 1e-8 * std::abs(t[k]) + 1e-15);
      EXPECT_NEAR(r.z_bottom, packing.floor_z + l * H / layers, 1e-8 * H);
      EXPECT_NEAR(r.z_top, packing.floor_z + (l + 1) * H / layers, 1e-8 * H);
      EXPECT_GE(r.F_c, 0.0);
      EXPECT_GE(r.K, 0.0);
      EXPECT_GE(r.U, 0.0);
      if (k == 0) {
        EXPECT_EQ(r.dF_c, 0.0);
        EXPECT_EQ(r.dK, 0.0);
        EXPECT_EQ(r.dU, 0.0);
      }
      if (k == 0) force0 += r.F_c;
      // (each of the three numbers is rounded to 9 digits of its own size)
      const double f0 = rows[static_cast<std::size_t>(l)].F_c;
      EXPECT_NEAR(r.dF_c, r.F_c - f0, rel * (r.F_c + f0) + 1e-12);
      change += std::abs(r.dF_c);
      K += r.K;
      U += r.U;
    }
    largest_change = std::max(largest_change, change);
    EXPECT_NEAR(K, fiber_kinetic[k], rel * fiber_kinetic[k] + 1e-300) << "sample " << k;
    EXPECT_NEAR(U, bond[k], rel * bond[k] + 1e-300) << "sample " << k;
  }

  // The bed carries the plate at t = 0; the floor carries the whole weight but the container's
  // friction share (packing report).
  const double g = model.system->gravity().norm();
  const double plate_weight = packing.plate->mass * g;
  const double source0 = result.series("plane.source.force").front();
  const double receiver0 = result.series("plane.receiver.force").front();
  EXPECT_NEAR(source0, plate_weight, 0.03 * plate_weight);
  const nlohmann::json& support = packing.report.at("support");
  const double weight = support.at("weight_N").get<double>();
  const double container = support.at("container_vertical_force_N").get<double>();
  double fiber_mass = 0.0;
  for (const FiberRecord& f : model.system->fibers())
    for (int e = 0; e < f.elements; ++e)
      fiber_mass += model.system->inertia()[static_cast<std::size_t>(f.first_body + e)].mass;
  EXPECT_NEAR(weight, fiber_mass * g + plate_weight, 1e-12 * weight);
  EXPECT_NEAR(receiver0 + container, weight, 0.03 * weight);
  EXPECT_NEAR(receiver0, support.at("floor_force_N").get<double>(), 1e-6 * weight);
  EXPECT_GT(receiver0, 0.5 * weight) << "the floor should carry most of a shallow bed";

  // The ball did hit, and the impact shows in the layers.
  const std::vector<double> ball = result.series("ball.force");
  EXPECT_GT(*std::max_element(ball.begin(), ball.end()), plate_weight);
  EXPECT_GT(*std::max_element(fiber_kinetic.begin(), fiber_kinetic.end()),
            100.0 * fiber_kinetic.front());
  EXPECT_GT(force0, 0.0);
  EXPECT_GT(largest_change, 0.1 * force0) << "the impact should change the fiber contact forces";
  std::cout << fmt::format(
      "source(0) {:.4g} N (plate {:.4g} N), receiver(0) {:.4g} N + container {:.4g} N vs weight "
      "{:.4g} N; peak ball force {:.4g} N; {} samples, {} steps, {:.2f} s wall\n",
      source0, plate_weight, receiver0, container, weight,
      *std::max_element(ball.begin(), ball.end()), samples, result.stats.steps, result.wall_time);
}

}  // namespace fiberdem::test
