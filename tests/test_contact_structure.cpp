// The parts of ContactModel (pair kinds, Verlet list, ordered parallel passes, evaluation cache)
// on a dense mixed scene with every pair kind: the gap function bounds the narrow phase, the list
// holds exactly the pairs within the skin with their incidence, a commit after add_forces at the
// same positions gives what a commit alone gives, the step limit at an uncached state is the
// committed one, and nothing depends on the OpenMP thread count.

#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <numbers>
#include <random>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "contact/contact_model.hpp"
#include "contact/pair_kinds.hpp"
#include "contact/verlet_list.hpp"
#include "test_support.hpp"

namespace fiberdem {
namespace {

using Kind = ContactShape::Kind;

/// Fibers of 4 elements and spheres at random in a cylinder (radius 8 mm, floor z = 0, 12 mm
/// high; solid fraction about 0.25, so many overlaps), a load-cell plate at mid height, a fixed
/// sphere, random velocities and spins: every pair kind touches.
struct Scene {
  std::vector<ContactShape> shapes;
  std::vector<BodyInertia> inertia;
  std::vector<ContactWall> walls;
  std::vector<ContactMaterial> materials{{1e8, 0.3, 0.5, 0.4}, {2e8, 0.25, 0.7, 0.3}};
  ContactSettings settings;
  State state;

