// `fiberdem pack` (app/packing.hpp): a tiny bed, packed once per test process and shared with
// test_impact_recorder.cpp, checked for reproducibility, overlaps, rest, the packing file, the
// input check, the report and the failure modes.
#include "app/packing.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numbers>
#include <string>
#include <vector>

#include "app/bed_case.hpp"
#include "app/case_file.hpp"
#include "app/model_builder.hpp"
#include "app/packing_file.hpp"
#include "app/packing_metrics.hpp"
#include "app/simulation.hpp"
#include "contact/closest_points.hpp"

namespace fiberdem::test {

// 10 soft fibers (AR 4, d = 2 mm, 2 elements) in a 12 mm container, the source plate on top and
// an [impact] ball for test_impact_recorder.cpp. Soft contacts and bonds (1e7 Pa) keep the steps
// large; settle_damping 50/s brings it to rest in 0.22 s simulated (fibers, then plate), ~2 s
// wall in a Release build.
const std::string kTinyPackingCase = R"([run]
duration = 2e-3
output_interval = 1e-4
gravity = [0.0, 0.0, -9.81]
seed = 3

[integrator]
method = "imex"
# The default rtol (1e-4). Before imex took its first Newton correction at face value, seeds
# 4 and 8 of this bed blew up while settling (kinetic energy 0.6 J and 0.02 J against 5e-4 J
# from the fall).


[materials.resin]
density = 1180.0
youngs_modulus = 1e7
bond_modulus = 1e7
poisson_ratio = 0.3
restitution = 0.5
friction = 0.3
bond_damping = 0.1

[materials.steel]
density = 7850.0
youngs_modulus = 2.1e11
poisson_ratio = 0.3
restitution = 0.9
friction = 0.3

[packing]
container_radius = 6e-3
height = 0.02
aspect_ratio = 4.0
fiber_diameter = 2e-3
count = 10
elements_per_fiber = 2
material = "resin"
plate_mass = 0.002
settle_damping = 50.0
max_time = 0.5

[impact]
ball_diameter = 0.01
ball_speed = 0.4
ball_material = "steel"
layers = 20
)";

CaseSpec tiny_packing_case(const std::vector<std::string>& overrides) {
  return parse_case(kTinyPackingCase, "tiny_packing.toml", overrides);
}

/// The tiny case's packing, made once per process (also used by test_impact_recorder.cpp).
const Packing& tiny_packing() {
  static const Packing packing = [] {
    const auto t0 = std::chrono::steady_clock::now();
    Packing p = make_packing(tiny_packing_case({}), nullptr);
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::cout << fmt::format("[tiny packing] made in {:.2f} s wall, {:.3g} s simulated\n", wall,
                             p.time);
    return p;
  }();
  return packing;
}

namespace {

bool same_bits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}
bool same_bits(const Vec3& a, const Vec3& b) {
  return same_bits(a.x(), b.x()) && same_bits(a.y(), b.y()) && same_bits(a.z(), b.z());
}
bool same_bits(const Quat& a, const Quat& b) {
  return same_bits(a.w(), b.w()) && same_bits(a.x(), b.x()) && same_bits(a.y(), b.y()) &&
         same_bits(a.z(), b.z());
}

