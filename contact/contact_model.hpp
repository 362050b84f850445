#pragma once
/// All contacts of a scene, as the explicit part of the model (ExplicitForceModel).
///
/// Shapes: fiber elements (sphero-cylinders along the body z axis), spheres, and plates (a
/// plane through a body's centre with a fixed world normal: a load cell), plus static walls
/// (fixed planes and the inside of cylinders). A pair touches at up to three points, each with
/// its own history (contact_geometry.hpp says where and why).
///
/// Self-contact: elements of one fiber that overlap, or come within the skin, in the rest shape
/// never touch (verlet_list.hpp); neighbours are always excluded.
///
/// Effective mass: the damping of a pair uses the pair's translational reduced mass
/// m_a m_b / (m_a + m_b) (a wall or fixed body: the other's mass; a plate: its own mass),
/// constant over the contact and shared among its points by their shares, as in LAMMPS
/// granular, YADE, Tsuji et al. (1992) and Guo et al. (2013): the dissipation of a contact then
/// does not depend on where on an element it sits, nor on the bond modulus. The step limit uses
/// the contact points' own effective masses, 1/m = 1/m_body + (r x n).I^-1.(r x n) (a quarter
/// of an element's mass at its end): the conservative choice for stability.
///
/// Broad phase: a Verlet list (verlet_list.hpp); narrow phase and gap function per pair kind
/// (pair_kinds.hpp).
///
/// History and time levels: each active contact keeps its tangential (Mindlin) spring as
/// committed at the end of the last accepted step, t_c, together with the relative velocity
/// then. A force evaluation at a trial state (t, s) advances the spring to t with the mean of
/// the committed and the current tangential velocity (trapezoidal rule), so normal and
/// tangential parts are at the same time level, the force is a smooth function of (t, s) for
/// the implicit integrators, and the update is second order. commit_step() makes that trial
/// spring the new committed one, and drops contacts that have opened.
///
/// Evaluation cache: the narrow phase depends on the positions and orientations only. Each call
/// keeps the touching points it found, keyed on (x, q) compared bit for bit, and a call at the
/// same (x, q) (velocity Verlet commits the positions its last force evaluation saw, with the
/// corrected velocities; the SUNDIALS integrators evaluate the forces at the state they commit)
/// reuses them instead of a second narrow phase: the same numbers, bit for bit. step_limit()
/// at the committed state returns the value commit_step() computed; at another state it costs
/// O(touching points + candidate pairs + bodies) with no narrow phase when (x, q) were
/// evaluated last (per candidate pair that does not touch: a few flops, and a segment distance
/// where it may close within the step), else one narrow phase.
/// The const members share the cache under a mutex: calls from several threads on one model
/// are correct but take turns.
///
/// Analysis: contact_forces() gives the force of every touching point at a state, by the same
/// law and history advancement as add_forces() (their sums per body are add_forces()'s forces
/// to round-off), for force chains and sums over layers or plates.
///
/// Saving and restoring: saved_history() is every committed record (the Mindlin spring, the
/// relative velocity and spin at the commit, the commit time), and list_state() the poses the
/// Verlet list was built at. A fresh model at the saved state s that restore_history() gets both
/// continues bit for bit as the model that saved them would (forces, step limits, list
/// rebuilds): a run started from a saved packing goes on exactly, where a fresh model would
/// start every contact with a zero spring.
///
/// Threads: add_forces, commit_step, step_limit and the narrow phase of elastic_energy,
/// target_normal_forces and contact_forces run in parallel with OpenMP (above 1000 candidate pairs
/// + bodies), one team per call with two barriers, the pairs in fixed chunks, in the ordered way of
/// ordered_parallel.hpp: their results are bit for bit the same for every thread count
/// (OMP_NUM_THREADS), not only reproducible for a given one.

#include <array>
#include <cstdint>
#include <mutex>
#include <string>
#include <unordered_map>
#include <vector>

#include "contact/contact_geometry.hpp"
#include "contact/contact_shapes.hpp"
#include "contact/hertz_mindlin.hpp"
#include "contact/ordered_parallel.hpp"
#include "contact/pair_kinds.hpp"
#include "contact/verlet_list.hpp"
#include "model/dem_system.hpp"

