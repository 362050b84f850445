// ContactModel as the model builder makes it from a case (parse_case + build_model): momentum
// balance of body-body contacts, bonded-neighbour exclusion, contact records and the tangential
// history across commits, the step limit on approach, the plane force column, and Verlet list
// rebuilds.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <string>

#include <fmt/format.h>

#include "app/case_file.hpp"
#include "app/model_builder.hpp"
#include "app/simulation.hpp"
#include "contact/contact_model.hpp"
#include "contact/hertz_mindlin.hpp"
#include "test_support.hpp"

namespace fiberdem {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

BuiltModel build(const std::string& toml) {
  return build_model(parse_case(toml, "test_contact_model.toml"));
}

/// Commits an accepted step through the system (which owns the contact model).
void commit(BuiltModel& m, double t, double dt, const State& s) {
  m.system->commit_explicit_step(t, dt, s);
}

Forces contact_forces(const BuiltModel& m, double t, const State& s) {
  Forces f;
  f.reset(s.size());
  m.contacts->add_forces(t, s, f);
  return f;
}

const std::string kMaterials = R"(
[run]
duration = 1e-3

[materials.steel]
density = 7800.0
youngs_modulus = 2e11
poisson_ratio = 0.3
restitution = 0.6
friction = 0.4

[materials.resin]
density = 1200.0
youngs_modulus = 2.5e9
poisson_ratio = 0.3
restitution = 0.5
friction = 0.3
)";

std::string sphere(const Vec3& x, double r, const std::string& material = "steel",
                   const Vec3& v = Vec3::Zero()) {
  return fmt::format(
      "\n[[spheres]]\nmaterial = \"{}\"\nradius = {:.17g}\nposition = [{:.17g}, {:.17g}, "
      "{:.17g}]\nvelocity = [{:.17g}, {:.17g}, {:.17g}]\n",
      material, r, x.x(), x.y(), x.z(), v.x(), v.y(), v.z());
}

std::string fiber(const Vec3& a, const Vec3& b, double r, int elements,
                  const std::string& material = "resin") {
  return fmt::format(
      "\n[[fibers]]\nmaterial = \"{}\"\nradius = {:.17g}\nstart = [{:.17g}, {:.17g}, {:.17g}]\n"
      "end = [{:.17g}, {:.17g}, {:.17g}]\nelements = {}\n",
      material, r, a.x(), a.y(), a.z(), b.x(), b.y(), b.z(), elements);
}

std::string plane(const std::string& name, double z, const std::string& extra = "") {
  return fmt::format(
      "\n[[planes]]\nname = \"{}\"\npoint = [0.0, 0.0, {:.17g}]\nnormal = [0.0, 0.0, 1.0]\n"
      "material = \"steel\"\n{}",
      name, z, extra);
}

// (a) --------------------------------------------------------------------------------------------

TEST(ContactModel, BodyBodyContactsBalanceForceAndMoment) {
  // A random cluster of spheres and elements (several fibers, so elements of different fibers
  // touch elements and spheres), random velocities and spins, friction on; a few commits build
  // up the tangential springs. Every contact is body-body (no walls), so the contact forces sum
  // to zero and so do their moments about the origin, x_i x F_i + T_i.
  std::mt19937 rng(7);
  std::string toml = kMaterials;
  for (int i = 0; i < 6; ++i) {
    const double radius = test::uniform(rng, 0.8e-3, 1.5e-3);  // sequenced: test_support.hpp
    toml += sphere(test::random_vec(rng, 2e-3), radius);
  }
  for (int f = 0; f < 5; ++f) {
    const Vec3 c = test::random_vec(rng, 2e-3);
    const Vec3 d = 2.5e-3 * test::random_unit(rng);
    toml += fiber(c - d, c + d, 0.4e-3, 2);
  }
  BuiltModel m = build(toml);
  ASSERT_NE(m.contacts, nullptr);
  State s = m.system->initial_state();
  for (std::size_t i = 0; i < s.size(); ++i) {
    s.v[i] = test::random_vec(rng, 0.05);
    s.w[i] = test::random_vec(rng, 20.0);
  }
  const ContactModel& cm = *m.contacts;
  for (int k = 1; k <= 3; ++k) commit(m, 1e-6 * k, 1e-6, s);
  ASSERT_GE(cm.statistics().active_contacts, 8) << "the cluster should be well connected";

  const Forces f = contact_forces(m, 3.5e-6, s);
  Vec3 force = Vec3::Zero(), moment = Vec3::Zero();
  double scale = 0.0, length = 0.0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    force += f.force[i];
    moment += s.x[i].cross(f.force[i]) + f.torque[i];
    scale += f.force[i].norm();
    length = std::max(length, s.x[i].norm());
  }
  ASSERT_GT(scale, 0.0);
  EXPECT_LT(force.norm(), 1e-13 * scale);
  EXPECT_LT(moment.norm(), 1e-13 * scale * length);
}

