#pragma once
/// The contract between physics and time integration: a MechanicalSystem evaluates forces,
/// torques and energies for a State it is handed, and never keeps a "current" solution.

#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "state.hpp"

namespace fiberdem {

/// Forces (N) and torques (N m) on every body, world frame, plus the power bookkeeping the
/// integrator needs for the energy budget.
struct Forces {
  std::vector<Vec3> force;
  std::vector<Vec3> torque;
  double dissipation_power = 0.0;       ///< W, >= 0: dissipated by damping and friction
  double bond_dissipation_power = 0.0;  ///< W, >= 0: the part of it in bond damping
  double external_power = 0.0;          ///< W: power of loads and gravity on the bodies

  void reset(std::size_t n) {
    force.assign(n, Vec3::Zero());
    torque.assign(n, Vec3::Zero());
    dissipation_power = 0.0;
    bond_dissipation_power = 0.0;
    external_power = 0.0;
  }
};

/// The powers of Forces (W), for a part of the bodies.
struct ForcePowers {
  double dissipation = 0.0, bond_dissipation = 0.0, external = 0.0;
};

/// Potential energies (J) of a state.
struct PotentialEnergies {
  double bond = 0.0;     ///< elastic energy stored in bonds
  double contact = 0.0;  ///< elastic energy stored in contacts
};

/// Critical explicit (velocity Verlet) steps, s, including the shortening by damping;
/// infinity when a mode is absent. The per-mode bond steps are diagnostics (which mode limits);
/// `bond` is the limit of all bond modes together (shear couples to rotation and so to
/// bending), the one that bounds the whole linearised bond system. min() is the smallest of all
/// and is a stable step.
struct CriticalSteps {
  static constexpr double none = std::numeric_limits<double>::infinity();
  double bond_axial = none;
  double bond_shear = none;  ///< shear with the rotation it drives
  double bond_bending = none;
  double bond_twist = none;
  double bond = none;  ///< all bond modes coupled, and background damping
  double contact = none;
  double min() const;
};

/// How the integrator takes the explicit forces' time scales (integrator settings, applied by
/// MechanicalSystem::set_explicit_step_policy): each step is at most
/// - contact_fraction x the Hertz contact time at the normal speed (closing or opening) of each
///   touching pair, and of each pair that may close within the step;
/// - critical_fraction x 2 / (g + sqrt(g^2 + omega^2)), the damped Verlet limit with Gershgorin
///   bounds omega^2 and g over each body's contacts (stiffness and normal damping, contact-point
///   masses). 0.15 of the undamped 2 / omega was needed while bond damping could make the
///   default bond step unstable; with damped bounds for bonds and contacts, 0.5 reproduces
///   cases/impact_demo.toml's peak forces within 0.1 % of a run at 1/5 of the step (and the old
///   step count), where 0.15 took 3.4 times as many steps for the same answer.
/// The ceiling is the integrator's: the largest step it ever takes (explicit: its fixed bond
/// step; imex: its cap), s. A limit above it need not be resolved, so the limit is
/// min(limit, ceiling), and a pair that cannot close within the ceiling costs no Hertz time
/// (explicit at E_b = 1e10, whose bond step is 8 times shorter than the contacts', spends no
/// time on them).
struct ExplicitStepPolicy {
  double contact_fraction = 0.02;
  double critical_fraction = 0.5;
  double ceiling = std::numeric_limits<double>::infinity();
};

/// Thrown by a force evaluation that cannot produce a usable result for this state (a
/// non-finite force, an impossible overlap). Integrators treat it as recoverable: they cut the
/// step and retry, and report it as a failure only when that does not help.
struct RecoverableEvaluationError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Linearised implicit forces about a state, in 6x6 blocks per (row body i, column body j):
/// stiffness K = -d(F_i, T_i)/d(dx_j, dtheta_j) and damping C = -d(F_i, T_i)/d(v_j, w_j),
/// world frame; dtheta is a world rotation vector applied as q_j -> exp(dtheta) q_j. K is taken
/// at the state's velocities, so it includes the position dependence of velocity-dependent
/// forces. Blocks may repeat a (row, col) pair: the consumer sums them.
struct LinearisationBlock {
  std::size_t row, col;
  Mat6 stiffness, damping;
};

class MechanicalSystem {
 public:
  virtual ~MechanicalSystem() = default;