namespace fiberdem {

struct ContactSettings {
  double skin = 0.0;  ///< m; 0: half the smallest shape radius
  /// m/s, >= 0: the normal speed below which the Hertz resolution (contact_fraction of
  /// ExplicitStepPolicy) and the approach limit count a touching or approaching pair as if it moved
  /// at this speed. A body that starts at rest on a wall or another body (a packed bed) has no
  /// closing speed and, at zero overlap, no contact stiffness: without a floor nothing limits the
  /// step but the bonds, and soft bonds (E_b = 79 Pa: an explicit bond step of 7 ms) let it sink
  /// 0.2 mm into the wall in one step under gravity and blow up. The model builder sets it to
  /// sqrt(2 g r_min), the speed of a fall through the smallest shape radius under gravity (0.14 m/s
  /// for r = 1 mm); 0 (no floor) without gravity.
  double min_normal_speed = 0.0;
};

struct ContactStatistics {
  std::int64_t list_builds = 0;
  std::int64_t candidate_pairs = 0;  ///< in the current list
  std::int64_t active_contacts = 0;  ///< at the last commit
  std::int64_t pair_tests = 0;       ///< candidate pairs of the committed states, cumulative
  std::int64_t narrow_phases = 0;    ///< narrow-phase passes over the list (any call)
  /// calls (add_forces, commit_step, step_limit, ...) that reused the touching points of the
  /// last pass at the same positions and orientations instead of a pass of their own
  std::int64_t reused_narrow_phases = 0;
};

/// The force of one touching point at a state (ContactModel::contact_forces()). The pair is
/// (body_a, body_b) with the normal from a to b: a wall is always b (body_b = -1 - w for wall w,
/// in the order the walls were given, body_a the particle); otherwise the list's order (a plate
/// before a particle, a sphere before an element, else the lower body index). SI units, world
/// frame.
struct ContactForceSample {
  int body_a = 0;                  ///< body index
  int body_b = 0;                  ///< body index, or -1 - w for static wall w
  Vec3 point = Vec3::Zero();       ///< contact point (middle of the overlap), m
  Vec3 normal = Vec3::UnitZ();     ///< unit, from a to b
  double normal_force = 0.0;       ///< N, >= 0: the clamped normal force
  Vec3 force_on_b = Vec3::Zero();  ///< N, normal + tangential; a gets -force_on_b
  int slot = 0;                    ///< which of the pair's points (ContactPoint::slot)
};

/// The deepest touching point at a state (ContactModel::deepest_overlap()): the overlap over the
/// pair's curvature radius R* (the Hertz strain scale: the contact radius is sqrt(R* delta)),
/// with the pair as ContactForceSample names it. ratio 0 and bodies -1 when nothing touches.
struct DeepestOverlap {
  double ratio = 0.0;
  double overlap = 0.0;  ///< m
  int body_a = -1;
  int body_b = -1;  ///< or -1 - w for static wall w
  Vec3 point = Vec3::Zero();
};

/// One committed contact record (ContactModel::saved_history()), keyed by the pair (body_a,
/// body_b, ContactForceSample's convention and orientation) and the slot. The vectors are in
/// that orientation (b relative to a); for a wall, where the model keeps the wall first, they
/// are negated both ways (exactly).
struct SavedContact {
  int body_a = 0;
  int body_b = 0;                               ///< or -1 - w for static wall w
  int slot = 0;                                 ///< ContactPoint::slot
  Vec3 tangential_displacement = Vec3::Zero();  ///< Mindlin spring as committed, m
  bool sliding = false;                         ///< the commit left it at the Coulomb cap
  Vec3 v_rel = Vec3::Zero();  ///< velocity of b's point minus a's at the commit, m/s
  double spin = 0.0;          ///< mean angular velocity of a and b along the normal, rad/s
  double t = 0.0;             ///< commit time, s
};

class ContactModel final : public ExplicitForceModel {
 public:
  /// shapes[i] belongs to body i; inertia[i] its mass, moments and motion constraint.
  ContactModel(std::vector<ContactShape> shapes, std::vector<BodyInertia> inertia,
               std::vector<ContactWall> walls, const std::vector<ContactMaterial>& materials,
               const ContactSettings& settings, const State& initial);
  /// Same with point masses at the body centres (infinite: fixed); rotation is then ignored in
  /// the step limit.
  ContactModel(std::vector<ContactShape> shapes, const std::vector<double>& masses,
               std::vector<ContactWall> walls, const std::vector<ContactMaterial>& materials,
               const ContactSettings& settings, const State& initial);

  void add_forces(double t, const State& s, Forces& out) const override;
  void commit_step(double t, double dt, const State& s) override;
  double step_limit(const State& s) const override;
  /// step_limit() without the policy's ceiling: the contacts' own limit at s, for reports.
  double unclipped_step_limit(const State& s) const;
  /// The fractions of the contact time scales a step may take (ExplicitStepPolicy, from the
  /// integrator's settings); the committed limit is recomputed at the next step_limit().
  void set_step_policy(const ExplicitStepPolicy& policy) override;
  double elastic_energy(const State& s) const override;