// (b) --------------------------------------------------------------------------------------------

TEST(ContactModel, BondedNeighboursNeverTouchButElementsTwoApartDo) {
  // One fiber of three 4 mm elements (r = 0.5 mm); a far plane only makes the builder create the
  // contact model (a single fiber alone gets none, see the report).
  const double r = 0.5e-3, l = 4e-3;
  BuiltModel m = build(kMaterials + fiber({0, 0, 0}, {3 * l, 0, 0}, r, 3) + plane("far", -1.0));
  ASSERT_NE(m.contacts, nullptr);
  const ContactModel& cm = *m.contacts;
  State s = m.system->initial_state();
  // Straight: neighbours overlap by 2r at every joint (their caps coincide), yet no contact.
  commit(m, 1e-6, 1e-6, s);
  EXPECT_EQ(cm.statistics().active_contacts, 0);
  Forces f = contact_forces(m, 1e-6, s);
  for (std::size_t i = 0; i < s.size(); ++i) EXPECT_EQ(f.force[i].norm(), 0.0) << i;

  // Bent into a U: element 1 stays, elements 0 and 2 lean inward so that their free ends come
  // within 0.4 mm (overlap 0.6 mm). They are two apart in the fiber: they touch.
  const Vec3 j0(l, 0, 0), j1(2 * l, 0, 0);
  const double a = 1.8e-3, h = std::sqrt(l * l - a * a);
  const Vec3 free0 = j0 + Vec3(a, h, 0), free2 = j1 + Vec3(-a, h, 0);
  auto place = [&](std::size_t i, const Vec3& start, const Vec3& end) {
    s.x[i] = 0.5 * (start + end);
    s.q[i] = rotation_from_z((end - start).normalized());
  };
  place(0, free0, j0);
  place(2, j1, free2);
  commit(m, 2e-6, 1e-6, s);  // moved by more than half the skin: the list is rebuilt
  commit(m, 3e-6, 1e-6, s);
  EXPECT_EQ(cm.statistics().active_contacts, 1);
  f = contact_forces(m, 3e-6, s);
  EXPECT_GT(f.force[0].norm(), 0.0);
  EXPECT_GT(f.force[2].norm(), 0.0);
  EXPECT_EQ(f.force[1].norm(), 0.0) << "element 1 overlaps both neighbours, but they are bonded";
  EXPECT_NEAR((f.force[0] + f.force[2]).norm(), 0.0, 1e-12 * f.force[0].norm());
  // Element 2 is pushed away from element 0 (+x), element 0 toward -x.
  EXPECT_GT(f.force[2].x(), 0.0);
  EXPECT_LT(f.force[0].x(), 0.0);
}

// (c) --------------------------------------------------------------------------------------------

