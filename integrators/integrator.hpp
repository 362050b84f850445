#pragma once
/// One interface for every time stepper. An Integrator owns the state and the time; the
/// MechanicalSystem only evaluates forces for states it is handed.
///
/// Contact coupling (bonds implicit, contacts explicit); the method names and factories are in
/// integrator_registry.hpp:
/// - imex (the default): implicit-explicit Newmark (imex_newmark.hpp): bonds by the average
///   acceleration rule with a lagged Newton matrix, contacts by velocity Verlet, one contact
///   evaluation per step, the step capped by explicit_step_limit() only, so its cost does not
///   depend on the bond modulus.
/// - explicit: velocity Verlet on bonds and contacts together; each step is
///   min(safety * bond critical step, MechanicalSystem::explicit_step_limit()).
/// - cvode, ida: the right-hand side holds bonds and contacts; contact forces are re-evaluated
///   at every Newton iterate (nothing is frozen or extrapolated) but are kept out of the Newton
///   matrix, which holds the bond terms only (analytic, analytic_jacobian.hpp). Before every
///   internal step (one-step mode) the step is capped at explicit_step_limit(), so each implicit
///   step is an explicit contact substep. Order: the BDF order (max 2 by default); stability:
///   A-stable for the bonds, the cap for the contacts. They land on every output time (a stop
///   time): their interpolants, evaluated inside steps far longer than the stiff bond periods,
///   put the bond energy off by up to 15 times (cases/cantilever.toml sampled every 0.1 ms with
///   arkode), which the energy check then reads as a blow-up.
/// - arkode: ARKStep IMEX: contacts in the explicit (ERK) part, bonds and kinematics in the
///   implicit (DIRK) part, with ARKStepSetStabilityFn returning the same cap; order 3.
/// - Contact history (the Mindlin spring) is committed after every accepted step and advanced
///   inside a step by the trapezoidal rule at the evaluation time (contact/contact_model.hpp),
///   so the normal and tangential parts are at the same time level.
/// - imex and explicit never shorten a step for an output: the sample is interpolated inside the
///   step that passes it (dense_output.hpp), with the contacts evaluated at that state.
/// Why not literal sub-cycling inside a CVODE step: a multistep method keeps a history, and a
/// state changed between steps needs CVodeReInit (order-1 restart and a new Jacobian; 2,000
/// restarts made a run 4-5x slower); ARKStepReset likewise forces a new Jacobian (SUNDIALS 6.4
/// arkInit with RESET_INIT sets initsetup); MRIStep in SUNDIALS 6.4.1 is fixed-step at the slow
/// level. imex_newmark.hpp gives the measurements behind the choice.

#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "integrators/energy_ledger.hpp"
#include "integrators/rank_group.hpp"
#include "model/mechanical_system.hpp"

