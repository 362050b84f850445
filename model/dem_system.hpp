#pragma once
/// The assembled model: rigid bodies (fiber elements, later spheres and plates), beam bonds,
/// clamps, dead loads, gravity and background damping. It implements MechanicalSystem: bonds,
/// loads, gravity and damping are the implicit part; an optional ExplicitForceModel (contacts,
/// from contact/) supplies the explicit part.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "beam_bond.hpp"
#include "mechanical_system.hpp"

namespace fiberdem {

/// A bond between two bodies, or between a body and a fixed frame (a clamp's ghost element).
struct BondLink {
  static constexpr int fixed = -1;
  int body_a = fixed;
  int body_b = fixed;
  BondEndPose fixed_a, fixed_b;  ///< pose of a fixed end (used when body_* == fixed)
  BeamBond law;
};

/// Dead load: fixed direction in space, ramped linearly from zero over `ramp` seconds, applied
/// at `anchor` (body frame) of `body`.
struct DeadLoad {
  int body = 0;
  Vec3 anchor = Vec3::Zero();
  Vec3 force = Vec3::Zero();   ///< N
  Vec3 moment = Vec3::Zero();  ///< N m
  double ramp = 0.0;           ///< s
  double factor(double t) const { return ramp > 0.0 && t < ramp ? t / ramp : 1.0; }
};

/// Bookkeeping of one fiber: a contiguous range of bodies. The body origin of an element is its
/// centre of mass: the axis midpoint for interior elements, shifted by `end_offset` toward the
/// cap for the two end elements (see fiber_builder.hpp). Anchors are in the body frame.
struct FiberRecord {
  int first_body = 0;
  int elements = 0;
  double radius = 0.0;          ///< m
  double element_length = 0.0;  ///< m, cylinder length of one element
  /// m: an end element's centre of mass lies this far from its axis midpoint toward its cap
  /// (0 for a single-element fiber, whose two caps balance).
  double end_offset = 0.0;
  int tip_body() const { return first_body + elements - 1; }
  int start_body() const { return first_body; }
  /// Axis midpoint of element e (0 ... elements - 1) in its body frame.
  Vec3 axis_midpoint(int e) const {
    if (elements < 2) return Vec3::Zero();
    return Vec3(0.0, 0.0, e == 0 ? end_offset : e == elements - 1 ? -end_offset : 0.0);
  }
  /// Axis end points of element e (toward the fiber's start and toward its end), body frame.
  Vec3 element_start(int e) const { return axis_midpoint(e) - Vec3(0, 0, 0.5 * element_length); }
  Vec3 element_end(int e) const { return axis_midpoint(e) + Vec3(0, 0, 0.5 * element_length); }
  /// The fiber's axis end points (centres of its end caps) in the frames of its end bodies.
  Vec3 tip_anchor() const { return element_end(elements - 1); }
  Vec3 start_anchor() const { return element_start(0); }
};

/// Interface for forces advanced explicitly (contacts). Implemented in contact/.
class ExplicitForceModel {
 public:
  virtual ~ExplicitForceModel() = default;
  virtual void add_forces(double t, const State& s, Forces& out) const = 0;
  virtual void commit_step(double t, double dt, const State& s) = 0;
  virtual double step_limit(const State& s) const = 0;
  virtual void set_step_policy(const ExplicitStepPolicy& /*policy*/) {}
  virtual double elastic_energy(const State& s) const = 0;
};

class DemSystem final : public MechanicalSystem {
 public:
  /// Adds a body at rest pose (x, q); returns its index.
  int add_body(const BodyInertia& inertia, const Vec3& x, const Quat& q);
  void add_bond(BondLink link);
  /// Restricts how body i may move (see Motion).
  void set_motion(int body, Motion motion, const Vec3& axis = Vec3::UnitZ()) {
    inertia_.at(body).motion = motion;
    inertia_.at(body).axis = axis.normalized();
  }
  void add_load(const DeadLoad& load);
  void add_fiber_record(const FiberRecord& f) { fibers_.push_back(f); }
  void set_gravity(const Vec3& g) { gravity_ = g; }
  /// Mass-proportional background damping, 1/s: F = -c m v, T = -c I w.
  void set_global_damping(double c) { global_damping_ = c; }
  void set_explicit_model(std::unique_ptr<ExplicitForceModel> m) { explicit_ = std::move(m); }

  /// Rest/initial state of all bodies as added (velocities zero unless set later).
  const State& initial_state() const { return initial_; }
  State& initial_state() { return initial_; }

  const std::vector<FiberRecord>& fibers() const { return fibers_; }
  const std::vector<BondLink>& bonds() const { return bonds_; }
  const std::vector<DeadLoad>& loads() const { return loads_; }
  const Vec3& gravity() const { return gravity_; }