TEST(ContactModel, RecordsAndTangentialHistoryFollowTheContact) {
  const double R = 1e-3;
  BuiltModel m = build(kMaterials + sphere({0, 0, 2 * R}, R) + plane("floor", 0.0));
  const ContactModel& cm = *m.contacts;
  State s = m.system->initial_state();
  // Out of contact, within the skin (the pair is a candidate): no record, no force.
  s.x[0] = Vec3(0, 0, R + 0.2 * R);
  commit(m, 1e-6, 1e-6, s);
  EXPECT_EQ(cm.statistics().active_contacts, 0);
  EXPECT_GT(cm.statistics().candidate_pairs, 0);
  EXPECT_EQ(contact_forces(m, 1e-6, s).force[0].norm(), 0.0);
  EXPECT_EQ(m.contacts->elastic_energy(s), 0.0);

  // Pressed by delta and sliding along x at v_t: the spring grows by v_t dt per commit
  // (trapezoidal rule; zero at the commit that creates the record).
  const double delta = 1e-6, v_t = 5e-3, dt = 1e-6;
  s.x[0] = Vec3(0, 0, R - delta);
  s.v[0] = Vec3(v_t, 0, 0);
  const int commits = 11;
  double t = 1e-6;
  for (int k = 0; k < commits; ++k) {
    t += dt;
    commit(m, t, dt, s);
    EXPECT_EQ(cm.statistics().active_contacts, 1);
  }
  // Evaluate at rest at the last commit time: no damping, the spring alone.
  State rest = s;
  rest.v[0].setZero();
  const Forces f = contact_forces(m, t, rest);
  const MaterialPair mp = mix_materials({2e11, 0.3, 0.6, 0.4}, {2e11, 0.3, 0.6, 0.4});
  const ContactPairProperties p = make_pair_properties(mp, R, m.system->inertia()[0].mass);
  const double xi = (commits - 1) * v_t * dt;
  EXPECT_NEAR(f.force[0].x(), -mindlin_tangential_stiffness(p, delta) * xi,
              1e-9 * mindlin_tangential_stiffness(p, delta) * xi);
  EXPECT_NEAR(f.force[0].z(), hertz_elastic_force(p, delta), 1e-9 * hertz_elastic_force(p, delta));
  EXPECT_LT(std::abs(f.force[0].x()), p.friction * f.force[0].z()) << "below the Coulomb cap";

  // The contact opens: the record (and its spring) is dropped ...
  State lifted = rest;
  lifted.x[0].z() = R + 0.1 * R;
  t += dt;
  commit(m, t, dt, lifted);
  EXPECT_EQ(cm.statistics().active_contacts, 0);
  // ... so touching again starts from a relaxed spring: no tangential force at rest.
  t += dt;
  commit(m, t, dt, rest);
  EXPECT_EQ(cm.statistics().active_contacts, 1);
  const Forces again = contact_forces(m, t, rest);
  EXPECT_EQ(again.force[0].x(), 0.0);
  EXPECT_EQ(again.force[0].y(), 0.0);
  EXPECT_GT(again.force[0].z(), 0.0);
}

// (d) --------------------------------------------------------------------------------------------

TEST(ContactModel, StepLimitIsFiniteAndShrinksWithApproachSpeed) {
  const double R = 1e-3;
  BuiltModel m = build(kMaterials + sphere({0, 0, R + 0.1 * R}, R) + plane("floor", 0.0));
  State s = m.system->initial_state();
  EXPECT_EQ(m.contacts->step_limit(s), kInf) << "at rest, nothing limits the step";
  double previous = kInf;
  for (const double v : {0.01, 0.1, 1.0, 10.0}) {
    s.v[0] = Vec3(0, 0, -v);
    const double limit = m.contacts->step_limit(s);
    EXPECT_TRUE(std::isfinite(limit)) << v;
    EXPECT_GT(limit, 0.0) << v;
    EXPECT_LT(limit, previous) << v;
    previous = limit;
  }
  // Touching and approaching: a fraction of the Hertz contact time at that speed.
  s.x[0].z() = R - 1e-7;
  for (const double v : {0.01, 1.0}) {
    s.v[0] = Vec3(0, 0, -v);
    const MaterialPair mp = mix_materials({2e11, 0.3, 0.6, 0.4}, {2e11, 0.3, 0.6, 0.4});
    const ContactPairProperties p = make_pair_properties(mp, R, m.system->inertia()[0].mass);
    EXPECT_LE(m.contacts->step_limit(s), 0.02 * hertz_contact_duration(p, v) * (1 + 1e-12)) << v;
  }
  // Moving away from the plane it is only the skin limit.
  s.x[0].z() = R + 0.1 * R;
  s.v[0] = Vec3(0, 0, 1.0);
  EXPECT_DOUBLE_EQ(m.contacts->step_limit(s), 0.5 * 0.5 * R / 1.0);
}

// The fractions of the contact time scales are the integrator's settings: make_integrator hands
// them to the system, and a touching pair's limit follows contact_fraction.
TEST(ContactModel, StepPolicyComesFromTheIntegratorSettings) {
  const double R = 1e-3;
  BuiltModel m = build(kMaterials + sphere({0, 0, R - 1e-7}, R) + plane("floor", 0.0));
  State s = m.system->initial_state();
  s.v[0] = Vec3(0, 0, -1.0);
  const MaterialPair mp = mix_materials({2e11, 0.3, 0.6, 0.4}, {2e11, 0.3, 0.6, 0.4});
  const ContactPairProperties p = make_pair_properties(mp, R, m.system->inertia()[0].mass);
  const double hertz = hertz_contact_duration(p, 1.0);
  for (const double fraction : {0.02, 0.005}) {
    IntegratorSettings settings = m.integrator;
    settings.method = "explicit";
    settings.step_policy.contact_fraction = fraction;
    const auto integrator = make_integrator(settings, *m.system, s);
    EXPECT_NEAR(m.system->explicit_step_limit(s), fraction * hertz, 1e-9 * hertz) << fraction;
  }
}