/// Every field of two packings, doubles bit for bit.
void expect_same_packing(const Packing& a, const Packing& b) {
  EXPECT_EQ(a.inputs, b.inputs);
  EXPECT_TRUE(same_bits(a.time, b.time));
  EXPECT_TRUE(same_bits(a.container_radius, b.container_radius));
  EXPECT_TRUE(same_bits(a.floor_z, b.floor_z));
  ASSERT_EQ(a.fibers.size(), b.fibers.size());
  for (std::size_t f = 0; f < a.fibers.size(); ++f) {
    const PackedFiber &fa = a.fibers[f], &fb = b.fibers[f];
    EXPECT_TRUE(same_bits(fa.start, fb.start) && same_bits(fa.end, fb.end)) << "fiber " << f;
    EXPECT_TRUE(same_bits(fa.radius, fb.radius)) << "fiber " << f;
    ASSERT_EQ(fa.bodies.size(), fb.bodies.size()) << "fiber " << f;
    for (std::size_t e = 0; e < fa.bodies.size(); ++e) {
      const BodyState &x = fa.bodies[e], &y = fb.bodies[e];
      EXPECT_TRUE(same_bits(x.x, y.x) && same_bits(x.q, y.q) && same_bits(x.v, y.v) &&
                  same_bits(x.w, y.w))
          << "fiber " << f << " element " << e;
    }
  }
  ASSERT_EQ(a.plate.has_value(), b.plate.has_value());
  if (a.plate) {
    EXPECT_TRUE(same_bits(a.plate->mass, b.plate->mass));
    EXPECT_TRUE(same_bits(a.plate->z, b.plate->z));
    EXPECT_TRUE(same_bits(a.plate->vz, b.plate->vz));
  }
  ASSERT_EQ(a.contacts.size(), b.contacts.size());
  for (std::size_t i = 0; i < a.contacts.size(); ++i) {
    const SavedContact &x = a.contacts[i], &y = b.contacts[i];
    EXPECT_TRUE(x.body_a == y.body_a && x.body_b == y.body_b && x.slot == y.slot &&
                same_bits(x.tangential_displacement, y.tangential_displacement) &&
                x.sliding == y.sliding && same_bits(x.v_rel, y.v_rel) &&
                same_bits(x.spin, y.spin) && same_bits(x.t, y.t))
        << "contact " << i;
  }
  EXPECT_EQ(a.report, b.report);
}

/// The packing's bed as a model at its packed state (no ball).
BuiltModel packed_model(const CaseSpec& spec, const Packing& p) {
  BuiltModel model = build_model(bed_case(spec, p, false));
  apply_packing(p, model);
  return model;
}

/// Hertz overlap (m) of a contact of effective modulus E* and radius R* under force F:
/// F = 4/3 E* sqrt(R*) d^(3/2).
double hertz_overlap(double force, double e_star, double r_star) {
  return std::pow(3.0 * force / (4.0 * e_star * std::sqrt(r_star)), 2.0 / 3.0);
}

/// A fresh folder under the system temp directory per test (and process), removed afterwards.
class PackingFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = std::filesystem::temp_directory_path() /
           fmt::format("fiberdem_{}_{}_{}", info->test_suite_name(), info->name(), ::getpid());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  /// What read_packing_file throws for `file` ("" if nothing).
  static std::string read_error(const std::filesystem::path& file) {
    try {
      read_packing_file(file);
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "";
  }

  std::filesystem::path dir_;
};

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

}  // namespace

TEST(Packing, ReproducibleFromTheSeed) {
  const Packing again = make_packing(tiny_packing_case({}), nullptr);
  expect_same_packing(tiny_packing(), again);

  // Another seed, another bed: compared 10 ms into the settling (a PackingError keeps the state
  // reached), which is cheap and already far from the same seed's state.
  auto early = [](const std::string& seed) {
    try {
      make_packing(tiny_packing_case({"packing.max_time=0.01", "run.seed=" + seed}), nullptr);
    } catch (const PackingError& e) {
      return e.packing;
    }
    ADD_FAILURE() << "10 ms should not settle the bed";
    return Packing{};
  };
  const Packing three = early("3"), four = early("4");
  expect_same_packing(three, early("3"));
  ASSERT_EQ(three.fibers.size(), four.fibers.size());
  ASSERT_FALSE(three.fibers.empty());
  for (std::size_t f = 0; f < three.fibers.size(); ++f)
    EXPECT_FALSE(same_bits(three.fibers[f].start, four.fibers[f].start) ||
                 same_bits(three.fibers[f].bodies[0].x, four.fibers[f].bodies[0].x))
        << "fiber " << f << " is the same for seeds 3 and 4";
}