namespace fiberdem {

/// Absolute tolerances per kind of unknown; the ODE state has separate ones so that the stiff,
/// tiny bond vibrations are not resolved needlessly: a velocity tolerance below the velocity of
/// a position-tolerance-sized vibration at the highest bond frequency makes BDF track modes that
/// carry no energy worth resolving (measured on a stiff chain: about 10x the steps).
struct Tolerances {
  double position = 0.0;          ///< m
  double orientation = 0.0;       ///< rad (the rotation-vector unknowns)
  double velocity = 0.0;          ///< m/s
  double angular_velocity = 0.0;  ///< rad/s
};

/// imex: where the bonds are implicit. automatic: in steps longer than `safety` of the bonds'
/// stable explicit step (where contacts limit the step below it, the bonds join the explicit
/// part: velocity Verlet, no solve); always: in every step.
enum class ImplicitBonds { automatic, always };

struct IntegratorSettings {
  std::string method = "imex";  ///< a name in integrator_registry.hpp
  /// klu (built into each method), or a registered back-end (integrators/sparse_linear_solver.hpp):
  /// petsc, where the executable has it.
  std::string linear_solver = "klu";
  std::string linear_solver_options;  ///< the back-end's: [integrator.petsc] options
  double rtol = 1e-4;
  /// Unset absolute tolerances default to: position 1e-6 * length_scale, orientation 1e-6,
  /// velocity = position * rate_scale, angular velocity = orientation * rate_scale. Both scales
  /// come from the system (element length, highest bond frequency), so the defaults are the
  /// same rule at every bond modulus: a vibration with amplitude below the position tolerance
  /// is not resolved, whatever its frequency.
  std::optional<double> atol_position, atol_orientation, atol_velocity, atol_angular_velocity;
  std::optional<double> dt;        ///< explicit: fixed step (default safety * critical step)
  double safety = 0.8;             ///< explicit: fraction of the smallest critical step
  std::optional<double> max_step;  ///< implicit: largest step, s (imex: default 100 bond
                                   ///< critical steps where no contact limits the step)
  ImplicitBonds implicit_bonds = ImplicitBonds::automatic;
  /// The fractions of the explicit forces' time scales a step may take (contacts).
  ExplicitStepPolicy step_policy;
  std::optional<int>
      order;  ///< cvode/ida: max BDF order (default 2); arkode: method order (default 3)
  /// The ranks of a distributed run (rank_group.hpp), or null: this process alone. imex shares
  /// the bond solve out over them; the other methods run on one rank.
  std::shared_ptr<const RankGroup> ranks;
};

/// Resolves the defaults above for a given system.
Tolerances resolve_tolerances(const IntegratorSettings& s, const MechanicalSystem& sys);

/// Counters reported in every summary. Fields that a method does not have stay 0.
struct SolverStats {
  std::int64_t steps = 0;
  std::int64_t failed_steps = 0;  ///< error-test failures
  std::int64_t rhs_evaluations = 0;
  std::int64_t jacobian_evaluations = 0;
  std::int64_t newton_iterations = 0;
  std::int64_t newton_failures = 0;  ///< nonlinear convergence failures
  /// imex: Newton iterations summed over the independent runs of bodies (fibers), each of which
  /// iterates only until its own correction passes
  std::int64_t newton_run_iterations = 0;
  std::int64_t linear_setups = 0;      ///< matrix factorisations (KLU numeric refactor)
  std::int64_t linear_iterations = 0;  ///< Krylov iterations (linear_solver = "petsc")
  std::int64_t linear_failures = 0;    ///< linear solves that did not converge (petsc)
  std::int64_t explicit_substeps = 0;
  std::int64_t explicit_bond_steps = 0;  ///< imex: steps that took the bonds explicitly
  std::int64_t stability_limited_steps = 0;
  /// imex: relinearisations of one fiber's bonds alone (it converged slowly), next to the whole
  /// system's in jacobian_evaluations
  std::int64_t run_linearisations = 0;
  /// cvode, ida, arkode: moves of the orientation unknowns' references (each a solver restart;
  /// rigid_body_ode.hpp)
  std::int64_t orientation_rebases = 0;
  double last_step = 0.0;  ///< s
  double min_step = 0.0;   ///< s, smallest accepted step
  double max_step = 0.0;   ///< s, largest accepted step
  int current_order = 0;
};

/// Counters of a run that was continued from a checkpoint: `earlier` up to the checkpoint, then
/// `later` from the integrator made there (counts add; min and max steps combine; the last step
/// and the order are later's).
SolverStats combine_stats(const SolverStats& earlier, const SolverStats& later);

/// Where an integrator stands, for checkpoints (app/checkpoint.hpp). `t`, `state` and `ledger`
/// are the method's own: a one-step method (explicit, imex) is up to one step ahead of the last
/// output sample, which `output_*` hold (what time(), state() and ledger() report). `forces` are
/// what a method carries from one step to the next and cannot recompute from the state: explicit,
/// the forces at `state` as its last step evaluated them (damping at the predicted velocity);
/// imex, the Newmark-consistent bond part, then the contact part. The contact history is the
/// system's, saved apart (ContactModel::saved_history()).
struct IntegratorSnapshot {
  std::string method;
  double t = 0.0;
  State state;
  EnergyLedger ledger;
  double output_t = 0.0;
  State output_state;
  EnergyLedger output_ledger;
  std::vector<Forces> forces;
};

/// Throws std::invalid_argument unless `s` is of `method`, for `bodies` bodies, with `forces`
/// force sets (for the integrators' restore()).
void check_snapshot(const IntegratorSnapshot& s, const std::string& method, std::size_t bodies,
                    std::size_t forces);

/// A solver failure: what failed, at which simulated time, and on which body where the method
/// knows it (-1: not one body, or unknown).
struct IntegrationError : std::runtime_error {
  IntegrationError(const std::string& what, double time, int on_body = -1)
      : std::runtime_error(what), t(time), body(on_body) {}
  double t;
  int body;
};

class Integrator {
 public:
  virtual ~Integrator() = default;
  /// Advances the state to exactly t_out (> time()). Throws IntegrationError; the state then
  /// holds the last successfully reached time.
  virtual void advance_to(double t_out) = 0;
  virtual double time() const = 0;
  virtual const State& state() const = 0;
  virtual SolverStats stats() const = 0;
  virtual std::string name() const = 0;
  /// Energy ledger (energy_ledger.hpp) at time().
  virtual EnergyLedger ledger() const = 0;
  /// Where the integrator stands (see IntegratorSnapshot).
  virtual IntegratorSnapshot snapshot() const = 0;
  /// Continues from `s`, a snapshot of an integrator of the same method. This integrator must have
  /// been made at (s.state, s.t), with the system's contact history restored to that state.
  /// explicit then continues bit for bit; imex relinearises its Newton matrix, and the SUNDIALS
  /// methods start their history afresh (order 1, a new Jacobian): they continue to their
  /// tolerance. Statistics are not restored (combine_stats). Throws std::invalid_argument when
  /// `s` does not fit.
  virtual void restore(const IntegratorSnapshot& s) = 0;
  double dissipated_energy() const { return ledger().dissipated; }
  double external_work() const { return ledger().external_work; }
};

/// Creates the integrator named by settings.method, starting from `initial` at time t0.
/// Throws std::invalid_argument for an unknown method or an unavailable linear solver.
std::unique_ptr<Integrator> make_integrator(const IntegratorSettings& settings,
                                            MechanicalSystem& system, const State& initial,
                                            double t0 = 0.0);

}  // namespace fiberdem