// (e) --------------------------------------------------------------------------------------------

TEST(ContactModel, PlaneForceColumnEqualsTheForceOnTheSphere) {
  // A sphere at rest slightly pressed into a fixed plane and, separately, into a load-cell
  // plate (a plane with mass): the time-series column plane.<name>.force at t = 0 equals the
  // normal force on the sphere and the Hertz force k delta^(3/2).
  const double R = 2e-2, delta = 2e-6;
  for (const std::string& extra : {std::string(), std::string("mass = 0.5\n")}) {
    SCOPED_TRACE(extra.empty() ? "fixed plane" : "plate");
    const CaseSpec spec =
        parse_case(kMaterials + sphere({0, 0, R - delta}, R) + plane("cell", 0.0, extra),
                   "test_contact_model.toml",
                   {"run.duration=1e-9", "run.output_interval=1e-9", "integrator.method=explicit"});
    BuiltModel m = build_model(spec);
    const State& s0 = m.system->initial_state();
    const Forces f = contact_forces(m, 0.0, s0);
    const std::size_t ball = static_cast<std::size_t>(m.sphere_bodies.at(0));
    const SimulationResult r = simulate(spec, m);
    ASSERT_FALSE(r.failed) << r.error;
    const double column = r.rows.front()[r.column("plane.cell.force")];
    const MaterialPair mp = mix_materials({2e11, 0.3, 0.6, 0.4}, {2e11, 0.3, 0.6, 0.4});
    const double plate_mass = extra.empty() ? kInf : 0.5;
    const ContactPairProperties p =
        make_pair_properties(mp, R, effective_mass(plate_mass, m.system->inertia()[ball].mass));
    EXPECT_NEAR(column, f.force[ball].z(), 1e-12 * column);
    EXPECT_NEAR(column, hertz_elastic_force(p, delta), 1e-9 * column);
    EXPECT_EQ(f.force[ball].x(), 0.0);
    EXPECT_EQ(f.force[ball].y(), 0.0);
    if (!extra.empty()) {
      // the plate body feels the opposite force
      const std::size_t plate = s0.size() - 1;
      EXPECT_NEAR(f.force[plate].z(), -column, 1e-12 * column);
    }
  }
}

// (f) --------------------------------------------------------------------------------------------

TEST(ContactModel, VerletListRebuildsAfterHalfTheSkin) {
  const double R = 1e-3;
  BuiltModel m =
      build(kMaterials + sphere({0, 0, 0.1}, R) + sphere({0.05, 0, 0.1}, R) + plane("floor", 0.0));
  const ContactModel& cm = *m.contacts;
  const double skin = 0.5 * R;  // default: half the smallest radius
  State s = m.system->initial_state();
  const auto builds = cm.statistics().list_builds;
  EXPECT_EQ(builds, 1);
  s.x[0].x() += 0.4 * skin;
  commit(m, 1e-6, 1e-6, s);
  EXPECT_EQ(cm.statistics().list_builds, builds) << "0.4 skin: kept";
  s.x[0].x() += 0.2 * skin;  // 0.6 skin since the build
  commit(m, 2e-6, 1e-6, s);
  EXPECT_EQ(cm.statistics().list_builds, builds + 1) << "0.6 skin: rebuilt";
  s.x[1].y() += 0.3 * skin;  // another body, 0.3 skin since the rebuild
  commit(m, 3e-6, 1e-6, s);
  EXPECT_EQ(cm.statistics().list_builds, builds + 1);

  // Through the integrator: a sphere falling 10 radii in free flight rebuilds the list about
  // 10 R / (skin / 2) = 40 times (36 measured: the skin limit makes each step half a skin).
  const CaseSpec spec = parse_case(
      kMaterials + sphere({0, 0, 12 * R}, R, "steel", {0, 0, -1.0}) + plane("floor", 0.0),
      "test_contact_model.toml",
      {"run.duration=1e-2", "run.output_interval=1e-2", "integrator.method=explicit"});
  BuiltModel fall = build_model(spec);
  const SimulationResult r = simulate(spec, fall);
  ASSERT_FALSE(r.failed) << r.error;
  const auto n = fall.contacts->statistics().list_builds;
  EXPECT_GE(n, 30);
  EXPECT_LE(n, 45);
}

}  // namespace
}  // namespace fiberdem