TEST(Packing, NoOverlapsAfterSettling) {
  const CaseSpec spec = tiny_packing_case({});
  const Packing& p = tiny_packing();
  const PackingSpec& ps = *spec.packing;
  const MaterialSpec& m = spec.materials.at(ps.material);
  const double r = 0.5 * ps.fiber_diameter;
  // Tolerance from the Hertz overlap at rest: the largest force any touching point can carry is
  // the whole weight, fibers and plate (~0.022 N). Between two fibers (the softest pair: E* =
  // E / (2 (1 - nu^2)) = 5.5e6 Pa, R* = r / 2) that gives 2.6e-5 m = 2.6 % of r; the walls and
  // plate (same material, R* >= r) overlap less. Twice that scale, 5 % of r, leaves room for
  // the residual motion; an insertion overlap that settling failed to push out (fibers placed
  // across each other or through a wall) would be of the order of r.
  const BuiltModel model = packed_model(spec, p);
  const DemSystem& sys = *model.system;
  double weight = 0.0;
  for (const BodyInertia& in : sys.inertia())
    if (in.motion != Motion::fixed) weight += in.mass * sys.gravity().norm();
  const double e_star = m.youngs_modulus / (2.0 * (1.0 - m.poisson_ratio * m.poisson_ratio));
  const double hertz = hertz_overlap(weight, e_star, 0.5 * r);
  EXPECT_LT(hertz, 0.03 * r) << "the tolerance below assumes a Hertz overlap under 3 % of r";
  const double tol = std::max(2.0 * hertz, 0.05 * r);

  const std::vector<WorldCapsule> caps = element_capsules(sys, sys.initial_state());
  std::vector<std::pair<int, int>> owner;  // (fiber, element) of each capsule
  for (std::size_t f = 0; f < sys.fibers().size(); ++f)
    for (int e = 0; e < sys.fibers()[f].elements; ++e) owner.emplace_back(static_cast<int>(f), e);
  ASSERT_EQ(caps.size(), owner.size());
  ASSERT_EQ(caps.size(), p.element_count());
  double worst_pair = -1.0;
  for (std::size_t i = 0; i < caps.size(); ++i)
    for (std::size_t j = i + 1; j < caps.size(); ++j) {
      // Neighbouring elements of one fiber share a cap centre: they overlap by design.
      if (owner[i].first == owner[j].first && std::abs(owner[i].second - owner[j].second) < 2)
        continue;
      const double overlap =
          caps[i].radius + caps[j].radius -
          closest_points_segments(caps[i].a, caps[i].b, caps[j].a, caps[j].b).distance;
      worst_pair = std::max(worst_pair, overlap);
      EXPECT_LT(overlap, tol) << "fiber " << owner[i].first << " element " << owner[i].second
                              << " and fiber " << owner[j].first << " element " << owner[j].second;
    }
  ASSERT_TRUE(p.plate);
  double worst_wall = -1.0;
  for (std::size_t i = 0; i < caps.size(); ++i)
    for (const Vec3& end : {caps[i].a, caps[i].b}) {
      // A capsule's deepest points against a plane or the inside of a cylinder are its cap
      // centres' spheres.
      const double radial = std::hypot(end.x(), end.y()) + caps[i].radius - p.container_radius;
      const double floor = p.floor_z - (end.z() - caps[i].radius);
      const double plate = end.z() + caps[i].radius - p.plate->z;
      worst_wall = std::max({worst_wall, radial, floor, plate});
      EXPECT_LT(radial, tol) << "container, fiber " << owner[i].first;
      EXPECT_LT(floor, tol) << "floor, fiber " << owner[i].first;
      EXPECT_LT(plate, tol) << "plate, fiber " << owner[i].first;
    }
  std::cout << fmt::format(
      "worst overlap / r: fiber pairs {:.3g}, walls {:.3g}; Hertz scale {:.3g}, tolerance {:.3g}\n",
      worst_pair / r, worst_wall / r, hertz / r, tol / r);
}