  /// Normal force (N, >= 0 when pressed) that all contacts apply to each plate body and wall,
  /// at state (t, s): plate bodies first in body order, then walls in their order.
  std::vector<double> target_normal_forces(double t, const State& s) const;
  /// Force of every touching point at state (t, s), as add_forces() takes it (no state
  /// changes): the sum of force_on_b over a body's entries as b, minus that as a, is the force
  /// add_forces() adds to it (to round-off: the order of the sum differs). In the list's order
  /// (pair, then point), the same for every thread count; a list rebuilt elsewhere orders it
  /// differently, so match entries by (body_a, body_b, slot).
  std::vector<ContactForceSample> contact_forces(double t, const State& s) const;
  /// The touching point with the largest overlap / R* at s (geometry only: no force law, and no
  /// narrow phase of its own where the last call was at s).
  DeepestOverlap deepest_overlap(const State& s) const;

  /// Every committed record, sorted by (body_a, body_b, slot): the same for every thread count
  /// and every list build.
  std::vector<SavedContact> saved_history() const;
  /// Poses (x, q; v and w zero) the current Verlet list was built at: saved with the history,
  /// they let restore_history() rebuild the very same list.
  const State& list_state() const { return list_state_; }
  /// Replaces all records by `saved` (from saved_history() of a model of the same shapes,
  /// walls and settings at the committed state s), for a model whose next call is at s: builds
  /// the list at `list_state` (the saving model's list_state(); with it the continuation is
  /// exact in everything: forces, step limits, list rebuilds) or, without it, at s (the same
  /// touching points and records, but another list order, so a body's sum over several pairs
  /// may differ in the last bits, and other pairs not yet touching, which limit the step, and
  /// other rebuild times), unless the list was built there already. Touching points of s without a
  /// record start as new contacts. The step limit is recomputed at the next step_limit(). Throws
  /// std::invalid_argument, naming the bodies and leaving the records as they were, for a record
  /// that does not fit s: a pair that is not in the list (it cannot touch at s), a slot that does
  /// not touch at s, a body pair in the wrong orientation or out of range, a duplicate; and for a
  /// list_state from which s has moved by more than half the skin.
  void restore_history(const std::vector<SavedContact>& saved, const State& s,
                       const State* list_state = nullptr);

  const ContactStatistics& statistics() const { return stats_; }

 private:
  /// What a touching point keeps from one accepted step to the next.
  struct Record {
    int slot = 0;
    ContactHistory committed;
    Vec3 v_rel = Vec3::Zero();
    double spin = 0.0;  ///< mean angular velocity of the two bodies along the normal, rad/s
    double t = 0.0;
  };
  /// One touching point of a candidate pair.
  struct Touching {
    ContactPoint point;
    int pair = 0;
  };
  /// The narrow phase at one configuration (positions and orientations): the touching points
  /// of every candidate pair, by chunk of the list (chunk_range), each chunk's in pair order;
  /// pair k's are chunks[chunk_of(k)].items[first[k] ...] (count[k] of them).
  struct Configuration {
    bool valid = false;  ///< for the current list
    std::vector<Vec3> x;
    std::vector<Quat> q;
    std::vector<Capsule> capsules;
    std::vector<int> first;
    std::vector<std::uint8_t> count;
    std::vector<double> separation;  ///< of pairs that do not touch (ContactPoints), m
    std::vector<ThreadList<Touching>> chunks;
    /// per body: in a touching pair; touched[current] is the configuration's, the other one
    /// the next pass's draft
    std::array<std::vector<std::uint8_t>, 2> touched;
    int current = 0;
    std::vector<ThreadValue<int>> differs;  ///< scratch: per thread, (x, q) differ
  };
  /// What a pass over the configuration knows inside its team.
  struct PassView {
    bool reused;  ///< configuration_ was already at s
    const std::vector<std::uint8_t>* touched;
  };
  /// A touching point's law at a state: the pair's law scaled by the point's share.
  struct Evaluated {
    ContactPairProperties p;
    Vec3 v_rel;
    double spin;             ///< see Record
    ContactHistory history;  ///< advanced to the evaluation time
  };
  /// What add_forces() needs of a touching point.
  struct Contribution {
    Vec3 force_on_b, torque_a, torque_b;
    double dissipation;
  };
  /// What the step limit needs of a touching point: Gershgorin terms k_eff (1/m_a + 1/m_b)
  /// (1/s^2) and c_n (1/m_a + 1/m_b) (1/s), contact-point masses.
  struct PointLimit {
    double stiffness, damping;
  };
  /// Per-thread results of a step-limit pass.
  struct alignas(64) LimitPart {
    double limit;   ///< min of the pair limits and skin limits
    double omega2;  ///< max over the thread's bodies
    double gamma;   ///< max over the thread's bodies
    bool rebuild;   ///< a body has moved too far since the list was built
  };
  /// std::mutex that copies as a new one (the model stays copyable).
  struct Mutex {
    std::mutex m;
    Mutex() = default;
    Mutex(const Mutex&) {}
    Mutex& operator=(const Mutex&) { return *this; }
  };