  ContactModel model() const {
    return ContactModel(shapes, inertia, walls, materials, settings, state);
  }
  std::vector<double> bounds() const {
    std::vector<double> b;
    for (const ContactShape& c : shapes) b.push_back(bounding_radius(c));
    return b;
  }
};

constexpr double kContainer = 8e-3, kHeight = 12e-3;

Scene mixed_scene(int fibers = 100, int spheres = 200, unsigned seed = 3) {
  std::mt19937 rng(seed);
  Scene sc;
  const double r = 0.5e-3, h = 0.5e-3, offset = 0.1e-3, rho = 1200.0;
  const double mass = rho * std::numbers::pi * r * r * 2.0 * h;
  auto add = [&](const ContactShape& c, const BodyInertia& b, const Vec3& x, const Quat& q) {
    sc.shapes.push_back(c);
    sc.inertia.push_back(b);
    sc.state.x.push_back(x);
    sc.state.q.push_back(q);
    sc.state.v.push_back(test::random_vec(rng, 0.05));
    sc.state.w.push_back(test::random_vec(rng, 20.0));
  };
  auto inside = [&](double margin) {
    Vec3 p;
    do {
      const double z = test::uniform(rng, 0.2e-3, kHeight),  // sequenced: see test_support.hpp
          y = test::uniform(rng, -kContainer, kContainer),
                   x = test::uniform(rng, -kContainer, kContainer);
      p = Vec3(x, y, z);
    } while (std::hypot(p.x(), p.y()) > kContainer - margin);
    return p;
  };
  for (int f = 0; f < fibers; ++f) {
    const Quat q = test::random_quat(rng);
    const Vec3 axis = q * Vec3::UnitZ();
    const Vec3 start = inside(0.4e-3);
    for (int e = 0; e < 4; ++e) {
      ContactShape c{Kind::element, r, h, Vec3::UnitZ(), f % 2, f, e};
      c.centre_offset = e == 0 ? offset : e == 3 ? -offset : 0.0;
      const Vec3 mid = start + (2.0 * h * (e + 0.5)) * axis;
      BodyInertia b{mass, Vec3(2e-11, 2e-11, 1e-11)};
      add(c, b, mid - q * Vec3(0.0, 0.0, c.centre_offset), q);
    }
  }
  for (int i = 0; i < spheres; ++i) {
    const double R = test::uniform(rng, 0.3e-3, 0.5e-3), m = rho * 4.0 / 3.0 * 3.14159 * R * R * R;
    BodyInertia b{m, Vec3::Constant(0.4 * m * R * R)};
    if (i == 0) b.motion = Motion::fixed;
    add(ContactShape{Kind::sphere, R, 0.0, Vec3::UnitZ(), i % 2}, b, inside(0.2e-3),
        Quat::Identity());
  }
  BodyInertia plate{0.1, Vec3::Constant(1e-6), Motion::along_axis, Vec3::UnitZ()};
  add(ContactShape{Kind::plate, 0.0, 0.0, Vec3::UnitZ(), 0}, plate, Vec3(0.0, 0.0, 0.5 * kHeight),
      Quat::Identity());
  ContactWall floor;
  floor.kind = ContactWall::Kind::plane;
  floor.plane = {Vec3::Zero(), Vec3::UnitZ()};
  ContactWall side;
  side.kind = ContactWall::Kind::cylinder;
  side.cylinder = {Vec3::Zero(), Vec3::UnitZ(), kContainer};
  side.material = 1;
  sc.walls = {floor, side};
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

/// The velocities a velocity Verlet step predicts before the forces at the new positions.
State predicted(const State& s, std::mt19937& rng) {
  State p = s;
  for (std::size_t i = 0; i < s.size(); ++i) {
    p.v[i] += test::random_vec(rng, 1e-3);
    p.w[i] += test::random_vec(rng, 1.0);
  }
  return p;
}

Forces forces_at(const ContactModel& m, double t, const State& s) {
  Forces f;
  f.reset(s.size());
  m.add_forces(t, s, f);
  return f;
}

template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

bool same_forces(const Forces& a, const Forces& b) {
  return same_bits(a.force, b.force) && same_bits(a.torque, b.torque) &&
         same_bits(a.dissipation_power, b.dissipation_power);
}

/// Restores the OpenMP thread count on scope exit.
struct ThreadCount {
  int saved = omp_get_max_threads();
  ~ThreadCount() { omp_set_num_threads(saved); }
};

// --- pair kinds and the Verlet list -----------------------------------------------------------

/// Calls f(pair) for every pair of the scene that may touch: body pairs (no two plates, no two
/// elements of one fiber) and every particle against both walls.
template <class F>
void for_each_scene_pair(const Scene& sc, F&& f) {
  const int n = static_cast<int>(sc.shapes.size());
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      const ContactShape &si = sc.shapes[i], &sj = sc.shapes[j];
      if (si.kind == Kind::plate && sj.kind == Kind::plate) continue;
      if (si.kind == Kind::element && sj.kind == Kind::element && si.fiber == sj.fiber) continue;
      f(body_pair(sc.shapes, i, j));
    }
    if (sc.shapes[i].kind != Kind::plate)
      for (int w = 0; w < 2; ++w) f(wall_pair(sc.walls, w, sc.shapes, i));
  }
}

TEST(ContactPairKinds, GapFunctionBoundsTheNarrowPhaseForEveryKind) {
  // Over all pairs of the scene: where the narrow phase finds a touching point, the
  // bounding-sphere gap is negative (it never exceeds the true gap), and every kind touches.
  const Scene sc = mixed_scene();
  const std::vector<double> bounds = sc.bounds();
  const PairContext ctx{sc.shapes, sc.walls, bounds};
  std::vector<Capsule> capsules(sc.state.size());
  fill_capsules(sc.shapes, sc.state, capsules, 0, capsules.size());
  std::array<int, pair_kind_count> touching{};
  for_each_scene_pair(sc, [&](const ContactPair& p) {
    if (p.a >= 0) {
      // ordered: a plate first, a sphere before an element, else by index
      const Kind ka = sc.shapes[p.a].kind, kb = sc.shapes[p.b].kind;
      EXPECT_TRUE(ka == Kind::plate || (ka == Kind::sphere && kb == Kind::element) ||
                  (ka == kb && p.a < p.b));
    }
    const ContactPoints points = touching_points(ctx, p, sc.state, capsules);
    if (points.count == 0) return;
    ++touching[static_cast<int>(p.kind)];
    EXPECT_LT(pair_gap(ctx, p, sc.state).gap, 0.0)
        << pair_kind(p.kind).name << " " << p.a << " " << p.b;
  });
  for (int k = 0; k < pair_kind_count; ++k)
    EXPECT_GT(touching[k], 0) << pair_kinds[k].name << " never touches in the scene";
}

TEST(ContactPairKinds, SurfaceGapIsTheNarrowPhasesAndBoundsItsClosingSpeed) {
  // Over all pairs of the scene, every kind: the surface gap is never below the bounding-sphere
  // gap; it is <= 0 exactly where the narrow phase finds a touching point (up to round-off); the
  // narrow phase's separation of a pair it finds apart is a lower bound on it; and over a short
  // kinematic move (x += v dt, q = exp(w dt) q) it closes no faster than its closing-speed bound
  // (to 0.1 %: the second-order terms, the spins turning the caps' velocities and a wall's
  // curvature turning its normal, are a few 1e-12 m over the 1 us move).
  const Scene sc = mixed_scene();
  const std::vector<double> bounds = sc.bounds();
  const PairContext ctx{sc.shapes, sc.walls, bounds};
  const double dt = 1e-6;
  State later = sc.state;
  move(later, dt);
  std::vector<Capsule> capsules(sc.state.size()), moved(sc.state.size());
  fill_capsules(sc.shapes, sc.state, capsules, 0, capsules.size());
  fill_capsules(sc.shapes, later, moved, 0, moved.size());
  std::array<int, pair_kind_count> apart{}, separated{};
  int closing = 0;
  for_each_scene_pair(sc, [&](const ContactPair& p) {
    const std::string name =
        std::string(pair_kind(p.kind).name) + " " + std::to_string(p.a) + " " + std::to_string(p.b);
    const ContactPoints points = touching_points(ctx, p, sc.state, capsules);
    const PairGap g = surface_gap(ctx, p, sc.state, capsules);
    EXPECT_GE(g.gap, pair_gap(ctx, p, sc.state).gap - 1e-12) << name;
    if (points.count > 0) {
      EXPECT_LE(g.gap, 1e-12) << name;
      return;
    }
    EXPECT_GE(g.gap, -1e-12) << name;
    EXPECT_LE(points.separation, g.gap + 1e-12) << name;
    ++apart[static_cast<int>(p.kind)];
    if (points.separation > 0.0) ++separated[static_cast<int>(p.kind)];
    const double change = surface_gap(ctx, p, later, moved).gap - g.gap;
    if (change < 0.0) ++closing;
    EXPECT_GE(change, -g.closing * dt - 1e-3 * std::abs(change) - 1e-12)
        << name << ": closes at " << -change / dt << " m/s, bound " << g.closing;
  });
  for (int k = 0; k < pair_kind_count; ++k)
    EXPECT_GT(apart[k], 0) << pair_kinds[k].name << " is never apart in the scene";
  EXPECT_GT(separated[static_cast<int>(PairKind::element_element)], 0);
  EXPECT_GT(closing, 100);
}

TEST(ContactModel, NeighboursSideBySideLimitTheStepByTheirSurfaceGap) {
  // Two parallel elements 0.2 mm apart, closing at 0.01 m/s: their bounding spheres overlap, but
  // their surfaces cannot meet before the gap has halved, so they limit the step to that time
  // (10 ms), not to a fraction of the Hertz time (about 2 us) as if they were touching; 0.1
  // micrometre apart they may touch within the step and limit it to the time the gap takes to
  // halve (5 us) or more.
  Scene sc;
  const double r = 0.5e-3, h = 0.5e-3;
  const Quat along_x = Quat(Eigen::AngleAxisd(0.5 * std::numbers::pi, Vec3::UnitY()));
  for (int f = 0; f < 2; ++f) {
    sc.shapes.push_back(ContactShape{Kind::element, r, h, Vec3::UnitZ(), 0, f, 0});
    sc.inertia.push_back(BodyInertia{1e-6, Vec3(1e-12, 1e-12, 5e-13)});
    sc.state.x.push_back(Vec3(0.0, f * (2.0 * r + 0.2e-3), 0.0));
    sc.state.q.push_back(along_x);
    sc.state.v.push_back(Vec3(0.0, f == 0 ? 0.005 : -0.005, 0.0));
    sc.state.w.push_back(Vec3::Zero());
  }
  sc.settings.skin = 0.5e-3;
  const ContactModel apart = sc.model();
  EXPECT_NEAR(apart.step_limit(sc.state), 0.5 * 0.2e-3 / 0.01, 1e-12);
  sc.state.x[1].y() = 2.0 * r + 1e-7;
  const ContactModel near = sc.model();
  const double limit = near.step_limit(sc.state);
  EXPECT_GE(limit, 0.5 * 1e-7 / 0.01 * (1.0 - 1e-6));
  EXPECT_LT(limit, 1e-5);
  // At rest 10 micrometres apart under gravity's floor speed (a packed bed): they still limit
  // the step to the time the gap takes to halve at that speed, whichever gap finds them apart.
  sc.state.x[1].y() = 2.0 * r + 1e-5;
  sc.state.v[0].setZero(), sc.state.v[1].setZero();
  sc.settings.min_normal_speed = 0.1;
  ContactModel resting = sc.model();
  ExplicitStepPolicy policy;
  policy.ceiling = 1e-3;  // (an integrator's cap, below the limits of everything else here)
  resting.set_step_policy(policy);
  const double rest_limit = resting.step_limit(sc.state);
  EXPECT_TRUE(std::isfinite(rest_limit));
  EXPECT_LE(rest_limit, 0.5 * 1e-5 / 0.1 * (1.0 + 1e-9));
}

TEST(ContactVerletList, HoldsExactlyThePairsWithinTheSkinWithTheirIncidence) {
  const Scene sc = mixed_scene();
  const std::vector<double> bounds = sc.bounds();
  const PairContext ctx{sc.shapes, sc.walls, bounds};
  const double skin = sc.settings.skin;
  VerletList list(sc.shapes, skin);
  list.build(ctx, sc.state);
  // Brute force: every particle pair within bound + bound + skin (same-fiber elements within
  // the exclusion span excepted), every plate and wall pair with a gap below the skin.
  std::set<std::pair<int, int>> expected, found;
  const int n = static_cast<int>(sc.shapes.size());
  for (int i = 0; i < n; ++i) {
    const ContactShape& si = sc.shapes[i];
    if (si.kind == Kind::plate) continue;
    for (int j = i + 1; j < n; ++j) {
      const ContactShape& sj = sc.shapes[j];
      if (sj.kind == Kind::plate) continue;
      if (si.kind == Kind::element && sj.kind == Kind::element && si.fiber == sj.fiber) {
        // (Elements only: a sphere's zero half-length would make the span infinite.)
        const int span = std::max(
            1, static_cast<int>(std::ceil((2.0 * si.radius + skin) / (2.0 * si.half_length))));
        if (std::abs(si.element - sj.element) <= span) continue;
      }
      const double reach = bounds[i] + bounds[j] + skin;
      if ((sc.state.x[i] - sc.state.x[j]).squaredNorm() <= reach * reach)
        expected.insert({body_pair(sc.shapes, i, j).a, body_pair(sc.shapes, i, j).b});
    }
    for (int p = 0; p < n; ++p)
      if (sc.shapes[p].kind == Kind::plate &&
          pair_gap(ctx, body_pair(sc.shapes, p, i), sc.state).gap < skin)
        expected.insert({p, i});
    for (int w = 0; w < 2; ++w)
      if (pair_gap(ctx, wall_pair(sc.walls, w, sc.shapes, i), sc.state).gap < skin)
        expected.insert({-1 - w, i});
  }
  for (const ContactPair& p : list.pairs()) {
    EXPECT_TRUE(found.insert({p.a, p.b}).second) << "pair twice: " << p.a << " " << p.b;
    const ContactPair again =
        p.a < 0 ? wall_pair(sc.walls, -1 - p.a, sc.shapes, p.b) : body_pair(sc.shapes, p.a, p.b);
    EXPECT_EQ(again.kind, p.kind);
  }
  EXPECT_EQ(found, expected);
  EXPECT_GT(list.size(), 2000u);

  // Incidence: each body's pairs, increasing.
  std::vector<std::vector<int>> incident(sc.shapes.size());
  for (std::size_t k = 0; k < list.size(); ++k) {
    const ContactPair& p = list.pairs()[k];
    if (p.a >= 0) incident[p.a].push_back(static_cast<int>(k));
    incident[p.b].push_back(static_cast<int>(k));
  }
  for (std::size_t i = 0; i < sc.shapes.size(); ++i)
    EXPECT_EQ(std::vector<int>(list.incident_begin(i), list.incident_end(i)), incident[i]) << i;

  // Rebuild test: half the skin of translation, or of turn at the shape's reach.
  State s = sc.state;
  EXPECT_FALSE(list.needs_rebuild(sc.shapes, s));
  s.x[3].x() += 0.49 * skin;
  EXPECT_FALSE(list.needs_rebuild(sc.shapes, s));
  s.x[3].x() += 0.02 * skin;
  EXPECT_TRUE(list.needs_rebuild(sc.shapes, s));
  s = sc.state;
  const double reach = axis_reach(sc.shapes[0]);  // an end element
  for (const double f : {0.49, 0.51}) {
    s.q[0] = (quat_exp(Vec3(f * skin / reach, 0.0, 0.0)) * sc.state.q[0]).normalized();
    EXPECT_EQ(list.needs_rebuild(sc.shapes, s), f > 0.5) << f;
  }
}

// --- the evaluation cache ---------------------------------------------------------------------

TEST(ContactEvaluationCache, CommitAfterAddForcesGivesWhatACommitAloneGives) {
  // Velocity Verlet's order: forces at the new positions with predicted velocities, then the
  // commit at the same positions with the corrected ones. Model a reuses its narrow phase at
  // every commit, model b does its own; their records (seen through the forces with history,
  // the energy and the step limit of what follows) must agree bit for bit.
  const Scene sc = mixed_scene();
  const ContactModel init = sc.model();
  ContactModel a = init, b = init;
  std::mt19937 rng(11);
  State s = sc.state;
  const double dt = 2e-6;
  const int steps = 6;
  for (int k = 1; k <= steps; ++k) {
    move(s, dt);
    const double t = k * dt;
    const State trial = predicted(s, rng);
    forces_at(a, t, trial);
    a.commit_step(t, dt, s);
    b.commit_step(t, dt, s);
    SCOPED_TRACE(k);
    EXPECT_TRUE(same_bits(a.step_limit(s), b.step_limit(s)));
    EXPECT_TRUE(same_bits(a.elastic_energy(s), b.elastic_energy(s)));
    State next = predicted(s, rng);
    move(next, dt);
    EXPECT_TRUE(same_forces(forces_at(a, t + dt, next), forces_at(b, t + dt, next)));
    EXPECT_EQ(a.statistics().active_contacts, b.statistics().active_contacts);
  }
  // a skipped one narrow phase per commit
  EXPECT_EQ(a.statistics().reused_narrow_phases - b.statistics().reused_narrow_phases, steps);
  EXPECT_EQ(a.statistics().narrow_phases, b.statistics().narrow_phases);
  EXPECT_GT(a.statistics().active_contacts, 300);
  EXPECT_GT(a.elastic_energy(s), 0.0);
}

TEST(ContactEvaluationCache, StepLimitAtAnUncachedStateIsTheCommittedOne) {
  const Scene sc = mixed_scene();
  const ContactModel init = sc.model();
  std::mt19937 rng(5);
  State s = sc.state;
  move(s, 1e-6);
  ContactModel a = init;
  a.commit_step(1e-6, 1e-6, s);
  const double committed = a.step_limit(s);  // computed by the commit
  ASSERT_TRUE(std::isfinite(committed));
  ASSERT_GT(committed, 0.0);

  // A model that never saw s: its own narrow phase.
  const ContactModel fresh = init;
  const auto passes = fresh.statistics().narrow_phases;
  EXPECT_TRUE(same_bits(fresh.step_limit(s), committed));
  EXPECT_EQ(fresh.statistics().narrow_phases, passes + 1);

  // One that evaluated the forces at s's positions (other velocities): no narrow phase.
  const ContactModel evaluated = init;
  forces_at(evaluated, 1e-6, predicted(s, rng));
  const auto reused = evaluated.statistics().reused_narrow_phases;
  EXPECT_TRUE(same_bits(evaluated.step_limit(s), committed));
  EXPECT_EQ(evaluated.statistics().reused_narrow_phases, reused + 1);

  // Other velocities at the committed positions: what a model without the cache finds, from
  // the commit's narrow phase.
  const State sv = predicted(s, rng);
  const ContactModel other = init;
  const auto a_reused = a.statistics().reused_narrow_phases;
  EXPECT_TRUE(same_bits(a.step_limit(sv), other.step_limit(sv)));
  EXPECT_EQ(a.statistics().reused_narrow_phases, a_reused + 1);
}

TEST(ContactEvaluationCache, NoResultDependsOnTheThreadCount) {
  // Above the parallel threshold (1000 pairs + bodies); 1, 2 and 3 threads, and a pass that
  // reuses a narrow phase made by a team of another size. Everything bit for bit.
  const ThreadCount restore;
  const Scene sc = mixed_scene();
  struct Run {
    std::vector<Forces> forces;
    std::vector<double> values;
  };
  auto run = [&](int threads) {
    Run r;
    omp_set_num_threads(threads);
    ContactModel m = sc.model();
    EXPECT_GT(m.statistics().candidate_pairs + static_cast<std::int64_t>(sc.state.size()), 1000);
    std::mt19937 rng(2);
    State s = sc.state;
    const double dt = 2e-6;
    for (int k = 1; k <= 4; ++k) {
      move(s, dt);
      const double t = k * dt;
      omp_set_num_threads(threads);
      r.forces.push_back(forces_at(m, t, predicted(s, rng)));
      omp_set_num_threads(threads % 3 + 1);  // the commit's team differs from add_forces'
      m.commit_step(t, dt, s);
      r.values.push_back(m.step_limit(s));
      omp_set_num_threads(threads);
      r.values.push_back(m.step_limit(predicted(s, rng)));
      r.values.push_back(m.elastic_energy(s));
      for (const double f : m.target_normal_forces(t, s)) r.values.push_back(f);
    }
    r.values.push_back(static_cast<double>(m.statistics().active_contacts));
    return r;
  };
  const Run serial = run(1);
  EXPECT_GT(serial.values.back(), 300.0);
  for (const int threads : {2, 3}) {
    const Run r = run(threads);
    SCOPED_TRACE(threads);
    ASSERT_EQ(r.forces.size(), serial.forces.size());
    for (std::size_t k = 0; k < r.forces.size(); ++k)
      EXPECT_TRUE(same_forces(r.forces[k], serial.forces[k])) << k;
    ASSERT_EQ(r.values.size(), serial.values.size());
    for (std::size_t k = 0; k < r.values.size(); ++k)
      EXPECT_TRUE(same_bits(r.values[k], serial.values[k])) << k;
  }
}

}  // namespace
}  // namespace fiberdem
