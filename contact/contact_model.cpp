#include "contact_model.hpp"

#include <omp.h>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

namespace fiberdem {

namespace {

constexpr double inf = std::numeric_limits<double>::infinity();

/// The narrow phase is bound by the random reads of the second body's capsule: ask for the one
/// `prefetch_ahead` pairs on early.
constexpr std::size_t prefetch_ahead = 16;

void prefetch_capsules(const std::vector<Capsule>& capsules, const std::vector<ContactPair>& pairs,
                       std::size_t k, std::size_t last) {
  if (k + prefetch_ahead >= last) return;
  const ContactPair& p = pairs[k + prefetch_ahead];
  __builtin_prefetch(&capsules[p.b]);
  if (p.a >= 0) __builtin_prefetch(&capsules[p.a]);
}

std::vector<BodyInertia> point_masses(const std::vector<double>& masses) {
  std::vector<BodyInertia> in(masses.size());
  for (std::size_t i = 0; i < masses.size(); ++i) {
    in[i].mass = masses[i];
    in[i].moments = Vec3::Constant(inf);
    if (!std::isfinite(masses[i])) in[i].motion = Motion::fixed;
  }
  return in;
}

template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b, std::size_t first,
               std::size_t last) {
  return std::memcmp(a.data() + first, b.data() + first, (last - first) * sizeof(T)) == 0;
}

bool same_poses(const State& a, const State& b) {
  return a.size() == b.size() && a.q.size() == b.q.size() && same_bits(a.x, b.x, 0, a.size()) &&
         same_bits(a.q, b.q, 0, a.size());
}

/// A pair as ContactForceSample and SavedContact name it: a wall second, where the model keeps
/// it first (`flipped`: the vectors of the pair change sign).
struct OutsidePair {
  int a, b;
  bool flipped;
};
OutsidePair outside(const ContactPair& p) {
  return p.a < 0 ? OutsidePair{p.b, p.a, true} : OutsidePair{p.a, p.b, false};
}

std::string pair_name(int a, int b) {
  return b < 0 ? "body " + std::to_string(a) + " and wall " + std::to_string(-1 - b)
               : "bodies " + std::to_string(a) + " and " + std::to_string(b);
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
  bounds_.resize(shapes_.size());
  for (std::size_t i = 0; i < shapes_.size(); ++i) {
    mass_[i] = inertia_[i].motion == Motion::fixed ? inf : inertia_[i].mass;
    bounds_[i] = bounding_radius(shapes_[i]);
  }
  list_ = VerletList(shapes_, settings_.skin);
  build_list(initial);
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

const ContactModel::Record* ContactModel::find_record(std::size_t k, int slot) const {
  const int first = first_record_[k];
  if (first < 0) return nullptr;
  const std::vector<Record>& list = records_[chunk_of(k)].items;
  for (int i = first; i < first + record_count_[k]; ++i)
    if (list[static_cast<std::size_t>(i)].slot == slot) return &list[static_cast<std::size_t>(i)];
  return nullptr;
}

// --- the narrow phase at a configuration, kept for the next call ------------------------------

void ContactModel::prepare_configuration(const State& s, int threads) const {
  Configuration& c = configuration_;
  const std::size_t bodies = s.size(), n = list_.size(), chunks = chunk_count(n);
  if (c.x.size() != bodies || c.first.size() != n) c.valid = false;
  if (!c.valid) {
    c.x.resize(bodies);
    c.q.resize(bodies);
    c.capsules.resize(bodies);
    c.first.resize(n);
    c.count.resize(n);
    c.separation.resize(n);
  }
  for (std::vector<std::uint8_t>& touched : c.touched) touched.resize(bodies);
  if (c.chunks.size() < chunks) c.chunks.resize(chunks);
  if (c.differs.size() < static_cast<std::size_t>(threads)) c.differs.resize(threads);
  if (contributions_.size() < chunks) contributions_.resize(chunks);
  if (point_limits_.size() < chunks) point_limits_.resize(chunks);
}

template <class PerChunk>
ContactModel::PassView ContactModel::configure(const State& s, int id, int team,
                                               PerChunk&& per_chunk) const {
  Configuration& c = configuration_;
  std::vector<std::uint8_t>& draft = c.touched[1 - c.current];
  // Own bodies: compare with the configuration and take s where it differs (where it does not,
  // key and capsules are s's already, bit for bit).
  const auto [b0, b1] = part_range(s.size(), id, team);
  const bool differs = !c.valid || !same_bits(c.x, s.x, b0, b1) || !same_bits(c.q, s.q, b0, b1);
  c.differs[id].value = differs;
  if (differs) {
    std::copy(s.x.begin() + b0, s.x.begin() + b1, c.x.begin() + b0);
    std::copy(s.q.begin() + b0, s.q.begin() + b1, c.q.begin() + b0);
    fill_capsules(shapes_, s, c.capsules, b0, b1);
  }
  std::fill(draft.begin() + b0, draft.begin() + b1, 0);
#pragma omp barrier
  bool same = true;
  for (int l = 0; same && l < team; ++l) same = !c.differs[l].value;
  // (nobody writes the flags again in this call)
  // Chunks of pairs: the narrow phase where (x, q) differ, the touching points in pair order.
  const std::vector<ContactPair>& pairs = list_.pairs();
  const PairContext ctx = context();
  const std::size_t chunks = chunk_count(pairs.size());
#pragma omp for schedule(static) nowait
  for (std::size_t ch = 0; ch < chunks; ++ch) {
    if (!same) {
      std::vector<Touching>& list = c.chunks[ch].items;
      list.clear();
      const auto [k0, k1] = chunk_range(pairs.size(), ch);
      for (std::size_t k = k0; k < k1; ++k) {
        prefetch_capsules(c.capsules, pairs, k, pairs.size());
        const ContactPoints points = touching_points(ctx, pairs[k], s, c.capsules);
        c.first[k] = static_cast<int>(list.size());
        c.count[k] = static_cast<std::uint8_t>(points.count);
        c.separation[k] = points.separation;
        if (points.count == 0) continue;
        for (int m = 0; m < points.count; ++m)
          list.push_back({points.point[m], static_cast<int>(k)});
        // (two threads may mark one body: the same value, as relaxed atomic stores)
        if (pairs[k].a >= 0) std::atomic_ref(draft[pairs[k].a]).store(1, std::memory_order_relaxed);
        std::atomic_ref(draft[pairs[k].b]).store(1, std::memory_order_relaxed);
      }
    }
    per_chunk(ch);
  }
  return {same, same ? &c.touched[c.current] : &draft};
}

void ContactModel::finish_configuration(const PassView& view) const {
  Configuration& c = configuration_;
  c.valid = true;
  if (view.reused) {
    ++stats_.reused_narrow_phases;
    return;
  }
  ++stats_.narrow_phases;
  c.current = 1 - c.current;
}

void ContactModel::configure_alone(const State& s) const {
  const int threads = team_for(list_.size() + s.size(), parallel_pairs);
  prepare_configuration(s, threads);
  PassView view{};
#pragma omp parallel num_threads(threads) if (threads > 1)
  {
    const PassView v =
        configure(s, omp_get_thread_num(), omp_get_num_threads(), [](std::size_t) {});
    if (omp_get_thread_num() == 0) view = v;
  }
  finish_configuration(view);
}

ContactModel::Evaluated ContactModel::evaluate(const Touching& tp, double t, const State& s,
                                               bool history) const {
  const ContactPair& pair = list_.pairs()[static_cast<std::size_t>(tp.pair)];
  const ContactShape& sb = shapes_[pair.b];
  const int mat_a = pair.a < 0 ? walls_[-1 - pair.a].material : shapes_[pair.a].material;
  const MaterialPair& materials = material_pairs_[mat_a][sb.material];
  const double pair_mass = effective_mass(pair.a < 0 ? inf : mass_[pair.a], mass_[pair.b]);
  const Vec3 w_a = pair.a < 0 ? Vec3::Zero() : s.w[pair.a];
  const ContactPoint& cp = tp.point;
  const ContactGeometry& g = cp.geometry;
  Evaluated ev;
  // The share scales stiffnesses and damping mass alike (ContactPoint).
  ev.p = make_pair_properties(materials, g.curvature_radius, cp.share * pair_mass);
  ev.p.E_star *= cp.share;
  ev.p.G_star *= cp.share;
  ev.v_rel = point_velocity(s, pair.b, g.point) - point_velocity(s, pair.a, g.point);
  ev.spin = 0.5 * (w_a + s.w[pair.b]).dot(g.normal);
  if (!history) return ev;
  const Record* record = find_record(static_cast<std::size_t>(tp.pair), cp.slot);
  if (!record) {
    ev.history = ContactHistory{};
  } else {
    const Record& r = *record;
    const double dt = t - r.t;
    ev.history = advance_history(ev.p, g, 0.5 * (r.v_rel + ev.v_rel), r.committed, dt,
                                 0.5 * (r.spin + ev.spin) * dt);
  }
  return ev;
}

// --- forces ----------------------------------------------------------------------------------

void ContactModel::add_forces(double t, const State& s, Forces& out) const {
  // In parallel: the narrow phase (or its reuse) and the force of every touching point, by
  // chunk of the list; then the sums per body over its pairs in pair order: the serial sums,
  // exactly.
  std::lock_guard lock(mutex_.m);
  const Configuration& c = configuration_;
  const std::vector<ContactPair>& pairs = list_.pairs();
  const std::size_t bodies = s.size();
  const int threads = team_for(pairs.size() + bodies, parallel_pairs);
  prepare_configuration(s, threads);
  PassView view{};
#pragma omp parallel num_threads(threads) if (threads > 1)
  {
    const int id = omp_get_thread_num(), team = omp_get_num_threads();
    const PassView v = configure(s, id, team, [&](std::size_t ch) {
      const std::vector<Touching>& points = c.chunks[ch].items;
      std::vector<Contribution>& list = contributions_[ch].items;
      list.resize(points.size());
      for (std::size_t pt = 0; pt < points.size(); ++pt) {
        const Touching& tp = points[pt];
        const ContactPair& pair = pairs[static_cast<std::size_t>(tp.pair)];
        const ContactGeometry& g = tp.point.geometry;
        const Evaluated ev = evaluate(tp, t, s, true);
        const ContactForceResult f = hertz_mindlin_force(ev.p, g, ev.v_rel, ev.history);
        Contribution& cb = list[pt];
        cb.force_on_b = f.force_on_b;
        cb.torque_b = (g.point - s.x[pair.b]).cross(f.force_on_b);
        if (pair.a >= 0) cb.torque_a = (g.point - s.x[pair.a]).cross(f.force_on_b);
        cb.dissipation = f.dissipation_power;
      }
    });
    if (id == 0) view = v;
#pragma omp barrier
    const std::vector<std::uint8_t>& touched = *v.touched;
    const auto [b0, b1] = part_range(bodies, id, team);
    for (std::size_t i = b0; i < b1; ++i) {
      Vec3 force = Vec3::Zero(), torque = Vec3::Zero();
      if (touched[i])
        for (const int* k = list_.incident_begin(i); k != list_.incident_end(i); ++k) {
          const int count = c.count[*k];
          if (count == 0) continue;
          const bool is_b = pairs[*k].b == static_cast<int>(i);
          const std::vector<Contribution>& list =
              contributions_[chunk_of(static_cast<std::size_t>(*k))].items;
          for (int pt = c.first[*k]; pt < c.first[*k] + count; ++pt) {
            const Contribution& cb = list[static_cast<std::size_t>(pt)];
            if (is_b) {
              force += cb.force_on_b;
              torque += cb.torque_b;
            } else {
              force -= cb.force_on_b;
              torque -= cb.torque_a;
            }
          }
        }
      out.force[i] += force;
      out.torque[i] += torque;
    }
  }
  finish_configuration(view);
  double dissipation = 0.0;
  for (std::size_t ch = 0; ch < chunk_count(pairs.size()); ++ch)
    for (const Contribution& cb : contributions_[ch].items) dissipation += cb.dissipation;
  out.dissipation_power += dissipation;
}

double ContactModel::elastic_energy(const State& s) const {
  std::lock_guard lock(mutex_.m);
  configure_alone(s);
  double energy = 0.0;
  for (std::size_t ch = 0; ch < chunk_count(list_.size()); ++ch)
    for (const Touching& tp : configuration_.chunks[ch].items) {
      // energy of the committed state: the springs as committed (t = their commit time)
      const std::size_t k = static_cast<std::size_t>(tp.pair);
      const int first = first_record_[k];
      const double t =
          first < 0 ? 0.0 : records_[chunk_of(k)].items[static_cast<std::size_t>(first)].t;
      const Evaluated ev = evaluate(tp, t, s, true);
      energy += hertz_mindlin_force(ev.p, tp.point.geometry, ev.v_rel, ev.history).elastic_energy;
    }
  return energy;
}

std::vector<double> ContactModel::target_normal_forces(double t, const State& s) const {
  std::lock_guard lock(mutex_.m);
  std::vector<int> plate_slot(shapes_.size(), -1);
  int plates = 0;
  for (std::size_t i = 0; i < shapes_.size(); ++i)
    if (shapes_[i].kind == ContactShape::Kind::plate) plate_slot[i] = plates++;
  std::vector<double> forces(plates + walls_.size(), 0.0);
  configure_alone(s);
  for (std::size_t ch = 0; ch < chunk_count(list_.size()); ++ch)
    for (const Touching& tp : configuration_.chunks[ch].items) {
      const ContactPair& pair = list_.pairs()[static_cast<std::size_t>(tp.pair)];
      if (pair.a >= 0 && plate_slot[pair.a] < 0) continue;
      double& target = pair.a < 0 ? forces[plates + (-1 - pair.a)] : forces[plate_slot[pair.a]];
      const Evaluated ev = evaluate(tp, t, s, true);
      const ContactForceResult r =
          hertz_mindlin_force(ev.p, tp.point.geometry, ev.v_rel, ev.history);
      // the normal points from A (wall or plate) to B; A receives -force_on_b
      target += r.force_on_b.dot(tp.point.geometry.normal);
    }
  return forces;
}

std::vector<ContactForceSample> ContactModel::contact_forces(double t, const State& s) const {
  std::lock_guard lock(mutex_.m);
  configure_alone(s);
  std::vector<ContactForceSample> samples;
  for (std::size_t ch = 0; ch < chunk_count(list_.size()); ++ch)
    for (const Touching& tp : configuration_.chunks[ch].items) {
      const ContactPair& pair = list_.pairs()[static_cast<std::size_t>(tp.pair)];
      const ContactGeometry& g = tp.point.geometry;
      const Evaluated ev = evaluate(tp, t, s, true);
      const ContactForceResult r = hertz_mindlin_force(ev.p, g, ev.v_rel, ev.history);
      const OutsidePair o = outside(pair);
      samples.push_back({o.a, o.b, g.point, o.flipped ? Vec3(-g.normal) : g.normal, r.normal_force,
                         o.flipped ? Vec3(-r.force_on_b) : r.force_on_b, tp.point.slot});
    }
  return samples;
}

DeepestOverlap ContactModel::deepest_overlap(const State& s) const {
  std::lock_guard lock(mutex_.m);
  configure_alone(s);
  DeepestOverlap deepest;
  for (std::size_t ch = 0; ch < chunk_count(list_.size()); ++ch)
    for (const Touching& tp : configuration_.chunks[ch].items) {
      const ContactGeometry& g = tp.point.geometry;
      const double ratio = g.overlap / g.curvature_radius;
      if (!(ratio <= deepest.ratio)) {  // a NaN wins: it is what went wrong
        const OutsidePair o = outside(list_.pairs()[static_cast<std::size_t>(tp.pair)]);
        deepest = {ratio, g.overlap, o.a, o.b, g.point};
      }
    }
  return deepest;
}

// --- saving and restoring the history ---------------------------------------------------------

std::vector<SavedContact> ContactModel::saved_history() const {
  std::vector<SavedContact> saved;
  const std::vector<ContactPair>& pairs = list_.pairs();
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const int first = first_record_[k];
    if (first < 0) continue;
    const OutsidePair o = outside(pairs[k]);
    const double sign = o.flipped ? -1.0 : 1.0;  // (exact both ways)
    const std::vector<Record>& list = records_[chunk_of(k)].items;
    for (int i = first; i < first + record_count_[k]; ++i) {
      const Record& r = list[static_cast<std::size_t>(i)];
      saved.push_back({o.a, o.b, r.slot, sign * r.committed.tangential_displacement,
                       r.committed.sliding, sign * r.v_rel, sign * r.spin, r.t});
    }
  }
  std::sort(saved.begin(), saved.end(), [](const SavedContact& x, const SavedContact& y) {
    if (x.body_a != y.body_a) return x.body_a < y.body_a;
    return x.body_b != y.body_b ? x.body_b < y.body_b : x.slot < y.slot;
  });
  return saved;
}

void ContactModel::restore_history(const std::vector<SavedContact>& saved, const State& s,
                                   const State* list_state) {
  std::lock_guard lock(mutex_.m);
  const std::string where = "ContactModel::restore_history: ";
  const std::size_t bodies = shapes_.size();
  auto complete = [&](const State& x) {
    return x.size() == bodies && x.q.size() == bodies && x.v.size() == bodies &&
           x.w.size() == bodies;
  };
  if (!complete(s) || (list_state && !complete(*list_state)))
    throw std::invalid_argument(where + "the state does not have one entry per body");
  // The list: the saving model's, or one at s. (Records the model had move with it, and stay
  // if a saved one does not fit.)
  const State& at = list_state ? *list_state : s;
  if (!same_poses(list_state_, at)) build_list(at);
  if (list_state && list_.needs_rebuild(shapes_, s))
    throw std::invalid_argument(where + "s is more than half the skin from list_state");
  configure_alone(s);
  const Configuration& c = configuration_;
  const std::vector<ContactPair>& pairs = list_.pairs();
  struct Placed {
    std::size_t k;
    Record record;
  };
  std::vector<Placed> placed;
  placed.reserve(saved.size());
  for (const SavedContact& sc : saved) {
    auto fail = [&](const std::string& why) {
      throw std::invalid_argument(where + pair_name(sc.body_a, sc.body_b) + ", slot " +
                                  std::to_string(sc.slot) + ": " + why);
    };
    const int n = static_cast<int>(bodies);
    if (sc.body_a < 0 || sc.body_a >= n || sc.body_b >= n ||
        (sc.body_b < 0 && -1 - sc.body_b >= static_cast<int>(walls_.size())))
      fail("no such body or wall");
    ContactPair pair;
    if (sc.body_b < 0) {
      if (shapes_[sc.body_a].kind == ContactShape::Kind::plate) fail("a plate touches no wall");
      pair = wall_pair(walls_, -1 - sc.body_b, shapes_, sc.body_a);
    } else {
      if (sc.body_a == sc.body_b || (shapes_[sc.body_a].kind == ContactShape::Kind::plate &&
                                     shapes_[sc.body_b].kind == ContactShape::Kind::plate))
        fail("not a contact pair");
      // The orientation is a function of the shapes (body_pair), the same in every list; the
      // vectors belong to it, so a record the other way round is an error, not a swap.
      pair = body_pair(shapes_, sc.body_a, sc.body_b);
      if (pair.a != sc.body_a) fail("the pair is (b, a): not as saved_history() gives it");
    }
    const auto b = static_cast<std::size_t>(pair.b);
    const int* k = std::find_if(list_.incident_begin(b), list_.incident_end(b), [&](int j) {
      return pairs[j].a == pair.a && pairs[j].b == pair.b;
    });
    if (k == list_.incident_end(b))
      fail("not a candidate pair at s (farther apart than the skin): not a record of this state");
    const auto kk = static_cast<std::size_t>(*k);
    const std::vector<Touching>& points = c.chunks[chunk_of(kk)].items;
    bool touching = false;
    for (int pt = c.first[kk]; pt < c.first[kk] + c.count[kk]; ++pt)
      touching = touching || points[static_cast<std::size_t>(pt)].point.slot == sc.slot;
    if (!touching) fail("does not touch at s: not a record of this state");
    const double sign = pair.a < 0 ? -1.0 : 1.0;
    placed.push_back(
        {kk, Record{sc.slot, ContactHistory{sign * sc.tangential_displacement, sc.sliding},
                    sign * sc.v_rel, sign * sc.spin, sc.t}});
  }
  // In pair order and slot order, as build_list() places them.
  std::sort(placed.begin(), placed.end(), [](const Placed& x, const Placed& y) {
    return x.k != y.k ? x.k < y.k : x.record.slot < y.record.slot;
  });
  for (std::size_t i = 1; i < placed.size(); ++i)
    if (placed[i].k == placed[i - 1].k && placed[i].record.slot == placed[i - 1].record.slot) {
      const OutsidePair o = outside(pairs[placed[i].k]);
      throw std::invalid_argument(where + pair_name(o.a, o.b) + ", slot " +
                                  std::to_string(placed[i].record.slot) + ": saved twice");
    }
  const std::size_t chunks = chunk_count(pairs.size());
  if (records_.size() < chunks) records_.resize(chunks);
  for (std::size_t ch = 0; ch < chunks; ++ch) records_[ch].items.clear();
  first_record_.assign(pairs.size(), -1);
  record_count_.assign(pairs.size(), 0);
  for (const Placed& p : placed) {
    std::vector<Record>& records = records_[chunk_of(p.k)].items;
    if (first_record_[p.k] < 0) first_record_[p.k] = static_cast<int>(records.size());
    ++record_count_[p.k];
    records.push_back(p.record);
  }
  stats_.active_contacts = static_cast<std::int64_t>(placed.size());
  // commit_step()'s step limit was for the records and state before: recomputed when asked.
  limit_valid_ = false;
}

// --- commit and step limit --------------------------------------------------------------------

void ContactModel::commit_step(double t, double /*dt*/, const State& s) {
  // One pass gives the records and step_limit() of the committed state, which the integrators
  // ask next.
  std::lock_guard lock(mutex_.m);
  CommitTarget target{&next_records_, &first_record_, &record_count_, &limit_state_};
  limit_ = limit_pass(t, s, &target, policy_.ceiling);
  records_.swap(next_records_);
  std::size_t active = 0;
  for (std::size_t ch = 0; ch < chunk_count(list_.size()); ++ch)
    active += records_[ch].items.size();
  stats_.active_contacts = static_cast<std::int64_t>(active);
  stats_.pair_tests += static_cast<std::int64_t>(list_.size());
  if (target.rebuild) build_list(s);
  limit_valid_ = true;
}

bool ContactModel::same_as_limit_state(const State& s) const {
  const State& c = limit_state_;
  const std::size_t n = s.size();
  if (c.size() != n || s.q.size() != n || s.v.size() != n || s.w.size() != n) return false;
  // Bit for bit (fast, the usual case; where it fails, equal values such as -0 and 0 still
  // count, as the value comparison always did).
  if (same_bits(s.x, c.x, 0, n) && same_bits(s.q, c.q, 0, n) && same_bits(s.v, c.v, 0, n) &&
      same_bits(s.w, c.w, 0, n))
    return true;
  return s.x == c.x && s.v == c.v && s.w == c.w &&
         std::equal(s.q.begin(), s.q.end(), c.q.begin(),
                    [](const Quat& a, const Quat& b) { return a.coeffs() == b.coeffs(); });
}

void ContactModel::set_step_policy(const ExplicitStepPolicy& policy) {
  std::lock_guard lock(mutex_.m);
  policy_ = policy;
  limit_valid_ = false;
}

double ContactModel::step_limit(const State& s) const {
  std::lock_guard lock(mutex_.m);
  if (limit_valid_ && same_as_limit_state(s)) return limit_;
  return limit_pass(0.0, s, nullptr, policy_.ceiling);
}

double ContactModel::unclipped_step_limit(const State& s) const {
  std::lock_guard lock(mutex_.m);
  if (limit_valid_ && limit_ < policy_.ceiling && same_as_limit_state(s)) return limit_;
  return limit_pass(0.0, s, nullptr, inf);
}

double ContactModel::approach_limit(const ContactPair& pair, double separation, const State& s,
                                    double limit) const {
  // Not touching yet: a pair that may close within the step must not jump deep into contact.
  // It cannot close before its gap has halved at its closing speed (travel). Three gaps, the
  // cheap ones first: a pair whose bounding spheres are apart and do not close within the step
  // is let go (most pairs); so is one whose narrow-phase separation (a lower bound on its
  // surface gap) does not close within the step at the largest speed any of its points may
  // have, |v_b - v_a| + each element's spin times its reach; the others are measured by their
  // surfaces (surface_gap(): exact, with a closing-speed bound along the gap's normal). A pair
  // that may close takes fraction x the Hertz time at that speed, with a rough R*. (Bounding
  // spheres alone took the steps of the 300-fiber bed of bench/colliding_bed 1.3 times shorter
  // than needed: two elements side by side overlap theirs, so every neighbour counted as
  // closing.)
  const auto floored = [&](PairGap g) {
    // A pair within the skin closes at least at the floor speed (ContactSettings).
    if (settings_.min_normal_speed > 0.0 && g.gap < settings_.skin)
      g.closing = std::max(g.closing, settings_.min_normal_speed);
    return g;
  };
  const PairGap bound = floored(pair_gap(context(), pair, s));
  const double travel_bound =
      bound.closing > 0.0 ? 0.5 * std::max(bound.gap, 0.0) / bound.closing : inf;
  if (bound.gap > 0.0 && travel_bound >= limit) return limit;
  if (separation > 0.0) {
    const auto spin = [&](int i) {
      return i < 0 ? 0.0 : s.w[i].norm() * axis_reach(shapes_[static_cast<std::size_t>(i)]);
    };
    const Vec3 va = pair.a < 0 ? Vec3::Zero() : s.v[pair.a];
    double fastest = (s.v[pair.b] - va).norm() + spin(pair.a) + spin(pair.b);
    if (settings_.min_normal_speed > 0.0 && separation < settings_.skin)
      fastest = std::max(fastest, settings_.min_normal_speed);  // (the floor, as floored())
    if (0.5 * separation >= limit * fastest) return limit;
  }
  const PairGap gap = floored(surface_gap(context(), pair, s, configuration_.capsules));
  if (!(gap.closing > 0.0)) return limit;
  const double travel = std::max(travel_bound, 0.5 * std::max(gap.gap, 0.0) / gap.closing);
  if (travel >= limit) return limit;  // max(resolved, travel) cannot lower it
  const ContactShape& sb = shapes_[pair.b];
  const int mat_a = pair.a < 0 ? walls_[-1 - pair.a].material : shapes_[pair.a].material;
  const double mass_a = pair.a < 0 ? inf : mass_[pair.a];
  const ContactPairProperties p = make_pair_properties(material_pairs_[mat_a][sb.material],
                                                       rough_curvature_radius(context(), pair),
                                                       effective_mass(mass_a, mass_[pair.b]));
  // Slower than the speed at which fraction x the Hertz time is the limit, with a margin far
  // above the rounding of either side: the Hertz time cannot lower it either (spares the pow).
  if (gap.closing < (1.0 - 1e-6) * hertz_speed_for_duration(p, limit / policy_.contact_fraction))
    return limit;
  const double resolved = policy_.contact_fraction * hertz_contact_duration(p, gap.closing);
  return std::min(limit, std::max(resolved, travel));
}

double ContactModel::limit_pass(double t, const State& s, CommitTarget* commit,
                                double ceiling) const {
  const Configuration& c = configuration_;
  const std::vector<ContactPair>& pairs = list_.pairs();
  const std::size_t bodies = s.size(), n = pairs.size();
  const int threads = team_for(n + bodies, parallel_pairs);
  prepare_configuration(s, threads);
  if (commit) {
    if (commit->records->size() < chunk_count(n)) commit->records->resize(chunk_count(n));
    State& ls = *commit->limit_state;
    ls.x.resize(bodies);
    ls.q.resize(bodies);
    ls.v.resize(bodies);
    ls.w.resize(bodies);
  }
  if (limit_parts_.size() < static_cast<std::size_t>(threads)) limit_parts_.resize(threads);
  PassView view{};
  int team_size = 1;
#pragma omp parallel num_threads(threads) if (threads > 1)
  {
    const int id = omp_get_thread_num(), team = omp_get_num_threads();
    LimitPart part{ceiling, 0.0, 0.0, false};
    // No body may cross more than half the skin in one step, or the Verlet list could miss a
    // pair. (First: a low bound early spares approach_limit() most Hertz times.)
    const auto [b0, b1] = part_range(bodies, id, team);
    for (std::size_t i = b0; i < b1; ++i) {
      const double speed = s.v[i].norm() + s.w[i].norm() * axis_reach(shapes_[i]);
      if (speed > 0.0) part.limit = std::min(part.limit, 0.5 * settings_.skin / speed);
    }
    const PassView v = configure(s, id, team, [&](std::size_t ch) {
      // Touching points: Gershgorin terms with the contact-point masses, and the Hertz
      // resolution. Unloading needs the same resolution as loading: with the closing speed
      // alone the rebound half ran at the Gershgorin cap (~t_c/13), which cost up to 0.009 of
      // the achieved restitution (e = 0.5) and 1.5e-4 of the energy of an elastic sphere chain
      // (1.4e-3 during the event). |v_n| keeps both halves at contact_fraction t_c and leaves
      // resting contacts (v_n ~ 0) to the Gershgorin cap (no cost measured on
      // cases/impact_demo.toml). (The duration does not depend on the share.)
      const std::vector<Touching>& points = c.chunks[ch].items;
      std::vector<PointLimit>& limits = point_limits_[ch].items;
      limits.resize(points.size());
      std::vector<Record>* records = commit ? &(*commit->records)[ch].items : nullptr;
      if (records) records->resize(points.size());
      for (std::size_t pt = 0; pt < points.size(); ++pt) {
        const Touching& tp = points[pt];
        const ContactPair& pair = pairs[static_cast<std::size_t>(tp.pair)];
        const ContactGeometry& g = tp.point.geometry;
        const Evaluated ev = evaluate(tp, t, s, records != nullptr);
        const double inv_mass = 1.0 / point_mass(s, pair.a, g.point, g.normal) +
                                1.0 / point_mass(s, pair.b, g.point, g.normal);
        limits[pt] = {normal_contact_stiffness(ev.p, g.overlap) * inv_mass,
                      tsuji_damping_coefficient(ev.p, g.overlap) * inv_mass};
        const double normal_speed =
            std::max(std::abs(ev.v_rel.dot(g.normal)), settings_.min_normal_speed);
        if (normal_speed > 0.0)
          part.limit = std::min(
              part.limit, policy_.contact_fraction * hertz_contact_duration(ev.p, normal_speed));
        if (records) (*records)[pt] = Record{tp.point.slot, ev.history, ev.v_rel, ev.spin, t};
      }
      // The chunk's pairs that do not touch.
      const auto [k0, k1] = chunk_range(n, ch);
      for (std::size_t k = k0; k < k1; ++k)
        if (c.count[k] == 0) part.limit = approach_limit(pairs[k], c.separation[k], s, part.limit);
    });
    if (id == 0) {
      view = v;
      team_size = team;
    }
#pragma omp barrier
    // Bodies: Gershgorin bounds over each body's contacts, omega^2 <= max sum k_eff
    // (1/m_a + 1/m_b) and g <= max sum c_n (1/m_a + 1/m_b) for the normal damping c_n, summed
    // in pair order; velocity Verlet with damping is stable for h <= 2 / (g + sqrt(g^2 +
    // omega^2)) (the damping force is taken at the predicted velocity).
    const std::vector<std::uint8_t>& touched = *v.touched;
    for (std::size_t i = b0; i < b1; ++i) {
      double omega2 = 0.0, gamma = 0.0;
      if (touched[i])
        for (const int* k = list_.incident_begin(i); k != list_.incident_end(i); ++k) {
          const int count = c.count[*k];
          if (count == 0) continue;
          const std::vector<PointLimit>& limits =
              point_limits_[chunk_of(static_cast<std::size_t>(*k))].items;
          for (int pt = c.first[*k]; pt < c.first[*k] + count; ++pt) {
            omega2 += limits[static_cast<std::size_t>(pt)].stiffness;
            gamma += limits[static_cast<std::size_t>(pt)].damping;
          }
        }
      part.omega2 = std::max(part.omega2, omega2);
      part.gamma = std::max(part.gamma, gamma);
      if (commit) {
        part.rebuild = part.rebuild || list_.moved_too_far(shapes_, s, i);
        State& ls = *commit->limit_state;
        ls.x[i] = s.x[i];
        ls.q[i] = s.q[i];
        ls.v[i] = s.v[i];
        ls.w[i] = s.w[i];
      }
    }
    if (commit) {
      const auto [k0, k1] = part_range(n, id, team);
      for (std::size_t k = k0; k < k1; ++k) {
        (*commit->first_record)[k] = c.count[k] > 0 ? c.first[k] : -1;
        (*commit->record_count)[k] = c.count[k];
      }
    }
    limit_parts_[id] = part;
  }
  finish_configuration(view);
  double limit = ceiling, w2 = 0.0, g = 0.0;
  bool rebuild = false;
  for (int l = 0; l < team_size; ++l) {
    const LimitPart& part = limit_parts_[l];
    limit = std::min(limit, part.limit);
    w2 = std::max(w2, part.omega2);
    g = std::max(g, part.gamma);
    rebuild = rebuild || part.rebuild;
  }
  if (w2 > 0.0)
    limit = std::min(limit, policy_.critical_fraction * 2.0 / (g + std::sqrt(g * g + w2)));
  if (commit) commit->rebuild = rebuild;
  return limit;
}

void ContactModel::build_list(const State& s) {
  ++stats_.list_builds;
  // The records move with their pairs into the new list: found through the new incidence of
  // their body b, placed in pair order and slot order.
  struct Moved {
    int a, b;
    std::size_t k;
    Record record;
  };
  std::vector<Moved> moved;
  const std::vector<ContactPair>& old = list_.pairs();
  for (std::size_t k = 0; k < old.size(); ++k) {
    const int first = first_record_[k];
    if (first < 0) continue;
    const std::vector<Record>& list = records_[chunk_of(k)].items;
    for (int i = first; i < first + record_count_[k]; ++i)
      moved.push_back({old[k].a, old[k].b, 0, list[static_cast<std::size_t>(i)]});
  }
  list_.build(context(), s);
  list_state_.x = s.x;  // (s may be list_state_ itself: restore_history)
  list_state_.q = s.q;
  list_state_.v.assign(s.size(), Vec3::Zero());
  list_state_.w.assign(s.size(), Vec3::Zero());
  configuration_.valid = false;
  const std::vector<ContactPair>& pairs = list_.pairs();
  stats_.candidate_pairs = static_cast<std::int64_t>(pairs.size());
  const std::size_t chunks = chunk_count(pairs.size());
  if (records_.size() < chunks) records_.resize(chunks);
  for (std::size_t ch = 0; ch < chunks; ++ch) records_[ch].items.clear();
  first_record_.assign(pairs.size(), -1);
  record_count_.assign(pairs.size(), 0);
  std::size_t kept = 0;
  for (Moved& m : moved) {
    const auto b = static_cast<std::size_t>(m.b);
    const int* k = std::find_if(list_.incident_begin(b), list_.incident_end(b),
                                [&](int j) { return pairs[j].a == m.a && pairs[j].b == m.b; });
    if (k == list_.incident_end(b)) continue;  // no longer a candidate: dropped
    m.k = static_cast<std::size_t>(*k);
    moved[kept++] = m;
  }
  moved.resize(kept);
  std::sort(moved.begin(), moved.end(), [](const Moved& x, const Moved& y) {
    return x.k != y.k ? x.k < y.k : x.record.slot < y.record.slot;
  });
  for (const Moved& m : moved) {
    std::vector<Record>& records = records_[chunk_of(m.k)].items;
    if (first_record_[m.k] < 0) first_record_[m.k] = static_cast<int>(records.size());
    ++record_count_[m.k];
    records.push_back(m.record);
  }
}

}  // namespace fiberdem
