// ContactModel's analysis and restart interfaces: contact_forces() (one entry per touching
// point, summing to add_forces() per body and to target_normal_forces() per plate and wall, the
// same for every thread count), and saved_history() / restore_history(): a fresh model at a
// saved state with the saved records continues bit for bit as the model that saved them (an
// element sliding, then sticking, on a plane wall; two crossed elements of different fibers
// sticking; a bed with many contacts and list rebuilds), where a fresh model without them does
// not; records that do not fit the state are refused.

#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstring>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "contact/contact_model.hpp"
#include "test_support.hpp"

namespace fiberdem {
namespace {

using Kind = ContactShape::Kind;

constexpr double kRadius = 0.5e-3, kHalf = 1e-3, kDensity = 1200.0;

struct Scene {
  std::vector<ContactShape> shapes;
  std::vector<BodyInertia> inertia;
  std::vector<ContactWall> walls;
  std::vector<ContactMaterial> materials{{1e8, 0.3, 0.5, 0.4}, {2e8, 0.25, 0.7, 0.3}};
  ContactSettings settings;
  State state;
  Vec3 gravity = Vec3::Zero();

  ContactModel model(const State& s) const {
    return ContactModel(shapes, inertia, walls, materials, settings, s);
  }
  int add(const ContactShape& c, const BodyInertia& b, const Vec3& x, const Quat& q,
          const Vec3& v = Vec3::Zero(), const Vec3& w = Vec3::Zero()) {
    shapes.push_back(c);
    inertia.push_back(b);
    state.x.push_back(x);
    state.q.push_back(q);
    state.v.push_back(v);
    state.w.push_back(w);
    return static_cast<int>(shapes.size()) - 1;
  }
};

ContactShape element(int fiber, int index, double half = kHalf) {
  ContactShape c;
  c.kind = Kind::element;
  c.radius = kRadius;
  c.half_length = half;
  c.fiber = fiber;
  c.element = index;
  return c;
}

BodyInertia element_inertia(double half = kHalf) {
  const double m = kDensity * std::numbers::pi * kRadius * kRadius * 2.0 * half;
  const double transverse = m * (3.0 * kRadius * kRadius + 4.0 * half * half) / 12.0;
  return {m, Vec3(transverse, transverse, 0.5 * m * kRadius * kRadius)};
}

ContactWall plane_wall(const Vec3& point, const Vec3& normal) {
  ContactWall w;
  w.kind = ContactWall::Kind::plane;
  w.plane = {point, normal};
  return w;
}

/// A bed in a cylinder (radius `container`, floor z = 0) with a load-cell plate at mid height:
/// fibers of 3 elements and spheres at random, plus a sphere pressed on the floor, an element
/// across the plate and one against the side wall, so that every plate and wall is loaded.
/// Random velocities and spins.
Scene bed(int fibers, int spheres, double container, double height, unsigned seed,
          double speed = 0.05) {
  std::mt19937 rng(seed);
  Scene sc;
  const double r = 0.4e-3, h = 0.5e-3;
  auto random_motion = [&](const ContactShape& c, const BodyInertia& b, const Vec3& x,
                           const Quat& q) {
    const Vec3 w = test::random_vec(rng, 400.0 * speed);  // sequenced: see test_support.hpp
    const Vec3 v = test::random_vec(rng, speed);
    sc.add(c, b, x, q, v, w);
  };
  auto inside = [&](double margin) {
    Vec3 p;
    do {
      const double z = test::uniform(rng, 0.2e-3, height),  // sequenced: see test_support.hpp
          y = test::uniform(rng, -container, container),
                   x = test::uniform(rng, -container, container);
      p = Vec3(x, y, z);
    } while (std::hypot(p.x(), p.y()) > container - margin);
    return p;
  };
  for (int f = 0; f < fibers; ++f) {
    const Quat q = test::random_quat(rng);
    const Vec3 axis = q * Vec3::UnitZ();
    const Vec3 start = inside(0.4e-3);
    for (int e = 0; e < 3; ++e) {
      ContactShape c = element(f, e, h);
      c.radius = r;
      c.material = f % 2;
      random_motion(c, element_inertia(h), start + (2.0 * h * (e + 0.5)) * axis, q);
    }
  }
  auto sphere = [&](double R, int material) {
    ContactShape c;
    c.kind = Kind::sphere;
    c.radius = R;
    c.material = material;
    const double m = kDensity * 4.0 / 3.0 * std::numbers::pi * R * R * R;
    return std::pair{c, BodyInertia{m, Vec3::Constant(0.4 * m * R * R)}};
  };
  for (int i = 0; i < spheres; ++i) {
    const auto [c, b] = sphere(test::uniform(rng, 0.3e-3, 0.5e-3), i % 2);
    random_motion(c, b, inside(0.2e-3), Quat::Identity());
  }
  const auto [floor_sphere, floor_inertia] = sphere(0.4e-3, 0);
  random_motion(floor_sphere, floor_inertia, Vec3(0.0, 0.0, 0.38e-3), Quat::Identity());
  ContactShape across = element(fibers, 0, h);
  across.radius = r;
  random_motion(across, element_inertia(h), Vec3(0.0, 0.3e-3, 0.5 * height + 0.35e-3),
                rotation_from_z(Vec3(1.0, 0.2, 0.1).normalized()));
  ContactShape side = element(fibers + 1, 0, h);
  side.radius = r;
  random_motion(side, element_inertia(h), Vec3(container - 0.38e-3, 0.0, 0.5 * height - 1.5e-3),
                Quat::Identity());
  BodyInertia plate{0.1, Vec3::Constant(1e-6), Motion::along_axis, Vec3::UnitZ()};
  ContactShape p;
  p.kind = Kind::plate;
  sc.add(p, plate, Vec3(0.0, 0.0, 0.5 * height), Quat::Identity());
  ContactWall cylinder;
  cylinder.kind = ContactWall::Kind::cylinder;
  cylinder.cylinder = {Vec3::Zero(), Vec3::UnitZ(), container};
  cylinder.material = 1;
  sc.walls = {plane_wall(Vec3::Zero(), Vec3::UnitZ()), cylinder};
  sc.settings.skin = 0.2e-3;
  return sc;
}

/// Kinematic move: x += v dt, q = exp(w dt) q.
void move(State& s, double dt) {
  for (std::size_t i = 0; i < s.size(); ++i) {
    s.x[i] += dt * s.v[i];
    s.q[i] = (quat_exp(dt * s.w[i]) * s.q[i]).normalized();
  }
}

Forces forces_at(const ContactModel& m, double t, const State& s) {
  Forces f;
  f.reset(s.size());
  m.add_forces(t, s, f);
  return f;
}

/// One symplectic Euler step of the bodies under the contacts and gravity, then the commit;
/// returns the contact forces it used (at the start of the step).
Forces step(ContactModel& m, const Scene& sc, State& s, double& t, double dt) {
  const Forces f = forces_at(m, t, s);
  for (std::size_t i = 0; i < s.size(); ++i) {
    const BodyInertia& b = sc.inertia[i];
    Vec3 force = f.force[i] + b.mass * sc.gravity, torque = f.torque[i];
    constrain(b, force, torque);
    if (b.motion == Motion::fixed) continue;
    s.v[i] += (dt / b.mass) * force;
    s.w[i] += dt * (world_inertia(s.q[i], b.moments).inverse() * torque);
    s.x[i] += dt * s.v[i];
    s.q[i] = (quat_exp(dt * s.w[i]) * s.q[i]).normalized();
  }
  t += dt;
  m.commit_step(t, dt, s);
  return f;
}

bool same_bits(const Vec3& a, const Vec3& b) {
  return std::memcmp(a.data(), b.data(), sizeof(double) * 3) == 0;
}

bool same_forces(const Forces& a, const Forces& b) {
  if (a.force.size() != b.force.size()) return false;
  for (std::size_t i = 0; i < a.force.size(); ++i)
    if (!same_bits(a.force[i], b.force[i]) || !same_bits(a.torque[i], b.torque[i])) return false;
  return std::memcmp(&a.dissipation_power, &b.dissipation_power, sizeof(double)) == 0;
}

void expect_equal_forces(const Forces& a, const Forces& b) {
  ASSERT_EQ(a.force.size(), b.force.size());
  for (std::size_t i = 0; i < a.force.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      EXPECT_EQ(a.force[i][c], b.force[i][c]) << "body " << i;
      EXPECT_EQ(a.torque[i][c], b.torque[i][c]) << "body " << i;
    }
  EXPECT_EQ(a.dissipation_power, b.dissipation_power);
}

void expect_same_records(const std::vector<SavedContact>& a, const std::vector<SavedContact>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(a[i].body_a, b[i].body_a);
    EXPECT_EQ(a[i].body_b, b[i].body_b);
    EXPECT_EQ(a[i].slot, b[i].slot);
    EXPECT_TRUE(same_bits(a[i].tangential_displacement, b[i].tangential_displacement));
    EXPECT_EQ(a[i].sliding, b[i].sliding);
    EXPECT_TRUE(same_bits(a[i].v_rel, b[i].v_rel));
    EXPECT_EQ(a[i].spin, b[i].spin);
    EXPECT_EQ(a[i].t, b[i].t);
  }
}

/// Restores the OpenMP thread count on scope exit.
struct ThreadCount {
  int saved = omp_get_max_threads();
  ~ThreadCount() { omp_set_num_threads(saved); }
};

// --- contact_forces() -----------------------------------------------------------------------

TEST(ContactForceSamples, SumToAddForcesPerBodyAndToTargetNormalForces) {
  const Scene sc = bed(8, 6, 2.5e-3, 4e-3, 11);
  ContactModel m = sc.model(sc.state);
  State s = sc.state;
  const double dt = 2e-6;
  double t = 0.0;
  for (int k = 0; k < 3; ++k) {  // springs with history
    move(s, dt);
    t += dt;
    m.commit_step(t, dt, s);
  }
  // At the committed state: one entry per record.
  EXPECT_EQ(static_cast<std::int64_t>(m.contact_forces(t, s).size()),
            m.statistics().active_contacts);
  // At a trial state (moved on, other velocities), as add_forces() takes it.
  std::mt19937 rng(5);
  move(s, 0.5 * dt);
  for (std::size_t i = 0; i < s.size(); ++i) s.v[i] += test::random_vec(rng, 1e-2);
  const double t_trial = t + 0.5 * dt;
  const Forces f = forces_at(m, t_trial, s);
  const std::vector<ContactForceSample> samples = m.contact_forces(t_trial, s);
  ASSERT_GE(samples.size(), 15u);

  std::vector<Vec3> force(s.size(), Vec3::Zero()), torque(s.size(), Vec3::Zero());
  std::vector<double> scale(s.size(), 0.0);
  std::vector<int> plate_slot(s.size(), -1);
  int plates = 0;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (sc.shapes[i].kind == Kind::plate) plate_slot[i] = plates++;
  std::vector<double> normal_sums(plates + sc.walls.size(), 0.0), normal_scale(normal_sums);
  for (const ContactForceSample& e : samples) {
    ASSERT_GE(e.body_a, 0);
    ASSERT_LT(e.body_a, static_cast<int>(s.size()));
    EXPECT_NEAR(e.normal.norm(), 1.0, 1e-14);
    EXPECT_GE(e.normal_force, 0.0);
    // normal from a to b, force_on_b along it: |F . n - F_n| at round-off of |F|
    EXPECT_NEAR(e.force_on_b.dot(e.normal), e.normal_force, 1e-13 * e.force_on_b.norm());
    force[e.body_a] -= e.force_on_b;
    torque[e.body_a] -= (e.point - s.x[e.body_a]).cross(e.force_on_b);
    scale[e.body_a] += e.force_on_b.norm();
    if (e.body_b >= 0) {
      force[e.body_b] += e.force_on_b;
      torque[e.body_b] += (e.point - s.x[e.body_b]).cross(e.force_on_b);
      scale[e.body_b] += e.force_on_b.norm();
    }
    const int target = e.body_b < 0 ? plates + (-1 - e.body_b) : plate_slot[e.body_a];
    if (target >= 0) {
      normal_sums[target] += e.normal_force;
      normal_scale[target] += e.force_on_b.norm();
    }
    if (e.body_b < 0) {  // a wall is b: the normal points from the particle into it
      const ContactWall& w = sc.walls[-1 - e.body_b];
      if (w.kind == ContactWall::Kind::plane) {
        EXPECT_LT(e.normal.dot(w.plane.normal), 0.0);
      }
    }
  }
  for (std::size_t i = 0; i < s.size(); ++i) {
    SCOPED_TRACE(i);
    EXPECT_LE((force[i] - f.force[i]).norm(), 1e-13 * scale[i]);
    EXPECT_LE((torque[i] - f.torque[i]).norm(), 1e-13 * scale[i] * 5e-3);
    EXPECT_EQ(scale[i] == 0.0, f.force[i] == Vec3::Zero());
  }
  const std::vector<double> targets = m.target_normal_forces(t_trial, s);
  ASSERT_EQ(targets.size(), normal_sums.size());
  for (std::size_t k = 0; k < targets.size(); ++k) {
    SCOPED_TRACE(k);
    EXPECT_GT(targets[k], 0.0) << "every plate and wall is loaded";
    EXPECT_NEAR(normal_sums[k], targets[k], 1e-13 * normal_scale[k]);
  }
}

TEST(ContactForceSamples, AreTheSameForEveryThreadCount) {
  // Above the parallel threshold (1000 pairs + bodies): bit for bit, in the same order.
  const ThreadCount restore;
  const Scene sc = bed(100, 200, 8e-3, 12e-3, 3);
  auto run = [&](int threads) {
    omp_set_num_threads(threads);
    ContactModel m = sc.model(sc.state);
    EXPECT_GT(m.statistics().candidate_pairs + static_cast<std::int64_t>(sc.state.size()), 1000);
    State s = sc.state;
    for (int k = 1; k <= 2; ++k) {
      move(s, 2e-6);
      m.commit_step(k * 2e-6, 2e-6, s);
    }
    move(s, 1e-6);
    return m.contact_forces(5e-6, s);
  };
  const std::vector<ContactForceSample> serial = run(1);
  EXPECT_GT(serial.size(), 300u);
  for (const int threads : {2, 3}) {
    SCOPED_TRACE(threads);
    const std::vector<ContactForceSample> r = run(threads);
    ASSERT_EQ(r.size(), serial.size());
    for (std::size_t k = 0; k < r.size(); ++k) {
      EXPECT_EQ(r[k].body_a, serial[k].body_a);
      EXPECT_EQ(r[k].body_b, serial[k].body_b);
      EXPECT_EQ(r[k].slot, serial[k].slot);
      EXPECT_TRUE(same_bits(r[k].point, serial[k].point));
      EXPECT_TRUE(same_bits(r[k].normal, serial[k].normal));
      EXPECT_TRUE(same_bits(r[k].force_on_b, serial[k].force_on_b));
      EXPECT_EQ(r[k].normal_force, serial[k].normal_force);
    }
  }
}

// --- saving and restoring the history -------------------------------------------------------

/// (a) One element lying almost flat on a plane wall (both caps touching), pressed by a strong
/// gravity, sliding along its axis and spinning about the normal: friction stops it within about
/// 130 steps, then the springs stick.
Scene element_on_wall() {
  Scene sc;
  const Quat q = quat_exp(Vec3(0.0, 0.5 * std::numbers::pi + 2e-4, 0.0));
  const double lift = kHalf * std::abs((q * Vec3::UnitZ()).z());
  sc.add(element(0, 0), element_inertia(), Vec3(0.0, 0.0, kRadius - 1e-6 + lift), q,
         Vec3(0.05, 0.01, 0.0), Vec3(0.0, 0.0, 5.0));
  sc.walls = {plane_wall(Vec3::Zero(), Vec3::UnitZ())};
  sc.gravity = Vec3(0.0, 0.0, -1000.0);
  return sc;
}

/// (b) Two elements of different fibers crossed at 60 degrees: the lower one fixed, the upper
/// one pressed onto it by a strong gravity and pushed sideways slowly enough to stick.
Scene crossed_elements() {
  Scene sc;
  BodyInertia fixed = element_inertia();
  fixed.motion = Motion::fixed;
  sc.add(element(0, 0), fixed, Vec3::Zero(), rotation_from_z(Vec3::UnitX()));
  const Vec3 axis(std::cos(std::numbers::pi / 3.0), std::sin(std::numbers::pi / 3.0), 0.0);
  sc.add(element(1, 0), element_inertia(), Vec3(0.0, 0.0, 2.0 * kRadius - 1.2e-6),
         rotation_from_z(axis), Vec3(2e-3, 0.0, 0.0), Vec3(0.0, 0.0, 1.0));
  sc.gravity = Vec3(0.0, 0.0, -1000.0);
  return sc;
}

/// Model A runs `before` steps, saves; B (fresh at that state, history restored) and C (fresh,
/// no history) run on with A for `after` steps. A and B agree bit for bit, C does not.
std::vector<SavedContact> expect_continues_exactly(const Scene& sc, int before, int after,
                                                   double dt, bool with_list_state) {
  ContactModel a = sc.model(sc.state);
  State s = sc.state;
  double t = 0.0;
  for (int k = 0; k < before; ++k) step(a, sc, s, t, dt);
  const std::vector<SavedContact> saved = a.saved_history();
  EXPECT_FALSE(saved.empty());

  ContactModel b = sc.model(s);
  b.restore_history(saved, s, with_list_state ? &a.list_state() : nullptr);
  expect_same_records(b.saved_history(), saved);  // round trip
  EXPECT_EQ(b.statistics().active_contacts, a.statistics().active_contacts);
  EXPECT_EQ(b.step_limit(s), a.step_limit(s));  // recomputed, not left from the constructor
  ContactModel c = sc.model(s);

  State sa = s, sb = s, sc_ = s;
  double ta = t, tb = t, tc = t;
  bool c_differs = false;
  for (int k = 0; k < after; ++k) {
    SCOPED_TRACE(k);
    const Forces fa = step(a, sc, sa, ta, dt);
    const Forces fb = step(b, sc, sb, tb, dt);
    const Forces fc = step(c, sc, sc_, tc, dt);
    expect_equal_forces(fa, fb);
    EXPECT_EQ(a.step_limit(sa), b.step_limit(sb));
    c_differs = c_differs || !same_forces(fa, fc);
    if (::testing::Test::HasFailure()) break;
  }
  for (std::size_t i = 0; i < s.size(); ++i) {
    EXPECT_TRUE(same_bits(sa.x[i], sb.x[i]));
    EXPECT_TRUE(same_bits(sa.v[i], sb.v[i]));
    EXPECT_TRUE(same_bits(sa.w[i], sb.w[i]));
  }
  expect_same_records(b.saved_history(), a.saved_history());
  EXPECT_TRUE(c_differs) << "without the history the run must differ (or the test proves nothing)";
  return saved;
}

TEST(ContactSnapshot, ElementSlidingOnAWallContinuesExactly) {
  const Scene sc = element_on_wall();
  const std::vector<SavedContact> sliding = expect_continues_exactly(sc, 40, 120, 1e-6, true);
  ASSERT_EQ(sliding.size(), 2u) << "both caps touch";
  for (const SavedContact& r : sliding) {
    EXPECT_EQ(r.body_a, 0);
    EXPECT_EQ(r.body_b, -1) << "wall 0 is b";
    EXPECT_TRUE(r.sliding);
  }
  EXPECT_EQ(sliding[0].slot, 0);
  EXPECT_EQ(sliding[1].slot, 1);
  // The spring of the element relative to the wall (a relative to b negated): b is the wall.
  EXPECT_LT(sliding[0].v_rel.x(), 0.0);
}

TEST(ContactSnapshot, ElementStuckOnAWallContinuesExactly) {
  const Scene sc = element_on_wall();
  const std::vector<SavedContact> stuck = expect_continues_exactly(sc, 250, 100, 1e-6, false);
  ASSERT_EQ(stuck.size(), 2u);
  for (const SavedContact& r : stuck) EXPECT_FALSE(r.sliding);
}

TEST(ContactSnapshot, CrossedElementsStickingContinueExactly) {
  const Scene sc = crossed_elements();
  for (const bool with_list_state : {true, false}) {
    SCOPED_TRACE(with_list_state);
    const std::vector<SavedContact> saved =
        expect_continues_exactly(sc, 60, 120, 1e-6, with_list_state);
    ASSERT_FALSE(saved.empty());
    for (const SavedContact& r : saved) {
      EXPECT_EQ(r.body_a, 0);
      EXPECT_EQ(r.body_b, 1);
      EXPECT_FALSE(r.sliding);
      EXPECT_GT(r.tangential_displacement.norm(), 0.0);
    }
  }
}

TEST(ContactSnapshot, BedWithListRebuildsContinuesExactlyFromTheSavedList) {
  // Many contacts per body (the order of a body's sums matters) and prescribed motion fast
  // enough to rebuild the list every few steps; saved between two builds, so the saving
  // model's list is not one built at the saved state.
  const Scene sc = bed(30, 40, 4e-3, 6e-3, 7, 0.5);
  const double dt = 2e-5;
  ContactModel a = sc.model(sc.state);
  State s = sc.state;
  double t = 0.0;
  auto advance = [&](ContactModel& m, State& x, double& time) {
    move(x, dt);
    time += dt;
    const Forces f = forces_at(m, time, x);
    m.commit_step(time, dt, x);
    return f;
  };
  std::int64_t builds = a.statistics().list_builds;
  int k = 0;
  for (; k < 40 && (a.statistics().list_builds == builds || same_bits(a.list_state().x[0], s.x[0]));
       ++k)
    advance(a, s, t);
  ASSERT_GT(a.statistics().list_builds, builds);
  ASSERT_FALSE(same_bits(a.list_state().x[0], s.x[0])) << "saved between two builds";
  ASSERT_GT(a.statistics().active_contacts, 40);

  ContactModel b = sc.model(s);
  b.restore_history(a.saved_history(), s, &a.list_state());
  expect_same_records(b.saved_history(), a.saved_history());
  EXPECT_EQ(b.step_limit(s), a.step_limit(s));
  builds = a.statistics().list_builds;
  const std::int64_t b_builds = b.statistics().list_builds;
  State sb = s;
  double tb = t;
  for (int j = 0; j < 30; ++j) {
    SCOPED_TRACE(j);
    expect_equal_forces(advance(a, s, t), advance(b, sb, tb));
    EXPECT_EQ(a.step_limit(s), b.step_limit(sb));
    if (::testing::Test::HasFailure()) break;
  }
  EXPECT_GT(a.statistics().list_builds, builds) << "the continuation rebuilds the list";
  EXPECT_EQ(a.statistics().list_builds - builds, b.statistics().list_builds - b_builds);
  expect_same_records(b.saved_history(), a.saved_history());
}

TEST(ContactSnapshot, RefusesRecordsThatDoNotFitTheState) {
  const Scene sc = crossed_elements();
  ContactModel a = sc.model(sc.state);
  State s = sc.state;
  double t = 0.0;
  for (int k = 0; k < 20; ++k) step(a, sc, s, t, 1e-6);
  const std::vector<SavedContact> saved = a.saved_history();
  ASSERT_FALSE(saved.empty());
  auto message = [](ContactModel& m, const std::vector<SavedContact>& records, const State& at) {
    try {
      m.restore_history(records, at);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  // Not a candidate: the upper element lifted 5 mm off (beyond bounding spheres and skin).
  State far = s;
  far.x[1].z() += 5e-3;
  ContactModel b = sc.model(far);
  const std::string not_candidate = message(b, saved, far);
  EXPECT_NE(not_candidate.find("bodies 0 and 1"), std::string::npos) << not_candidate;
  EXPECT_NE(not_candidate.find("candidate"), std::string::npos) << not_candidate;
  EXPECT_TRUE(b.saved_history().empty()) << "records as they were";
  // A candidate that does not touch: lifted by less than the skin.
  State near = s;
  near.x[1].z() += 0.05e-3;
  ContactModel c = sc.model(near);
  EXPECT_NE(message(c, saved, near).find("does not touch"), std::string::npos);
  // A slot that does not touch, a pair the other way round, a duplicate.
  ContactModel d = sc.model(s);
  std::vector<SavedContact> bad = saved;
  bad[0].slot = 7;
  EXPECT_NE(message(d, bad, s).find("slot 7"), std::string::npos);
  bad = saved;
  std::swap(bad[0].body_a, bad[0].body_b);
  EXPECT_NE(message(d, bad, s).find("(b, a)"), std::string::npos);
  bad = saved;
  bad.push_back(saved[0]);
  EXPECT_NE(message(d, bad, s).find("saved twice"), std::string::npos);
  bad = saved;
  bad[0].body_b = -1;  // no walls
  EXPECT_NE(message(d, bad, s).find("no such body or wall"), std::string::npos);
  // And the records it had stay: a good restore, then a bad one.
  d.restore_history(saved, s);
  EXPECT_FALSE(message(d, bad, s).empty());
  expect_same_records(d.saved_history(), saved);
}

}  // namespace
}  // namespace fiberdem