  virtual std::size_t body_count() const = 0;
  virtual const std::vector<BodyInertia>& inertia() const = 0;

  /// Smooth, stiff forces advanced implicitly (bonds, loads, gravity, background damping).
  /// Must be a pure function of (t, s). `out` is reset by the callee.
  virtual void implicit_forces(double t, const State& s, Forces& out) const = 0;

  /// implicit_forces() of bodies [first, last) alone, for a range that no implicit force couples
  /// to other bodies (a run of consecutive bodies closed under implicit_coupling(), such as one
  /// fiber): their entries of out.force and out.torque are overwritten, every other entry and
  /// out's powers are left as they are, and the range's part of the powers is `powers`. Each
  /// body's force is the one implicit_forces() gives. false: not offered (the caller then
  /// evaluates all bodies).
  virtual bool implicit_forces_of(double /*t*/, const State& /*s*/, std::size_t /*first*/,
                                  std::size_t /*last*/, Forces& /*out*/,
                                  ForcePowers& /*powers*/) const {
    return false;
  }

  /// Forces advanced explicitly (contacts), added to `out` (not reset). May read history that
  /// is only changed by commit_explicit_step().
  virtual void explicit_forces(double /*t*/, const State& /*s*/, Forces& /*out*/) const {}
  virtual bool has_explicit_forces() const { return false; }
  /// Accepts the state at the end of an explicit (sub)step: contact history moves forward.
  virtual void commit_explicit_step(double /*t*/, double /*dt*/, const State& /*s*/) {}
  /// The fractions of its time scales that explicit_step_limit() takes, from the integrator's
  /// settings (make_integrator sets them); until then the defaults.
  virtual void set_explicit_step_policy(const ExplicitStepPolicy& /*policy*/) {}
  /// Largest stable explicit step for the explicit forces at this state, s (inf: no limit).
  virtual double explicit_step_limit(const State& /*s*/) const { return CriticalSteps::none; }

  /// Unordered pairs of distinct bodies coupled by implicit forces: the Jacobian's pattern.
  virtual std::vector<std::pair<std::size_t, std::size_t>> implicit_coupling() const = 0;

  virtual PotentialEnergies potential_energies(double t, const State& s) const = 0;

  /// Critical explicit steps of the implicit-force modes (and contact where known).
  virtual CriticalSteps critical_steps() const = 0;

  /// Typical length (m) and rate (1/s, the highest bond frequency) of the system, used to derive
  /// default tolerances and finite-difference increments that do not depend on the stiffness.
  virtual double length_scale() const = 0;
  virtual double rate_scale() const = 0;

  /// Writes into `out` (cleared by the callee) the exact linearisation of implicit_forces() at
  /// (t, s), computed from the body orientations q/|q| as implicit_forces() does; motion
  /// constraints (constrain()) are not applied. Blocks couple only bodies that
  /// implicit_coupling() pairs, or a body with itself. false: not available (the integrators
  /// then difference implicit_forces()).
  virtual bool implicit_linearisation(double /*t*/, const State& /*s*/,
                                      std::vector<LinearisationBlock>& /*out*/) const {
    return false;
  }

  /// implicit_linearisation() of bodies [first, last) alone, for a range that no implicit force
  /// couples to other bodies (as implicit_forces_of()): the blocks whose rows are in the range,
  /// in the order implicit_linearisation() gives them, so that sums per block are the same.
  /// false: not offered.
  virtual bool implicit_linearisation_of(double /*t*/, const State& /*s*/, std::size_t /*first*/,
                                         std::size_t /*last*/,
                                         std::vector<LinearisationBlock>& /*out*/) const {
    return false;
  }
};

}  // namespace fiberdem