  PairContext context() const { return {shapes_, walls_, bounds_}; }
  /// Sizes configuration_ and the per-chunk scratch for s, the list and `threads` (before a
  /// team calls configure()).
  void prepare_configuration(const State& s, int threads) const;
  /// Team part, called by every thread of the team: makes configuration_ the narrow phase at
  /// s, or keeps it where (x, q) are bit for bit those it holds, and calls per_chunk(c) for
  /// every chunk c of the list right after its narrow phase, on the thread that made it.
  /// One barrier, after the thread's own bodies; none at the end.
  template <class PerChunk>
  PassView configure(const State& s, int id, int team, PerChunk&& per_chunk) const;
  /// After the team: records what configure() did.
  void finish_configuration(const PassView& view) const;
  /// configure() alone in a team (parallel above the threshold); all points ready.
  void configure_alone(const State& s) const;
  Evaluated evaluate(const Touching& tp, double t, const State& s, bool history) const;
  /// min(limit, step limit of a pair that is not touching: it may close within the step).
  /// separation: the narrow phase's lower bound on the pair's surface gap (ContactPoints).
  double approach_limit(const ContactPair& pair, double separation, const State& s,
                        double limit) const;
  /// What commit_step() takes from limit_pass() besides the limit.
  struct CommitTarget {
    std::vector<ThreadList<Record>>* records;  ///< per chunk of the list, by point
    std::vector<int>* first_record;
    std::vector<std::uint8_t>* record_count;
    State* limit_state;  ///< gets a copy of s
    bool rebuild = false;
  };
  /// The step limit at s (a pass over the touching points, the non-touching candidate pairs
  /// and the bodies, after a narrow phase at s or its reuse); with `commit`, also commit_step()'s
  /// records at time t and the rebuild test.
  double limit_pass(double t, const State& s, CommitTarget* commit, double ceiling) const;
  void build_list(const State& s);
  Vec3 point_velocity(const State& s, int body, const Vec3& point) const;
  double point_mass(const State& s, int body, const Vec3& point, const Vec3& normal) const;
  bool same_as_limit_state(const State& s) const;

  std::vector<ContactShape> shapes_;
  std::vector<BodyInertia> inertia_;
  std::vector<double> mass_;    ///< translational mass per body, m (fixed: infinite)
  std::vector<double> bounds_;  ///< bounding_radius() per body, m
  std::vector<ContactWall> walls_;
  std::vector<std::vector<MaterialPair>> material_pairs_;
  ContactSettings settings_;
  ExplicitStepPolicy policy_;
  VerletList list_;
  State list_state_;  ///< list_state()
  /// The touching points at the last commit, by chunk of the list as in a Configuration: pair
  /// k's are records_[chunk_of(k)].items[first_record_[k] ...] (record_count_[k] of them;
  /// first -1: none).
  std::vector<ThreadList<Record>> records_;
  std::vector<int> first_record_;
  std::vector<std::uint8_t> record_count_;
  const Record* find_record(std::size_t k, int slot) const;
  /// step_limit() of the last committed state, computed by commit_step() in the same pass
  State limit_state_;
  double limit_ = 0.0;
  bool limit_valid_ = false;
  mutable ContactStatistics stats_;
  mutable Mutex mutex_;  ///< guards configuration_ and the scratch below
  mutable Configuration configuration_;
  mutable std::vector<ThreadList<Contribution>> contributions_;  ///< per chunk, by point
  mutable std::vector<ThreadList<PointLimit>> point_limits_;     ///< per chunk, by point
  mutable std::vector<LimitPart> limit_parts_;
  std::vector<ThreadList<Record>> next_records_;
};

}  // namespace fiberdem