  /// Axis end point (tip) of fiber i at the "end" side, world frame.
  Vec3 fiber_tip(const State& s, std::size_t fiber) const;
  /// Gravitational potential energy, J (relative to the origin).
  double gravity_energy(const State& s) const;
  /// Elastic energy (J) and world joint position (m, the anchor on the bond's first movable
  /// end) of every bond, in bonds() order: where the bond energy sits, for layer sums.
  struct BondSample {
    double energy = 0.0;
    Vec3 position = Vec3::Zero();
  };
  std::vector<BondSample> bond_samples(const State& s) const;

  // MechanicalSystem
  std::size_t body_count() const override { return inertia_.size(); }
  const std::vector<BodyInertia>& inertia() const override { return inertia_; }
  void implicit_forces(double t, const State& s, Forces& out) const override;
  bool implicit_forces_of(double t, const State& s, std::size_t first, std::size_t last,
                          Forces& out, ForcePowers& powers) const override;
  void explicit_forces(double t, const State& s, Forces& out) const override;
  bool has_explicit_forces() const override { return explicit_ != nullptr; }
  void commit_explicit_step(double t, double dt, const State& s) override;
  double explicit_step_limit(const State& s) const override;
  void set_explicit_step_policy(const ExplicitStepPolicy& policy) override {
    if (explicit_) explicit_->set_step_policy(policy);
  }
  std::vector<std::pair<std::size_t, std::size_t>> implicit_coupling() const override;
  /// Analytic (BeamBond::linearise for bonds and clamps; background damping, whose torque
  /// -c I_w(q) w depends on orientation; dead loads, whose lever arm turns with the body).
  /// Not pre-summed: one block per bond end pair, per damped body and per load.
  bool implicit_linearisation(double t, const State& s,
                              std::vector<LinearisationBlock>& out) const override;
  bool implicit_linearisation_of(double t, const State& s, std::size_t first, std::size_t last,
                                 std::vector<LinearisationBlock>& out) const override;
  PotentialEnergies potential_energies(double t, const State& s) const override;
  /// Velocity Verlet with damping at the predicted velocity is stable for
  /// h <= 2 / (g + sqrt(g^2 + w^2)); w^2 and g are Gershgorin bounds on lambda_max(M^-1 K) and
  /// lambda_max(M^-1 C) (+ background damping) of the linearised bonds at rest: `bond` for all
  /// modes coupled, the per-mode fields for each part of K and C alone. Provably stable when
  /// C = tau K (the Kelvin-Voigt bonds of add_fiber), whose modes are those of K.
  CriticalSteps critical_steps() const override;
  double length_scale() const override;
  /// The highest bond frequency (undamped Gershgorin bound, rad/s), 1 without bonds.
  double rate_scale() const override;

 private:
  BondEndPose end_pose(const State& s, int body, const BondEndPose& fixed) const;
  /// The bonds with a movable end in [first, last), each once, in bond order: those whose
  /// owner (bond_owner_) is in the range.
  void bonds_of_range(std::size_t first, std::size_t last, std::vector<int>& bonds) const;
  /// The same as bond indices [first, last), where the bonds were added in the order of their
  /// owners (fibers, one after the other: every bed): no list to build, per range evaluated.
  std::optional<std::pair<int, int>> bond_interval(std::size_t first, std::size_t last) const;
  /// The linearisation blocks of one bond, of body i's background damping and of one dead
  /// load, appended to out (implicit_linearisation's parts).
  void add_bond_linearisation(const State& s, const BondLink& link,
                              std::vector<LinearisationBlock>& out) const;
  void add_damping_linearisation(const State& s, std::size_t i,
                                 std::vector<LinearisationBlock>& out) const;
  void add_load_linearisation(double t, const State& s, const DeadLoad& load,
                              std::vector<LinearisationBlock>& out) const;
  /// Gravity, background damping and the dead loads of body i, added to out; powers likewise.
  void add_body_terms(double t, const State& s, std::size_t i, Forces& out,
                      ForcePowers& powers) const;

  std::vector<BodyInertia> inertia_;
  State initial_;
  std::vector<BondLink> bonds_;
  std::vector<DeadLoad> loads_;
  /// Per body, in increasing order: the bonds with it as an end, and its dead loads.
  std::vector<std::vector<int>> bonds_of_body_, loads_of_body_;
  /// Per bond, the body it is counted with in a range: its first movable end. Whether that is
  /// non-decreasing in bond order (bond_interval()).
  std::vector<int> bond_owner_;
  bool owners_in_order_ = true;
  std::vector<FiberRecord> fibers_;
  Vec3 gravity_ = Vec3::Zero();
  double global_damping_ = 0.0;
  std::unique_ptr<ExplicitForceModel> explicit_;
};

}  // namespace fiberdem