TEST(Packing, AtRestWhenARunStartsFromIt) {
  CaseSpec spec = tiny_packing_case({});
  spec.run.duration = 5e-3;
  spec.run.output_interval = 2.5e-4;
  spec.run.global_damping = 0.0;  // the run itself: no settle damping
  const Packing& p = tiny_packing();
  const PackingSpec& ps = *spec.packing;
  const CaseSpec c = bed_case(spec, p, false);
  BuiltModel model = build_model(c);
  apply_packing(p, model);
  const State s0 = model.system->initial_state();
  double max_displacement = 0.0;  // m, over the samples and bodies
  RunOptions options;
  options.on_output = [&](const State& s, double, int) {
    for (std::size_t b = 0; b < s.size(); ++b)
      max_displacement = std::max(max_displacement, (s.x[b] - s0.x[b]).norm());
  };
  const SimulationResult result = simulate(c, model, options);
  ASSERT_FALSE(result.failed) << result.error;
  EXPECT_EQ(result.rows.size(), 21u);

  // The rest criterion of packing.hpp, K < K_rest = rest_kinetic_fraction M g d_f (M: the
  // moving mass), held at the end of settling. Undamped, the plate keeps rocking on the bed
  // (period ~7 ms) with the energy it had then, kinetic plus the elastic energy of the
  // oscillation, which is of the same size: its kinetic energy peaks between 0.9 and 1.2 K_rest
  // (with and without the first-correction rule of imex_newmark.cpp); a bed that was not at rest
  // exceeds K_rest by orders of magnitude.
  double mass = 0.0;
  for (const BodyInertia& in : model.system->inertia())
    if (in.motion != Motion::fixed) mass += in.mass;
  const double target =
      ps.rest_kinetic_fraction * mass * model.system->gravity().norm() * ps.fiber_diameter;
  const std::vector<double> kinetic = result.series("energy.kinetic");
  const double max_kinetic = *std::max_element(kinetic.begin(), kinetic.end());
  EXPECT_LT(max_kinetic, 2.0 * target);
  EXPECT_LT(max_displacement, 0.01 * ps.fiber_diameter);
  std::cout << fmt::format(
      "rest target {:.3g} J; max kinetic {:.3g} J, max displacement {:.3g} d_f\n", target,
      max_kinetic, max_displacement / ps.fiber_diameter);
  // Without the contact history (packing.contacts cleared) this bed starts much the same (max
  // kinetic 4.9e-9 J against 4.0e-9 J, displacement 0.0028 d_f against 0.0020 d_f): too close
  // to tell apart reliably, so not asserted.
}

TEST(Packing, ContactHistoryIsThatOfTheStoredState) {
  // The integrators (imex, explicit) step past each check time and give the state there by
  // dense output, while the contacts were committed at the end of their last step, later than
  // that; make_packing() commits them again at the stored state, so every record's t is <= 0
  // (relative to the end of settling) and the springs are those of the stored state. Without
  // that, t came out +2.4e-6 s here and a record of a point that only touches at the step's
  // end made restore_history() throw "does not touch at s".
  const Packing& p = tiny_packing();
  ASSERT_FALSE(p.contacts.empty());
  double latest = -1.0;
  for (const SavedContact& c : p.contacts) latest = std::max(latest, c.t);
  EXPECT_LE(latest, 0.0) << "contact records committed after the stored state (t is relative to "
                            "the end of settling)";
}

TEST_F(PackingFileTest, RoundTripsBitForBit) {
  const Packing& p = tiny_packing();
  const auto file = dir_ / "packing.json";
  write_packing_file(file, p);
  const Packing back = read_packing_file(file);
  expect_same_packing(p, back);
  EXPECT_FALSE(p.contacts.empty()) << "the round trip should cover contact records";
  EXPECT_NO_THROW(check_packing_inputs(back, tiny_packing_case({}), file.string()));
}

TEST_F(PackingFileTest, ReadErrorsNameTheFileAndTheEntry) {
  const auto missing = dir_ / "missing.json";
  std::string what = read_error(missing);
  EXPECT_TRUE(contains(what, missing.string())) << what;

  const auto foreign = dir_ / "foreign.json";
  std::ofstream(foreign) << R"({"format": "something-else", "version": 1})";
  what = read_error(foreign);
  EXPECT_TRUE(contains(what, foreign.string()) && contains(what, "not a packing file")) << what;

  const auto good = dir_ / "good.json";
  write_packing_file(good, tiny_packing());
  auto edited = [&](const std::string& name, auto&& edit) {
    nlohmann::json j = nlohmann::json::parse(std::ifstream(good));
    edit(j);
    const auto file = dir_ / name;
    std::ofstream(file) << j.dump();
    return file;
  };
  const auto version = edited("version.json", [](nlohmann::json& j) { j["version"] = 2; });
  what = read_error(version);
  EXPECT_TRUE(contains(what, version.string()) && contains(what, "version")) << what;

  const auto body = edited("body.json", [](nlohmann::json& j) {
    j["fibers"][1]["bodies"][0].erase(j["fibers"][1]["bodies"][0].size() - 1);
  });
  what = read_error(body);
  EXPECT_TRUE(contains(what, body.string()) && contains(what, "fibers[1].bodies[0]") &&
              contains(what, "13 numbers"))
      << what;

  const auto contact = edited("contact.json", [](nlohmann::json& j) {
    j["contacts"][0]["a"] = 1000;  // no such body
  });
  what = read_error(contact);
  EXPECT_TRUE(contains(what, contact.string()) && contains(what, "contacts[0]")) << what;
}

