// Contacts on fibers that must not depend on numerics: the damping mass of a pair (translational,
// the same wherever on an element the contact sits), self-contact exclusion from the rest shape,
// the tangential spring turning with a pair that rotates about the normal, and the contact step
// limit shortened for contact damping. Built from case text, as `fiberdem run` builds them.

#include <gtest/gtest.h>

#include <fmt/format.h>

#include <cmath>
#include <string>

#include "app/case_file.hpp"
#include "app/model_builder.hpp"
#include "contact/contact_model.hpp"
#include "contact/hertz_mindlin.hpp"
#include "contact/tsuji_restitution.hpp"

namespace fiberdem {
namespace {

std::string materials(double restitution = 0.5, double friction = 0.3) {
  return fmt::format(R"(
[run]
duration = 1e-3

[materials.resin]
density = 1000.0
youngs_modulus = 1e9
poisson_ratio = 0.3
restitution = {}
friction = {}
bond_modulus = 1e10

[materials.rigid]
density = 1.0
youngs_modulus = 1e20
poisson_ratio = 0.3
restitution = 1.0
friction = 1000.0
)",
                     restitution, friction);
}

std::string fiber(const Vec3& a, const Vec3& b, double r, int elements) {
  return fmt::format(
      "\n[[fibers]]\nmaterial = \"resin\"\nradius = {:.17g}\nstart = [{:.17g}, {:.17g}, {:.17g}]\n"
      "end = [{:.17g}, {:.17g}, {:.17g}]\nelements = {}\n",
      r, a.x(), a.y(), a.z(), b.x(), b.y(), b.z(), elements);
}

std::string sphere(const Vec3& x, double r) {
  return fmt::format(
      "\n[[spheres]]\nmaterial = \"resin\"\nradius = {:.17g}\nposition = [{:.17g}, {:.17g}, "
      "{:.17g}]\n",
      r, x.x(), x.y(), x.z());
}

std::string floor_at(double z) {
  return fmt::format(
      "\n[[planes]]\nname = \"floor\"\npoint = [0.0, 0.0, {:.17g}]\nnormal = [0.0, 0.0, 1.0]\n"
      "material = \"rigid\"\n",
      z);
}

const std::string kFloor = floor_at(0.0);

BuiltModel build(const std::string& toml) {
  return build_model(parse_case(toml, "test_contact_fidelity.toml"));
}

Forces contact_forces(const BuiltModel& m, double t, const State& s) {
  Forces f;
  f.reset(s.size());
  m.contacts->add_forces(t, s, f);
  return f;
}

// The issue's cause: a 1e-10 m tilt moved the single contact point from the element's middle
// to its end, where the contact-point mass is 0.28 of the element's, and the damping with it.
TEST(ContactFidelity, DampingUsesThePairsTranslationalMassWhereverTheElementTouches) {
  const double r = 0.5e-3, l = 2e-3, overlap = 1e-6, v = 0.05;
  auto normal_force = [&](double tilt) {
    BuiltModel m =
        build(materials() + fiber({0, 0, r - overlap}, {l, 0, r - overlap + tilt}, r, 1) + kFloor);
    State s = m.system->initial_state();
    s.v[0] = Vec3(0, 0, -v);  // approaching
    return contact_forces(m, 0.0, s).force[0].z();
  };
  // The law for the whole element: one sphere of radius r, the element's mass (flat: half per
  // cap, each with the same overlap).
  BuiltModel m =
      build(materials() + fiber({0, 0, r - overlap}, {l, 0, r - overlap}, r, 1) + kFloor);
  const double mass = m.system->inertia()[0].mass;
  const double E_star = 1e9 / (1.0 - 0.09);
  const double k = 4.0 / 3.0 * E_star * std::sqrt(r);
  const double alpha = tsuji_alpha_clamped(0.5);
  const double expected =
      k * std::pow(overlap, 1.5) + alpha * std::sqrt(mass * k) * std::pow(overlap, 0.25) * v;
  EXPECT_NEAR(normal_force(0.0), expected, 1e-9 * expected);
  for (double tilt : {1e-12, 1e-10, -1e-10, 1e-9})
    EXPECT_NEAR(normal_force(tilt), expected, 2e-3 * expected) << tilt;
}

TEST(ContactFidelity, SameFiberElementsThatOverlapAtRestNeverTouch) {
  // L = 5 mm, r = 0.5 mm, 10 elements of 0.5 mm: elements i and i+2 overlap by 0.5 mm and i+3
  // come within the skin (r/2) at rest: excluded, while an element far along the fiber, bent
  // back onto it, still touches.
  const double r = 0.5e-3, L = 5e-3;
  BuiltModel m = build(materials() + fiber({0, 0, 0}, {L, 0, 0}, r, 10) + floor_at(-1.0));
  ASSERT_NE(m.contacts, nullptr);
  State s = m.system->initial_state();
  m.system->commit_explicit_step(1e-6, 1e-6, s);
  EXPECT_EQ(m.contacts->statistics().active_contacts, 0);
  const Forces f = contact_forces(m, 1e-6, s);
  for (std::size_t i = 0; i < s.size(); ++i) EXPECT_EQ(f.force[i].norm(), 0.0) << i;
  EXPECT_EQ(m.contacts->elastic_energy(s), 0.0);
  // Element 9 moved onto element 0: five apart, not excluded.
  s.x[9] = s.x[0] + Vec3(0, 0, 1.5 * r);
  m.system->commit_explicit_step(2e-6, 1e-6, s);
  EXPECT_GT(contact_forces(m, 2e-6, s).force[9].z(), 0.0);
}

TEST(ContactFidelity, TangentialSpringTurnsWithAPairSpinningAboutTheNormal) {
  // Two spheres on the z axis, pressed together; B slides along x for one step (a spring
  // along x), then both spin rigidly about z at omega for one step: the spring, and the
  // tangential force, must turn by omega dt with them.
  const double R = 1e-3, overlap = 1e-6, dt = 1e-6, omega = 3e5;  // omega dt = 0.3 rad
  BuiltModel m =
      build(materials(0.5, 10.0) + sphere({0, 0, 0}, R) + sphere({0, 0, 2 * R - overlap}, R));
  State s = m.system->initial_state();
  const double u = 1e-3 * overlap / dt;
  s.v[1] = Vec3(u, 0, 0);
  m.system->commit_explicit_step(dt, dt, s);      // the contact forms
  m.system->commit_explicit_step(2 * dt, dt, s);  // the spring grows along x
  s.v[1] = Vec3::Zero();
  m.system->commit_explicit_step(3 * dt, dt, s);  // at rest: the last committed v_t is zero
  s.w[0] = s.w[1] = Vec3(0, 0, omega);            // rigid spin: no relative velocity
  m.system->commit_explicit_step(4 * dt, dt, s);
  s.w[0] = s.w[1] = Vec3::Zero();
  const Vec3 ft = contact_forces(m, 4 * dt, s).force[1];
  const Vec3 t(ft.x(), ft.y(), 0.0);
  ASSERT_GT(t.norm(), 0.0);
  // Trapezoidal in the spin: half of omega dt from the first spin-free end of the step.
  const double angle = 0.5 * omega * dt;
  EXPECT_NEAR(std::atan2(t.y(), t.x()), std::atan2(-std::sin(angle), -std::cos(angle)), 1e-9);
}

TEST(ContactFidelity, ContactStepLimitIsShortenedForDamping) {
  // A resting sphere on the floor (no normal speed: the Gershgorin cap sets the limit). With
  // damping g = c / m_point the Verlet limit is 2 / (g + sqrt(g^2 + omega^2)).
  const double R = 1e-3, overlap = 1e-6;
  auto limit = [&](double e) {
    BuiltModel m = build(materials(e) + sphere({0, 0, R - overlap}, R) + kFloor);
    return m.contacts->step_limit(m.system->initial_state());
  };
  BuiltModel m = build(materials(0.05) + sphere({0, 0, R - overlap}, R) + kFloor);
  const double mass = m.system->inertia()[0].mass;
  const double E_star = 1e9 / (1.0 - 0.09), k = 4.0 / 3.0 * E_star * std::sqrt(R);
  const double w = std::sqrt(1.5 * k * std::sqrt(overlap) / mass);
  const double g = tsuji_alpha_clamped(0.05) * std::sqrt(mass * k) * std::pow(overlap, 0.25) / mass;
  const double expected = w / (g + std::sqrt(g * g + w * w));
  EXPECT_NEAR(limit(0.05) / limit(1.0), expected, 1e-9);
  EXPECT_LT(expected, 0.6);  // the damping matters here
}

}  // namespace
}  // namespace fiberdem
