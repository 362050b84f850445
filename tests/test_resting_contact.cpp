// A fiber that starts at rest on a wall under gravity, at every bond modulus (ContactSettings::
// min_normal_speed): with zero closing speed and zero overlap nothing but the bonds limited the
// step, and a soft fiber (E_b = 79 Pa: an explicit step of 6.5 ms) sank 0.2 mm into the floor in
// one step and blew up (kinetic energy 1e-2 J from nothing within 0.1 ms).
#include <gtest/gtest.h>

#include <string>

#include "app/case_file.hpp"
#include "app/model_builder.hpp"
#include "app/simulation.hpp"

namespace fiberdem {
namespace {

constexpr const char* kCase = R"(
[run]
duration = 2e-3
output_interval = 1e-4
gravity = [0.0, 0.0, -9.81]
[materials.resin]
density = 1180.0
youngs_modulus = 1e8
poisson_ratio = 0.3
restitution = 0.5
friction = 0.3
bond_damping = 0.1
[materials.steel]
density = 7850.0
youngs_modulus = 2.1e11
[[fibers]]
material = "resin"
radius = 1e-3
start = [-6e-3, 0.0, 1.0e-3]
end = [6e-3, 0.0, 1.0e-3]
elements = 4
[[fibers]]
material = "resin"
radius = 1e-3
start = [-6e-3, 0.0, 3.5e-3]
end = [6e-3, 0.0, 3.5e-3]
elements = 4
[[planes]]
name = "floor"
point = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]
material = "steel"
)";

class RestingContact : public ::testing::TestWithParam<std::tuple<std::string, double>> {};

TEST_P(RestingContact, SoftOrStiffFiberStaysOnTheFloor) {
  const auto& [method, bond_modulus] = GetParam();
  const CaseSpec spec =
      parse_case(kCase, "resting.toml",
                 {"integrator.method=" + method,
                  "materials.resin.bond_modulus=" + std::to_string(bond_modulus)});
  BuiltModel model = build_model(spec);
  const SimulationResult r = simulate(spec, model);
  ASSERT_FALSE(r.failed) << r.error;
  // The lower fiber rests on the floor: it sinks by the Hertz overlap under its weight (about
  // 1e-7 m), not by a step's worth of free fall; the upper fiber falls freely (20 um in the
  // 2 ms, 0.5 mm above the lower one).
  const double z0 = r.rows.back()[r.column("fiber0.tip.z")];
  EXPECT_NEAR(z0, 1e-3, 1e-6);
  EXPECT_LT(r.max_energy_imbalance, 0.05);
  // Kinetic energy: the upper fiber's free fall, 1/2 m (g t)^2 = 9.5e-9 J at the end.
  for (const auto& row : r.rows) EXPECT_LT(row[r.column("energy.kinetic")], 2e-8);
}

INSTANTIATE_TEST_SUITE_P(Methods, RestingContact,
                         ::testing::Combine(::testing::Values("explicit", "imex"),
                                            ::testing::Values(79.0, 1e3, 1e7, 7.9e9)));

}  // namespace
}  // namespace fiberdem