TEST(Packing, InputCheckNamesTheKeyThatDiffers) {
  const Packing& p = tiny_packing();
  EXPECT_NO_THROW(check_packing_inputs(p, tiny_packing_case({}), "bed.json"));
  auto error = [&](const std::vector<std::string>& overrides) -> std::string {
    try {
      check_packing_inputs(p, tiny_packing_case(overrides), "bed.json");
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "";
  };
  std::string what = error({"materials.resin.bond_modulus=2e7"});
  EXPECT_TRUE(contains(what, "bed.json") && contains(what, "fiber_material.bond_modulus")) << what;
  what = error({"run.seed=4"});
  EXPECT_TRUE(contains(what, "bed.json") && contains(what, "seed")) << what;
  what = error({"packing.count=11"});
  EXPECT_TRUE(contains(what, "packing.count")) << what;
  // Not an input of the packing: the impact and the run's duration.
  EXPECT_NO_THROW(
      check_packing_inputs(p, tiny_packing_case({"impact.ball_speed=1", "run.duration=1"}), "b"));
}

TEST(Packing, ReportHasSaneValues) {
  const CaseSpec spec = tiny_packing_case({});
  const nlohmann::json& r = tiny_packing().report;
  const double d_f = spec.packing->fiber_diameter;
  const double phi = r.at("phi").get<double>(), phi_bulk = r.at("phi_bulk").get<double>();
  EXPECT_GT(phi, 0.0);
  EXPECT_LE(phi, 1.0);
  EXPECT_GT(phi_bulk, 0.0);
  EXPECT_LT(phi_bulk, 1.0);
  EXPECT_GT(r.at("H0").get<double>(), d_f);
  EXPECT_DOUBLE_EQ(r.at("H0").get<double>(), tiny_packing().plate->z - tiny_packing().floor_z);
  const double theta = r.at("theta_mean_deg").get<double>();
  EXPECT_GE(theta, 0.0);
  EXPECT_LE(theta, 90.0);
  EXPECT_GE(r.at("contacts_per_fiber").get<double>(), 0.0);
  int counted = 0;
  for (const auto& bin : r.at("theta_histogram")) counted += bin.at("fibers").get<int>();
  EXPECT_EQ(counted, spec.packing->count);
  EXPECT_EQ(r.at("fibers").get<int>(), spec.packing->count);
  // Bed volume check: phi_bulk is the fibers' volume over the bed's.
  const double R = spec.packing->container_radius, rf = 0.5 * d_f;
  const double fiber_volume =
      spec.packing->count * (std::numbers::pi * rf * rf * (4.0 - 1.0) * d_f +
                             4.0 / 3.0 * std::numbers::pi * rf * rf * rf);
  EXPECT_NEAR(phi_bulk, fiber_volume / (std::numbers::pi * R * R * r.at("H0").get<double>()),
              1e-12);
}

TEST(Packing, LatticeFractionOfKnownShapes) {
  const double pi = std::numbers::pi;
  const double r = 0.1, R = 0.5, h = 1.0, spacing = 0.005;
  const CoreRegion region{R, 0.0, h};
  // Lattice error: a point decides the cell of side `spacing` around it, so only the cells that
  // an outline (the capsule's, the region's) crosses can be miscounted: at worst 2 sqrt(2)
  // spacing / r = 14 % of the capsule's volume here, but their errors cancel along the outline
  // (measured: 0.5 % for both shapes below). 2 % still tells a missing cap (25 % of the
  // horizontal capsule) or a double count apart.
  const double tol = 0.02;

  // A vertical capsule through the whole region: a cylinder of radius r in it.
  const std::vector<WorldCapsule> vertical{{Vec3(0.1, -0.05, -1.0), Vec3(0.1, -0.05, 2.0), r}};
  const double want = (pi * r * r * h) / (pi * R * R * h);
  EXPECT_NEAR(lattice_packing_fraction(vertical, region, spacing), want, tol * want);
  // The same capsule twice: the union counts once.
  std::vector<WorldCapsule> twice = vertical;
  twice.push_back(vertical[0]);
  EXPECT_EQ(lattice_packing_fraction(twice, region, spacing),
            lattice_packing_fraction(vertical, region, spacing));

  // A horizontal capsule wholly inside: cylinder and both caps.
  const double L = 0.4;
  const std::vector<WorldCapsule> inside{{Vec3(-0.2, 0.0, 0.5), Vec3(0.2, 0.0, 0.5), r}};
  const double want_inside = (pi * r * r * L + 4.0 / 3.0 * pi * r * r * r) / (pi * R * R * h);
  EXPECT_NEAR(lattice_packing_fraction(inside, region, spacing), want_inside, tol * want_inside);

  // Nothing in the region, an empty region, no capsules: 0.
  const std::vector<WorldCapsule> outside{{Vec3(0.0, 0.0, 1.5), Vec3(0.0, 0.0, 3.0), r}};
  EXPECT_EQ(lattice_packing_fraction(outside, region, spacing), 0.0);
  EXPECT_EQ(lattice_packing_fraction(vertical, CoreRegion{R, 0.5, 0.5}, spacing), 0.0);
  EXPECT_EQ(lattice_packing_fraction({}, region, spacing), 0.0);
}

TEST(Packing, FailuresSayWhy) {
  // 60 fibers 8 mm long cannot lie in a 12 mm wide, 3 mm high slot.
  try {
    make_packing(tiny_packing_case({"packing.count=60", "packing.height=3e-3"}), nullptr);
    ADD_FAILURE() << "expected the placement to fail";
  } catch (const PackingError& e) {
    ADD_FAILURE() << "expected a placement error, got " << e.what();
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(contains(e.what(), "tiny_packing.toml") && contains(e.what(), "[packing]"))
        << e.what();
  }

  // Too little time to settle: the error keeps the state reached.
  const CaseSpec spec = tiny_packing_case({"packing.max_time=0.01"});
  try {
    make_packing(spec, nullptr);
    ADD_FAILURE() << "expected a PackingError";
  } catch (const PackingError& e) {
    EXPECT_TRUE(contains(e.what(), "max_time")) << e.what();
    const Packing& reached = e.packing;
    EXPECT_NEAR(reached.time, 0.01, 1e-9);
    EXPECT_FALSE(reached.plate) << "the fibers' stage failed, before the plate";
    ASSERT_EQ(reached.fibers.size(), 10u);
    double speed = 0.0, drop = 0.0;
    for (const PackedFiber& f : reached.fibers) {
      ASSERT_EQ(f.bodies.size(), 2u);
      for (const BodyState& b : f.bodies) speed = std::max(speed, b.v.norm());
      // Fallen from the placed axis (at least by free fall, g t^2 / 2 = 0.5 mm, for a fiber in
      // the air; some rest on the floor from the start).
      drop = std::max(
          drop, 0.5 * (f.start.z() + f.end.z()) - 0.5 * (f.bodies[0].x.z() + f.bodies[1].x.z()));
    }
    EXPECT_GT(speed, 0.0);
    EXPECT_GT(drop, 0.1e-3);
  }
}

}  // namespace fiberdem::test

namespace fiberdem::test {

// The seeds whose settling blew up while imex accepted a first Newton correction on the rate
// of earlier steps (imex_newmark.cpp): they settle now, at the default tolerance.
TEST(Packing, ImexSettlesSeedsThatOnceBlewUp) {
  for (const char* seed : {"run.seed=4", "run.seed=8"}) {
    const CaseSpec spec = tiny_packing_case({seed});
    ASSERT_EQ(spec.integrator.method, "imex");
    ASSERT_EQ(spec.integrator.rtol, 1e-4);
    EXPECT_NO_THROW(make_packing(spec, nullptr)) << seed;
  }
}

}  // namespace fiberdem::test
