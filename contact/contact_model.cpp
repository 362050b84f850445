#include "contact_model.hpp"

#include <omp.h>
#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "contact/closest_points.hpp"

namespace fiberdem {

namespace {

constexpr double inf = std::numeric_limits<double>::infinity();

/// Radius of a sphere about the body origin that holds the shape.
double bounding_radius(const ContactShape& c) {
  return c.kind == ContactShape::Kind::element
             ? c.radius + c.half_length + std::abs(c.centre_offset)
             : c.radius;
}

/// Reach of the shape from the body origin along a rotation (the lever arm of its farthest
/// axis point), m.
double axis_reach(const ContactShape& c) {
  return c.half_length + std::abs(c.centre_offset);
}

SpheroCylinder element_at(const ContactShape& c, const State& s, int i) {
  const Quat q = s.q[i].normalized();
  const Vec3 centre = s.x[i] + q * Vec3(0.0, 0.0, c.centre_offset);
  const Vec3 axis = q * Vec3(0.0, 0.0, c.half_length);
  return {centre - axis, centre + axis, c.radius};
}

// --- performance helpers -------------------------------------------------------------------
// The per-step loops (add_forces, commit_step, step_limit, build_list, needs_rebuild) run in
// parallel but give bit for bit the results of the plain serial loops, whatever the thread
// count: each thread takes one contiguous range of the items, in thread order; what a thread
// finds is kept in a list (in item order) and the lists are used in thread order, so every sum
// is formed in the serial order. Only max/min reductions are combined across threads.

/// Work below which a loop stays serial (the fork-join costs a few microseconds).
constexpr int parallel_pairs = 1000;
constexpr int parallel_bodies = 5000;

int team_for(std::size_t work, std::size_t threshold) {
  return work > threshold ? omp_get_max_threads() : 1;
}

/// Range [first, second) of part `part` of `parts` equal, contiguous, ordered parts of 0..n-1.
std::pair<std::size_t, std::size_t> part_range(std::size_t n, int part, int parts) {
  const std::size_t p = static_cast<std::size_t>(part), ps = static_cast<std::size_t>(parts);
  return {n * p / ps, n * (p + 1) / ps};
}

/// Per-thread result list, on its own cache lines.
template <class T>
struct alignas(64) ThreadList {
  std::vector<T> items;
};

/// What the pre-test of a pair needs of a body, on one cache line: axis midpoint, half axis (as
/// element_at() computes them, so start/end = x -/+ axis are element_at()'s bit for bit),
/// radius, and half length (< 0: not an element).
struct alignas(64) Capsule {
  Vec3 x;
  Vec3 axis;
  double radius;
  double half_length;
};

/// Scratch reused from call to call (per calling thread), so that a step allocates nothing.
std::vector<Capsule>& capsule_scratch() {
  thread_local std::vector<Capsule> capsules;
  return capsules;
}

/// The capsules of all bodies at state s, resized to s.size(). Called by all threads of a team
/// (each fills its part) after one of them resized it; ends without a barrier.
void fill_capsules(const std::vector<ContactShape>& shapes, const State& s,
                   std::vector<Capsule>& capsules, int part, int parts) {
  const auto [first, last] = part_range(shapes.size(), part, parts);
  for (std::size_t i = first; i < last; ++i) {
    const ContactShape& c = shapes[i];
    Capsule& k = capsules[i];
    k.x = s.x[i];
    k.radius = c.radius;
    if (c.kind == ContactShape::Kind::element) {
      const Quat q = s.q[i].normalized();  // as element_at()
      k.x = s.x[i] + q * Vec3(0.0, 0.0, c.centre_offset);
      k.axis = q * Vec3(0.0, 0.0, c.half_length);
      k.half_length = c.half_length;
    } else {
      k.axis = Vec3::Zero();
      k.half_length = -1.0;
    }
  }
}

/// False only where evaluate() finds no contact between two elements, so such a pair can be
/// skipped. Three conservative rejections, each with a margin (1e-9 relative, 1e-12 of the
/// coordinates) far above the rounding of either side: the bounding spheres,
/// |d| > h_a + h_b + r_a + r_b; separating axes along d = x_b - x_a, where the axes'
/// projections leave a gap |d| - (|axis_a.d| + |axis_b.d|) / |d| > r_a + r_b, and along
/// n = axis_a x axis_b, where they leave |d.n| / |n| > r_a + r_b (each way the axes are farther
/// apart than r_a + r_b). Then the narrow phase's own test on the same axes:
/// element_element_contacts() finds a contact exactly when the closest axis points are closer
/// than r_a + r_b.
bool elements_may_touch(const Capsule& a, const Capsule& b) {
  const double touch = a.radius + b.radius;
  const double margin = 1e-12 * (a.x.cwiseAbs().maxCoeff() + b.x.cwiseAbs().maxCoeff());
  const double reach = (a.half_length + b.half_length + touch) * (1.0 + 1e-9) + margin;
  const Vec3 d = b.x - a.x;
  const double d2 = d.squaredNorm();
  if (d2 > reach * reach) return false;
  const double dist = std::sqrt(d2);
  const double projected = std::abs(a.axis.dot(d)) + std::abs(b.axis.dot(d));
  const double gap_limit = touch * (1.0 + 1e-9) + 1e-9 * (a.half_length + b.half_length) + margin;
  if (d2 - projected > gap_limit * dist) return false;
  const Vec3 n = a.axis.cross(b.axis);  // both axes project to a point on n
  const double dn = d.dot(n);
  if (dn * dn > gap_limit * gap_limit * n.squaredNorm()) return false;
  return closest_points_segments(a.x - a.axis, a.x + a.axis, b.x - b.axis, b.x + b.axis).distance <
         touch;
}

/// The pair loops are bound by the random reads of the second body's capsule: ask for the one
/// `prefetch_ahead` pairs on early.
constexpr std::size_t prefetch_ahead = 16;

template <class Pair>
void prefetch_capsules(const std::vector<Capsule>& capsules, const std::vector<Pair>& pairs,
                       std::size_t k, std::size_t last) {
  if (k + prefetch_ahead >= last) return;
  const Pair& p = pairs[k + prefetch_ahead];
  __builtin_prefetch(&capsules[p.b]);
  if (p.a >= 0) __builtin_prefetch(&capsules[p.a]);
}

/// Pair (a, b) of evaluate() (a < 0: a wall): elements_may_touch() for two elements, else true.
bool may_touch(const std::vector<Capsule>& capsules, int a, int b) {
  if (a < 0 || capsules[a].half_length < 0.0 || capsules[b].half_length < 0.0) return true;
  return elements_may_touch(capsules[a], capsules[b]);
}

}  // namespace

namespace {
std::vector<BodyInertia> point_masses(const std::vector<double>& masses) {
  std::vector<BodyInertia> in(masses.size());
  for (std::size_t i = 0; i < masses.size(); ++i) {
    in[i].mass = masses[i];
    in[i].moments = Vec3::Constant(inf);
    if (!std::isfinite(masses[i])) in[i].motion = Motion::fixed;
  }
  return in;
}
}  // namespace

ContactModel::ContactModel(std::vector<ContactShape> shapes, const std::vector<double>& masses,
                           std::vector<ContactWall> walls,
                           const std::vector<ContactMaterial>& materials,
                           const ContactSettings& settings, const State& initial)
    : ContactModel(std::move(shapes), point_masses(masses), std::move(walls), materials, settings,
                   initial) {}

ContactModel::ContactModel(std::vector<ContactShape> shapes, std::vector<BodyInertia> inertia,
                           std::vector<ContactWall> walls,
                           const std::vector<ContactMaterial>& materials,
                           const ContactSettings& settings, const State& initial)
    : shapes_(std::move(shapes)),
      inertia_(std::move(inertia)),
      walls_(std::move(walls)),
      settings_(settings) {
  material_pairs_.resize(materials.size());
  for (std::size_t a = 0; a < materials.size(); ++a)
    for (std::size_t b = 0; b < materials.size(); ++b)
      material_pairs_[a].push_back(mix_materials(materials[a], materials[b]));
  if (!(settings_.skin > 0.0)) {
    double r = inf;
    for (const ContactShape& c : shapes_)
      if (c.kind != ContactShape::Kind::plate) r = std::min(r, c.radius);
    settings_.skin = std::isfinite(r) ? 0.5 * r : 1e-3;
  }
  mass_.resize(shapes_.size());
  exclusion_.assign(shapes_.size(), 1);
  for (std::size_t i = 0; i < shapes_.size(); ++i) {
    mass_[i] = inertia_[i].motion == Motion::fixed ? inf : inertia_[i].mass;
    const ContactShape& c = shapes_[i];
    if (c.kind == ContactShape::Kind::element && c.half_length > 0.0)
      exclusion_[i] = std::max(
          1, static_cast<int>(
                 std::ceil((2.0 * c.radius + settings_.skin) / (2.0 * c.half_length) - 1e-12)));
  }
  build_list(initial);
}

std::uint64_t ContactModel::key(const Pair& p, int slot) {
  // walls are encoded as negative a; shift so every id is non-negative. Body indices stay below
  // 2^30, so the slot (0..2) takes the top two bits of the low word.
  const auto a = static_cast<std::uint64_t>(static_cast<std::int64_t>(p.a) + (1LL << 31));
  const auto b = static_cast<std::uint64_t>(p.b) | (static_cast<std::uint64_t>(slot) << 30);
  return (a << 32) | b;
}

double ContactModel::point_mass(const State& s, int body, const Vec3& point,
                                const Vec3& normal) const {
  if (body < 0) return inf;
  const BodyInertia& b = inertia_[body];
  switch (b.motion) {
    case Motion::fixed:
      return inf;
    case Motion::along_axis: {
      const double c = normal.dot(b.axis);
      return c * c > 0.0 ? b.mass / (c * c) : inf;
    }
    case Motion::planar: {
      // translation in the plane, rotation about the axis only
      const double c = normal.dot(b.axis);
      const double turn = (point - s.x[body]).cross(normal).dot(b.axis);
      const double i_axis = b.axis.dot(world_inertia(s.q[body], b.moments) * b.axis);
      const double inv = (1.0 - c * c) / b.mass + turn * turn / i_axis;
      return inv > 0.0 ? 1.0 / inv : inf;
    }
    case Motion::free:
      break;
  }
  const Vec3 rn = (point - s.x[body]).cross(normal);
  const Vec3 inv_moments = b.moments.cwiseInverse();
  const Mat3 r = s.q[body].normalized().toRotationMatrix();
  const Vec3 local = r.transpose() * rn;
  return 1.0 / (1.0 / b.mass + local.dot(inv_moments.asDiagonal() * local));
}

Vec3 ContactModel::point_velocity(const State& s, int body, const Vec3& point) const {
  if (body < 0) return Vec3::Zero();
  return s.v[body] + s.w[body].cross(point - s.x[body]);
}

namespace {
ContactPoints single(const std::optional<ContactGeometry>& g) {
  ContactPoints points;
  if (g) points.add(*g, 1.0, 0);
  return points;
}
}  // namespace

const ContactModel::Record* ContactModel::find_record(std::size_t k, int slot) const {
  const int first = first_record_[k];
  if (first < 0) return nullptr;
  for (int i = first; i < first + record_count_[k]; ++i)
    if (records_[static_cast<std::size_t>(i)].slot == slot)
      return &records_[static_cast<std::size_t>(i)];
  return nullptr;
}

bool ContactModel::evaluate(std::size_t k, double t, const State& s, EvaluatedPair& e) const {
  using Kind = ContactShape::Kind;
  const Pair& pair = pairs_[k];
  const ContactShape& sb = shapes_[pair.b];
  ContactPoints points;
  int mat_a;
  if (pair.a < 0) {  // static wall
    const ContactWall& w = walls_[-1 - pair.a];
    mat_a = w.material;
    const bool plane = w.kind == ContactWall::Kind::plane;
    if (sb.kind == Kind::element) {
      const SpheroCylinder el = element_at(sb, s, pair.b);
      points =
          plane ? plane_element_contacts(w.plane, el) : cylinder_element_contacts(w.cylinder, el);
    } else {
      const Sphere sp{s.x[pair.b], sb.radius};
      points = single(plane ? plane_sphere_contact(w.plane, sp)
                            : cylinder_sphere_contact(w.cylinder, sp));
    }
  } else {
    const ContactShape& sa = shapes_[pair.a];
    mat_a = sa.material;
    if (sa.kind == Kind::plate) {
      // A plate is two-sided (a load cell is pressed from above and below): the contact normal
      // points to the side the other body's centre is on.
      const double side = sa.normal.dot(s.x[pair.b] - s.x[pair.a]) >= 0.0 ? 1.0 : -1.0;
      const Plane pl{s.x[pair.a], side * sa.normal};
      points = sb.kind == Kind::element
                   ? plane_element_contacts(pl, element_at(sb, s, pair.b))
                   : single(plane_sphere_contact(pl, Sphere{s.x[pair.b], sb.radius}));
    } else if (sa.kind == Kind::sphere) {
      const Sphere sp{s.x[pair.a], sa.radius};
      points = single(sb.kind == Kind::element
                          ? sphere_element_contact(sp, element_at(sb, s, pair.b))
                          : sphere_sphere_contact(sp, Sphere{s.x[pair.b], sb.radius}));
    } else {  // element - element (b is an element too: pairs are ordered so)
      points = element_element_contacts(element_at(sa, s, pair.a), element_at(sb, s, pair.b));
    }
  }
  e.count = points.count;
  if (points.count == 0) return false;
  const MaterialPair& materials = material_pairs_[mat_a][sb.material];
  const double pair_mass = effective_mass(pair.a < 0 ? inf : mass_[pair.a], mass_[pair.b]);
  const Vec3 w_a = pair.a < 0 ? Vec3::Zero() : s.w[pair.a];
  for (int m = 0; m < points.count; ++m) {
    const ContactPoint& cp = points.point[m];
    Evaluated& ev = e.point[m];
    ev.g = cp.geometry;
    ev.slot = cp.slot;
    // The share scales stiffnesses and damping mass alike (ContactPoint).
    ev.p = make_pair_properties(materials, cp.geometry.curvature_radius, cp.share * pair_mass);
    ev.p.E_star *= cp.share;
    ev.p.G_star *= cp.share;
    ev.v_rel = point_velocity(s, pair.b, ev.g.point) - point_velocity(s, pair.a, ev.g.point);
    ev.spin = 0.5 * (w_a + s.w[pair.b]).dot(ev.g.normal);
    const Record* record = find_record(k, cp.slot);
    if (!record) {
      ev.history = ContactHistory{};
    } else {
      const Record& r = *record;
      const double dt = t - r.t;
      ev.history = advance_history(ev.p, ev.g, 0.5 * (r.v_rel + ev.v_rel), r.committed, dt,
                                   0.5 * (r.spin + ev.spin) * dt);
    }
  }
  return true;
}

void ContactModel::add_forces(double t, const State& s, Forces& out) const {
  // In parallel: the force of every touching point, kept per thread in pair order. Then
  // serially, in pair order, the sums per body (from zero, then added to `out`): the serial
  // sums, exactly. (One barrier, as the former per-thread arrays' critical section.)
  struct Contribution {
    int a, b;
    Vec3 force_on_b, torque_a, torque_b;
    double dissipation;
  };
  // (thread_local: the caller's scratch; the team reaches it through these references)
  thread_local std::vector<ThreadList<Contribution>> lists_scratch;
  thread_local std::vector<Vec3> f_scratch, tq_scratch;
  std::vector<ThreadList<Contribution>>& lists = lists_scratch;
  std::vector<Vec3>& f = f_scratch;
  std::vector<Vec3>& tq = tq_scratch;
  std::vector<Capsule>& capsules = capsule_scratch();
  const std::size_t n = pairs_.size();
  const std::size_t bodies = s.size();
  const int threads = team_for(n, parallel_pairs);
  if (lists.size() < static_cast<std::size_t>(threads)) lists.resize(threads);
  capsules.resize(bodies);
  f.resize(bodies);
  tq.resize(bodies);
  int team = 1;
  double dissipation = 0.0;
#pragma omp parallel num_threads(threads) if (threads > 1)
  {
    const int id = omp_get_thread_num(), parts = omp_get_num_threads();
    fill_capsules(shapes_, s, capsules, id, parts);
    {
      const auto [first, last] = part_range(bodies, id, parts);
      for (std::size_t i = first; i < last; ++i) f[i] = tq[i] = Vec3::Zero();
    }
    std::vector<Contribution>& list = lists[id].items;
    list.clear();
#pragma omp barrier
    const auto [first, last] = part_range(n, id, parts);
    for (std::size_t k = first; k < last; ++k) {
      prefetch_capsules(capsules, pairs_, k, last);
      const Pair& pair = pairs_[k];
      if (!may_touch(capsules, pair.a, pair.b)) continue;
      EvaluatedPair e;
      if (!evaluate(k, t, s, e)) continue;
      for (int m = 0; m < e.count; ++m) {
        const Evaluated& ev = e.point[m];
        const ContactForceResult r = hertz_mindlin_force(ev.p, ev.g, ev.v_rel, ev.history);
        Contribution& c = list.emplace_back();
        c.a = pair.a;
        c.b = pair.b;
        c.force_on_b = r.force_on_b;
        c.torque_b = (ev.g.point - s.x[pair.b]).cross(r.force_on_b);
        if (pair.a >= 0) c.torque_a = (ev.g.point - s.x[pair.a]).cross(r.force_on_b);
        c.dissipation = r.dissipation_power;
      }
    }
    if (id == 0) team = parts;
  }
  for (int l = 0; l < team; ++l)
    for (const Contribution& c : lists[l].items) {
      f[c.b] += c.force_on_b;
      tq[c.b] += c.torque_b;
      if (c.a >= 0) {
        f[c.a] -= c.force_on_b;
        tq[c.a] -= c.torque_a;
      }
      dissipation += c.dissipation;
    }
  for (std::size_t i = 0; i < bodies; ++i) {
    out.force[i] += f[i];
    out.torque[i] += tq[i];
  }
  out.dissipation_power += dissipation;
}

double ContactModel::elastic_energy(const State& s) const {
  double energy = 0.0;
  for (std::size_t k = 0; k < pairs_.size(); ++k) {
    // energy of the committed state: the springs as committed (t = their commit time)
    const int first = first_record_[k];
    const double t = first < 0 ? 0.0 : records_[static_cast<std::size_t>(first)].t;
    EvaluatedPair e;
    if (!evaluate(k, t, s, e)) continue;
    for (int m = 0; m < e.count; ++m) {
      const Evaluated& ev = e.point[m];
      energy += hertz_mindlin_force(ev.p, ev.g, ev.v_rel, ev.history).elastic_energy;
    }
  }
  return energy;
}

std::vector<double> ContactModel::target_normal_forces(double t, const State& s) const {
  std::vector<int> plate_slot(shapes_.size(), -1);
  int plates = 0;
  for (std::size_t i = 0; i < shapes_.size(); ++i)
    if (shapes_[i].kind == ContactShape::Kind::plate) plate_slot[i] = plates++;
  std::vector<double> forces(plates + walls_.size(), 0.0);
  for (std::size_t k = 0; k < pairs_.size(); ++k) {
    const Pair& pair = pairs_[k];
    if (pair.a >= 0 && plate_slot[pair.a] < 0) continue;
    EvaluatedPair e;
    if (!evaluate(k, t, s, e)) continue;
    double& target = pair.a < 0 ? forces[plates + (-1 - pair.a)] : forces[plate_slot[pair.a]];
    for (int m = 0; m < e.count; ++m) {
      const Evaluated& ev = e.point[m];
      const ContactForceResult r = hertz_mindlin_force(ev.p, ev.g, ev.v_rel, ev.history);
      // the normal points from A (wall or plate) to B; A receives -force_on_b
      target += r.force_on_b.dot(ev.g.normal);
    }
  }
  return forces;
}

void ContactModel::commit_step(double t, double /*dt*/, const State& s) {
  // The narrow phase in parallel (records and step-limit terms in pair order per thread), the
  // records and the Gershgorin sums serially in thread order: bit for bit the serial result.
  // The same pass gives step_limit() of the committed state, which the integrators ask next.
  struct alignas(64) ThreadPart {
    std::vector<std::pair<std::size_t, Record>> records;  ///< (pair index, record)
    std::vector<GershgorinTerm> terms;
    double limit = inf;
  };
  thread_local std::vector<ThreadPart> parts_scratch;
  std::vector<ThreadPart>& parts = parts_scratch;
  std::vector<Capsule>& capsules = capsule_scratch();
  const std::size_t n = pairs_.size();
  const int threads = team_for(n, parallel_pairs);
  if (parts.size() < static_cast<std::size_t>(threads)) parts.resize(threads);
  capsules.resize(s.size());
  int team = 1;
#pragma omp parallel num_threads(threads) if (threads > 1)
  {
    const int id = omp_get_thread_num(), count = omp_get_num_threads();
    fill_capsules(shapes_, s, capsules, id, count);
    ThreadPart& part = parts[id];
    part.records.clear();
    part.terms.clear();
    part.limit = inf;
#pragma omp barrier
    const auto [first, last] = part_range(n, id, count);
    for (std::size_t k = first; k < last; ++k) {
      prefetch_capsules(capsules, pairs_, k, last);
      const Pair& pair = pairs_[k];
      EvaluatedPair e;
      const bool touching = may_touch(capsules, pair.a, pair.b) && evaluate(k, t, s, e);
      part.limit = std::min(part.limit, pair_step_limit(k, s, touching ? &e : nullptr, part.terms));
      if (!touching) continue;
      for (int m = 0; m < e.count; ++m) {
        const Evaluated& ev = e.point[m];
        part.records.emplace_back(k, Record{ev.slot, ev.history, ev.v_rel, ev.spin, t});
      }
    }
    if (id == 0) team = count;
  }
  std::vector<Record> next;
  next.reserve(records_.size() + 16);
  std::fill(first_record_.begin(), first_record_.end(), -1);
  std::fill(record_count_.begin(), record_count_.end(), 0);
  double pair_limit = inf;
  std::vector<std::vector<GershgorinTerm>*> terms;
  for (int l = 0; l < team; ++l) {
    ThreadPart& part = parts[l];
    for (const auto& [k, record] : part.records) {
      if (first_record_[k] < 0) first_record_[k] = static_cast<int>(next.size());
      ++record_count_[k];
      next.push_back(record);
    }
    pair_limit = std::min(pair_limit, part.limit);
    terms.push_back(&part.terms);
  }
  limit_ = combine_step_limit(s, pair_limit, terms);
  records_ = std::move(next);
  stats_.active_contacts = static_cast<std::int64_t>(records_.size());
  stats_.pair_tests += static_cast<std::int64_t>(pairs_.size());
  if (needs_rebuild(s)) build_list(s);
  limit_state_ = s;
  limit_valid_ = true;
}

double ContactModel::step_limit(const State& s) const {
  if (limit_valid_ && s.x == limit_state_.x && s.v == limit_state_.v && s.w == limit_state_.w &&
      s.q.size() == limit_state_.q.size() &&
      std::equal(s.q.begin(), s.q.end(), limit_state_.q.begin(),
                 [](const Quat& a, const Quat& b) { return a.coeffs() == b.coeffs(); }))
    return limit_;
  std::vector<GershgorinTerm> terms;
  std::vector<Capsule>& capsules = capsule_scratch();
  capsules.resize(s.size());
  fill_capsules(shapes_, s, capsules, 0, 1);
  double pair_limit = inf;
  for (std::size_t k = 0; k < pairs_.size(); ++k) {
    prefetch_capsules(capsules, pairs_, k, pairs_.size());
    const Pair& pair = pairs_[k];
    EvaluatedPair e;
    const bool touching = may_touch(capsules, pair.a, pair.b) && evaluate(k, 0.0, s, e);
    pair_limit = std::min(pair_limit, pair_step_limit(k, s, touching ? &e : nullptr, terms));
  }
  return combine_step_limit(s, pair_limit, {&terms});
}

double ContactModel::combine_step_limit(
    const State& s, double pair_limit,
    const std::vector<std::vector<GershgorinTerm>*>& terms) const {
  double limit = pair_limit;
  // No body may cross more than half the skin in one step, or the Verlet list could miss a pair.
  for (std::size_t i = 0; i < shapes_.size(); ++i) {
    const double speed = s.v[i].norm() + s.w[i].norm() * axis_reach(shapes_[i]);
    if (speed > 0.0) limit = std::min(limit, 0.5 * settings_.skin / speed);
  }
  // Touching points: Gershgorin bounds over each body's contacts with the contact-point masses,
  // omega^2 <= max sum k_eff (1/m_a + 1/m_b) and g <= max sum c_n (1/m_a + 1/m_b) for the
  // normal damping c_n; velocity Verlet with damping is stable for h <= 2 / (g + sqrt(g^2 +
  // omega^2)) (the damping force is taken at the predicted velocity).
  thread_local std::vector<double> omega2, gamma;
  omega2.assign(shapes_.size(), 0.0);
  gamma.assign(shapes_.size(), 0.0);
  for (const std::vector<GershgorinTerm>* list : terms)
    for (const GershgorinTerm& term : *list) {
      omega2[term.body] += term.stiffness;
      gamma[term.body] += term.damping;
    }
  const double w2 = omega2.empty() ? 0.0 : *std::max_element(omega2.begin(), omega2.end());
  const double g = gamma.empty() ? 0.0 : *std::max_element(gamma.begin(), gamma.end());
  if (w2 > 0.0)
    limit = std::min(limit, settings_.critical_fraction * 2.0 / (g + std::sqrt(g * g + w2)));
  return limit;
}

double ContactModel::pair_step_limit(std::size_t k, const State& s, const EvaluatedPair* touching,
                                     std::vector<GershgorinTerm>& terms) const {
  const Pair& pair = pairs_[k];
  double limit = inf;
  if (touching) {
    for (int m = 0; m < touching->count; ++m) {
      const Evaluated& ev = touching->point[m];
      const double inv_mass = 1.0 / point_mass(s, pair.a, ev.g.point, ev.g.normal) +
                              1.0 / point_mass(s, pair.b, ev.g.point, ev.g.normal);
      const double lambda = normal_contact_stiffness(ev.p, ev.g.overlap) * inv_mass;
      const double g = tsuji_damping_coefficient(ev.p, ev.g.overlap) * inv_mass;
      if (pair.a >= 0) terms.push_back({pair.a, lambda, g});
      terms.push_back({pair.b, lambda, g});
      // Unloading needs the same resolution as loading: with the closing speed alone the
      // rebound half ran at the Gershgorin cap (~t_c/13), which cost up to 0.009 of the
      // achieved restitution (e = 0.5) and 1.5e-4 of the energy of an elastic sphere chain
      // (1.4e-3 during the event). |v_n| keeps both halves at contact_fraction t_c and leaves
      // resting contacts (v_n ~ 0) to the Gershgorin cap (no cost measured on
      // cases/impact_demo.toml). (The duration does not depend on the share.)
      const double normal_speed = std::abs(ev.v_rel.dot(ev.g.normal));
      if (normal_speed > 0.0)
        limit = std::min(limit,
                         settings_.contact_fraction * hertz_contact_duration(ev.p, normal_speed));
    }
    return limit;
  }
  // Not touching yet: a pair that may close within the step must not jump deep into contact.
  // The gap uses bounding spheres (an underestimate, so the limit errs on the safe side), and
  // the Hertz time a rough R* (the smaller radius).
  const ContactShape& sb = shapes_[pair.b];
  const Vec3 vb = s.v[pair.b];
  double gap, closing, r_star;
  int mat_a;
  double mass_a;
  if (pair.a < 0) {
    const ContactWall& w = walls_[-1 - pair.a];
    mat_a = w.material;
    mass_a = inf;
    r_star = sb.radius;
    if (w.kind == ContactWall::Kind::plane) {
      gap = w.plane.normal.dot(s.x[pair.b] - w.plane.point) - bounding_radius(sb);
      closing = -vb.dot(w.plane.normal);
    } else {
      const Vec3 d = s.x[pair.b] - w.cylinder.point;
      const Vec3 radial = d - d.dot(w.cylinder.axis) * w.cylinder.axis;
      const double r = radial.norm();
      gap = w.cylinder.radius - r - bounding_radius(sb);
      closing = r > 0.0 ? vb.dot(radial / r) : vb.norm();
    }
  } else {
    const ContactShape& sa = shapes_[pair.a];
    mat_a = sa.material;
    mass_a = mass_[pair.a];
    const Vec3 d = s.x[pair.b] - s.x[pair.a];
    const Vec3 dv = vb - s.v[pair.a];
    if (sa.kind == ContactShape::Kind::plate) {
      const Vec3 n = (sa.normal.dot(d) >= 0.0 ? 1.0 : -1.0) * sa.normal;
      gap = n.dot(d) - bounding_radius(sb);
      closing = -dv.dot(n);
      r_star = sb.radius;
    } else {
      const double dist = d.norm();
      gap = dist - bounding_radius(sa) - bounding_radius(sb);
      closing = dist > 0.0 ? -dv.dot(d / dist) : dv.norm();
      r_star = 0.5 * std::min(sa.radius, sb.radius);
    }
  }
  if (!(closing > 0.0)) return limit;
  const ContactPairProperties p = make_pair_properties(material_pairs_[mat_a][sb.material], r_star,
                                                       effective_mass(mass_a, mass_[pair.b]));
  const double resolved = settings_.contact_fraction * hertz_contact_duration(p, closing);
  limit = std::min(limit, std::max(resolved, 0.5 * std::max(gap, 0.0) / closing));
  return limit;
}

bool ContactModel::needs_rebuild(const State& s) const {
  const std::size_t n = shapes_.size();
  const int threads = team_for(n, parallel_bodies);
  double worst = 0.0;
#pragma omp parallel num_threads(threads) if (threads > 1)
  {
    const auto [first, last] = part_range(n, omp_get_thread_num(), omp_get_num_threads());
    double mine = 0.0;
    for (std::size_t i = first; i < last; ++i) {
      const double turn =
          2.0 *
          std::acos(std::min(1.0, std::abs(s.q[i].normalized().dot(built_q_[i].normalized()))));
      const double moved = (s.x[i] - built_x_[i]).norm() + axis_reach(shapes_[i]) * turn;
      mine = std::max(mine, moved);
    }
#pragma omp critical
    worst = std::max(worst, mine);
  }
  return worst > 0.5 * settings_.skin;
}

void ContactModel::build_list(const State& s) {
  using Kind = ContactShape::Kind;
  ++stats_.list_builds;
  // The records move with their pairs into the new list.
  std::unordered_map<std::uint64_t, Record> kept;
  kept.reserve(records_.size());
  for (std::size_t k = 0; k < pairs_.size(); ++k)
    for (int i = first_record_[k]; i >= 0 && i < first_record_[k] + record_count_[k]; ++i) {
      const Record& r = records_[static_cast<std::size_t>(i)];
      kept.emplace(key(pairs_[k], r.slot), r);
    }
  built_x_ = s.x;
  built_q_ = s.q;
  pairs_.clear();
  const double skin = settings_.skin;
  const int n = static_cast<int>(shapes_.size());

  // Particles (elements, spheres) into a uniform cell grid.
  std::vector<int> particles, plates;
  double max_bound = 0.0;
  for (int i = 0; i < n; ++i) {
    if (shapes_[i].kind == Kind::plate) {
      plates.push_back(i);
    } else {
      particles.push_back(i);
      max_bound = std::max(max_bound, bounding_radius(shapes_[i]));
    }
  }
  const double cell = 2.0 * max_bound + skin;
  auto cell_of = [&](const Vec3& x) {
    return Eigen::Vector3i(static_cast<int>(std::floor(x.x() / cell)),
                           static_cast<int>(std::floor(x.y() / cell)),
                           static_cast<int>(std::floor(x.z() / cell)));
  };
  auto hash = [](const Eigen::Vector3i& c) {
    return (static_cast<std::uint64_t>(c.x() + (1 << 20)) << 42) |
           (static_cast<std::uint64_t>(c.y() + (1 << 20)) << 21) |
           static_cast<std::uint64_t>(c.z() + (1 << 20));
  };
  const std::size_t np = particles.size();
  std::vector<Eigen::Vector3i> cells(np);
  Eigen::Vector3i lo = Eigen::Vector3i::Constant(std::numeric_limits<int>::max());
  Eigen::Vector3i hi = Eigen::Vector3i::Constant(std::numeric_limits<int>::min());
  for (std::size_t p = 0; p < np; ++p) {
    cells[p] = cell_of(s.x[particles[p]]);
    lo = lo.cwiseMin(cells[p]);
    hi = hi.cwiseMax(cells[p]);
  }
  // Each cell's members in increasing body index. A dense array of cells over the particles'
  // bounding box when it is compact (and well inside the hash's 21-bit range, where the two
  // index the same cells); otherwise the hash map. Dense, the particles are sorted by cell
  // (z fastest) with what the pair test needs, so a column of 3 neighbour cells is one
  // contiguous run, read in the order of the cell-by-cell search.
  struct GridEntry {
    Vec3 x;
    double bound;
    int body, fiber, element;
    Kind kind;
  };
  const bool dense =
      np > 0 && lo.minCoeff() > -(1 << 19) && hi.maxCoeff() < (1 << 19) &&
      ((hi - lo).cast<double>().array() + 1.0).prod() <= 8.0 * static_cast<double>(np) + 4096.0;
  const Eigen::Vector3i dims =
      dense ? Eigen::Vector3i((hi - lo).array() + 1) : Eigen::Vector3i::Zero();
  std::vector<int> cell_start;  // dense: the entries of cell c are [start[c], start[c + 1])
  std::vector<GridEntry> entries;
  std::unordered_map<std::uint64_t, std::vector<int>> grid;
  auto dense_index = [&](int cx, int cy, int cz) {
    return (static_cast<std::size_t>(cx - lo.x()) * dims.y() + (cy - lo.y())) * dims.z() +
           (cz - lo.z());
  };
  if (dense) {
    cell_start.assign(static_cast<std::size_t>(dims.prod()) + 1, 0);
    for (std::size_t p = 0; p < np; ++p)
      ++cell_start[dense_index(cells[p].x(), cells[p].y(), cells[p].z()) + 1];
    for (std::size_t c = 1; c < cell_start.size(); ++c) cell_start[c] += cell_start[c - 1];
    std::vector<int> fill(cell_start.begin(), cell_start.end() - 1);
    entries.resize(np);
    for (std::size_t p = 0; p < np; ++p) {
      const int i = particles[p];
      const ContactShape& c = shapes_[i];
      entries[fill[dense_index(cells[p].x(), cells[p].y(), cells[p].z())]++] =
          GridEntry{s.x[i], bounding_radius(c), i, c.fiber, c.element, c.kind};
    }
  } else {
    grid.reserve(np);
    for (std::size_t p = 0; p < np; ++p) grid[hash(cells[p])].push_back(particles[p]);
  }

  auto excluded = [&](int a, int b) {
    const ContactShape &sa = shapes_[a], &sb = shapes_[b];
    return sa.kind == Kind::element && sb.kind == Kind::element && sa.fiber == sb.fiber &&
           std::abs(sa.element - sb.element) <= exclusion_[a];
  };
  // Neighbour search in parallel: each thread a contiguous range of particles, its pairs in
  // the serial order; the lists are joined in thread order.
  thread_local std::vector<ThreadList<Pair>> lists_scratch;
  std::vector<ThreadList<Pair>>& lists = lists_scratch;
  const int threads = team_for(np, parallel_bodies / 4);
  if (lists.size() < static_cast<std::size_t>(threads)) lists.resize(threads);
  int team = 1;
#pragma omp parallel num_threads(threads) if (threads > 1)
  {
    const int id = omp_get_thread_num();
    if (id == 0) team = omp_get_num_threads();
    std::vector<Pair>& list = lists[id].items;
    list.clear();
    const auto [first, last] = part_range(np, id, omp_get_num_threads());
    for (std::size_t p = first; p < last; ++p) {
      const int i = particles[p];
      const ContactShape& si = shapes_[i];
      const Eigen::Vector3i c = cells[p];
      if (dense) {
        const Vec3 xi = s.x[i];
        const double bound_i = bounding_radius(si);
        const int z0 = std::max(c.z() - 1, lo.z()), z1 = std::min(c.z() + 1, hi.z());
        for (int cx = c.x() - 1; cx <= c.x() + 1; ++cx)
          for (int cy = c.y() - 1; cy <= c.y() + 1; ++cy) {
            if (cx < lo.x() || cx > hi.x() || cy < lo.y() || cy > hi.y()) continue;
            const std::size_t column = dense_index(cx, cy, z0);
            const GridEntry* end = entries.data() + cell_start[column + (z1 - z0) + 1];
            for (const GridEntry* e = entries.data() + cell_start[column]; e != end; ++e) {
              const int j = e->body;
              if (j <= i) continue;
              if (si.kind == Kind::element && e->kind == Kind::element && si.fiber == e->fiber &&
                  std::abs(si.element - e->element) <= exclusion_[i])
                continue;  // excluded(i, j)
              const double reach = bound_i + e->bound + skin;
              if ((xi - e->x).squaredNorm() > reach * reach) continue;
              const bool i_first = !(si.kind == Kind::element && e->kind == Kind::sphere);
              list.push_back(i_first ? Pair{i, j} : Pair{j, i});
            }
          }
        continue;
      }
      for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dz = -1; dz <= 1; ++dz) {
            const auto it = grid.find(hash(c + Eigen::Vector3i(dx, dy, dz)));
            if (it == grid.end()) continue;
            for (int j : it->second) {
              if (j <= i || excluded(i, j)) continue;
              const double reach = bounding_radius(shapes_[i]) + bounding_radius(shapes_[j]) + skin;
              if ((s.x[i] - s.x[j]).squaredNorm() > reach * reach) continue;
              // order: a sphere before an element; element pairs by index
              const bool i_first =
                  !(shapes_[i].kind == Kind::element && shapes_[j].kind == Kind::sphere);
              list.push_back(i_first ? Pair{i, j} : Pair{j, i});
            }
          }
    }
  }
  std::size_t total = 0;
  for (int l = 0; l < team; ++l) total += lists[l].items.size();
  pairs_.reserve(total);
  for (int l = 0; l < team; ++l)
    pairs_.insert(pairs_.end(), lists[l].items.begin(), lists[l].items.end());
  for (int p : plates)
    for (int i : particles)
      if (std::abs(shapes_[p].normal.dot(s.x[i] - s.x[p])) < bounding_radius(shapes_[i]) + skin)
        pairs_.push_back({p, i});
  for (int w = 0; w < static_cast<int>(walls_.size()); ++w) {
    const ContactWall& wall = walls_[w];
    for (int i : particles) {
      const double reach = bounding_radius(shapes_[i]) + skin;
      bool near;
      if (wall.kind == ContactWall::Kind::plane) {
        near = wall.plane.normal.dot(s.x[i] - wall.plane.point) < reach;
      } else {
        const Vec3 d = s.x[i] - wall.cylinder.point;
        const double radial = (d - d.dot(wall.cylinder.axis) * wall.cylinder.axis).norm();
        near = radial + reach > wall.cylinder.radius;
      }
      if (near) pairs_.push_back({-1 - w, i});
    }
  }
  stats_.candidate_pairs = static_cast<std::int64_t>(pairs_.size());
  records_.clear();
  first_record_.assign(pairs_.size(), -1);
  record_count_.assign(pairs_.size(), 0);
  if (kept.empty()) return;
  for (std::size_t k = 0; k < pairs_.size(); ++k)
    for (int slot = 0; slot < max_contact_points; ++slot) {
      const auto it = kept.find(key(pairs_[k], slot));
      if (it == kept.end()) continue;
      if (first_record_[k] < 0) first_record_[k] = static_cast<int>(records_.size());
      ++record_count_[k];
      records_.push_back(it->second);
    }
}

}  // namespace fiberdem
