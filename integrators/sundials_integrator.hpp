#pragma once
/// Shared machinery of the SUNDIALS adapters (CVODE, IDA, ARKStep): RAII for the context,
/// vectors, the sparse matrix and KLU; the colour-compressed Jacobian; the one-step loop that
/// keeps the energy ledger; and one return-code checker that names the failing call.
///
/// Linear algebra: the matrix pattern is fixed for the whole run (BlockJacobian), so KLU's
/// symbolic analysis runs once and every later setup is a numeric refactorisation. CVODE and
/// ARKStep zero the matrix before each Jacobian call, so the pattern is rewritten every time.
///
/// Quaternion norm: the quaternion rows q' = 1/2 (0, w) q conserve |q| exactly, but no
/// integrator here conserves it numerically (BDF and DIRK preserve linear invariants only), so
/// |q| drifts by a fraction of the local error every step. Forces use q/|q|, so the drift is not
/// an orientation error, but left alone it grows without bound (linearly in the step count), and
/// the absolute orientation tolerance then applies to a quaternion of the wrong size.
/// - cvode projects every step onto |q| = 1 (CVodeSetProjFn): the error estimate loses its
///   component along q, error control is otherwise unchanged.
/// - arkode and ida renormalise after an accepted step once max_b | |q_b| - 1 | exceeds
///   quaternion_renormalisation_threshold(), and tell the solver that y changed:
///   - arkode (a one-step method): ARKStepReset at the same time. Step size and error-controller
///     history are kept (SUNDIALS 6.4 arkInit with RESET_INIT), one extra right-hand side fills
///     the interpolant; error control is unchanged, since the next step only needs y_n.
///   - ida (multistep): IDAReInit with y' = f(t, y). BDF restarts at order 1 from the last step
///     size (IDASetInitStep) and rebuilds its history and Newton matrix, so the next few steps
///     are first order and may be shorter; that is why it happens only past the threshold, and
///     the count is reported (SolverStats::quaternion_renormalisations). IDA's own counters
///     restart with IDAReInit; the reported ones are summed over the restarts.
///   The jump itself is not seen by the error estimator (it is applied between steps); it is
///   purely radial, at most the threshold, and changes no force.
///   Measured (tests/test_quaternion_norm.cpp, torque-free top, 100 turns): without it |q|
///   drifted to 2.4e-3 / 3.2e-4 (arkode, rtol 1e-4 / 1e-6) and 3.8e-4 / 4.0e-5 (ida); with it
///   arkode restarts 2 / 15 times in 6 430 / 11 665 steps and ida 0 / 2 times in 24 435 /
///   47 448 steps, with unchanged energy and momentum errors.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sundials/sundials_linearsolver.h>
#include <sundials/sundials_matrix.h>

#include "integrators/analytic_jacobian.hpp"
#include "integrators/block_jacobian.hpp"
#include "integrators/integrator.hpp"
#include "integrators/rigid_body_ode.hpp"
#include "integrators/sparse_linear_solver.hpp"

namespace fiberdem {

struct SundialsDeleter {
  void operator()(N_Vector v) const { N_VDestroy(v); }
  void operator()(SUNMatrix m) const { SUNMatDestroy(m); }
  void operator()(SUNLinearSolver s) const { SUNLinSolFree(s); }
};
using NVectorPtr = std::unique_ptr<std::remove_pointer_t<N_Vector>, SundialsDeleter>;
using SunMatrixPtr = std::unique_ptr<std::remove_pointer_t<SUNMatrix>, SundialsDeleter>;
using LinearSolverPtr = std::unique_ptr<std::remove_pointer_t<SUNLinearSolver>, SundialsDeleter>;

/// Owns a SUNContext (SUNDIALS 6 signature; SUNDIALS 7 changes it, keep it here only).
class SundialsContext {
 public:
  SundialsContext();
  ~SundialsContext();
  SundialsContext(const SundialsContext&) = delete;
  SundialsContext& operator=(const SundialsContext&) = delete;
  operator SUNContext() const { return ctx_; }

 private:
  SUNContext ctx_ = nullptr;
};

/// The solvers' XGetReturnFlagName: returns a malloc'ed name.
using FlagNameFn = char* (*)(long int);

/// Throws IntegrationError("<call> failed with <flag name> (<flag>) at t = ...") if flag < 0.
void check_sundials(int flag, const char* call, FlagNameFn flag_name, double t);

/// One solver counter, read through its getter (e.g. CVodeGetNumSteps): a failed read is a
/// programming error (a null or wrong memory block), so it throws std::logic_error naming the
/// getter instead of reporting a zero.
template <class Getter>
std::int64_t sundials_counter(Getter get, void* mem, const char* name) {
  long value = 0;
  if (get(mem, &value) < 0) throw std::logic_error(std::string(name) + " failed");
  return value;
}

/// | |q| - 1 | past which arkode and ida renormalise: 10 times the error the controller allows
/// per step in a unit quaternion's component, atol_orientation + rtol. A radial change that
/// small is within what error control tolerates every few steps, and large enough that the
/// restarts stay rare (the drift per step is a fraction of the local error).
double quaternion_renormalisation_threshold(double rtol, double atol_orientation);

/// max over the bodies of | |q| - 1 |, y in the RigidBodyOde layout.
double quaternion_norm_drift(const double* y, std::size_t bodies);

class SundialsIntegrator : public Integrator {
 public:
  void advance_to(double t_out) final;
  double time() const final { return t_; }
  const State& state() const final { return state_; }
  EnergyLedger ledger() const final { return ledger_; }
  /// The solvers land on every output time: the snapshot is the state there, and a restore
  /// keeps the ledger (this integrator was made at that state: a fresh BDF or ARK history).
  IntegratorSnapshot snapshot() const final;
  void restore(const IntegratorSnapshot& s) final;

 protected:
  SundialsIntegrator(MechanicalSystem& system, const State& initial, double t0,
                     const IntegratorSettings& settings);

  /// Takes one internal step, not past t_stop; returns the time reached.
  virtual double one_step(double t_stop) = 0;
  virtual void set_stop_time(double t_stop) = 0;
  /// Caps the next step (CVODE, IDA: explicit contact stability; ARKStep uses its stability
  /// function instead and ignores this).
  virtual void set_step_cap(double /*h_max*/) {}
  /// y_ was changed at time t (quaternions renormalised): restart the solver from it. Called
  /// only after enable_quaternion_renormalisation().
  virtual void restart(double /*t*/) {}
  /// arkode, ida: renormalise the quaternions in y_ after accepted steps whose drift exceeds
  /// quaternion_renormalisation_threshold(), then restart().
  void enable_quaternion_renormalisation();

  // Callback bodies shared by the adapters. They return 0, 1 (recoverable) or -1 (fatal).
  /// Runs body() under the three-way failure contract of SUNDIALS callbacks.
  template <class Body>
  int guarded(Body&& body) {
    try {
      body();
      return 0;
    } catch (const RecoverableEvaluationError&) {
      return 1;
    } catch (const std::exception& e) {
      callback_error_ = e.what();
      return -1;
    }
  }
  int rhs(double t, const double* y, double* ydot, bool include_explicit);
  /// Writes pattern and values of df/dy (implicit forces) into J.
  int jacobian(double t, const double* y, SUNMatrix J);

  /// Tolerances in the ODE layout, and the finite-difference scales atol/rtol.
  void fill_tolerances(N_Vector atol) const;

  MechanicalSystem& system_;
  IntegratorSettings settings_;
  Tolerances tolerances_;
  SundialsContext ctx_;
  RigidBodyOde ode_;
  BlockJacobian pattern_;
  AnalyticJacobian analytic_;  ///< built once; fill() is false where the system has none
  NVectorPtr y_;
  SunMatrixPtr matrix_;
  /// linear_solver other than "klu": the back-end under linear_solver_ (declared first, so
  /// that it outlives it).
  std::unique_ptr<SparseLinearSolver> backend_;
  LinearSolverPtr linear_solver_;
  std::vector<double> typical_;
  std::string callback_error_;  ///< message of a fatal exception inside a callback
  State state_;
  double t_;
  EnergyLedger ledger_;
  LedgerPowers last_powers_;  ///< at the last accepted step's end
  double min_step_ = 0.0, max_step_ = 0.0;
  std::int64_t renormalisations_ = 0;

 private:
  void update_ledger(double t_new, double t_old);
  /// Renormalises y_'s quaternions if they drifted past the threshold; true if it did.
  bool renormalise_if_drifted();
  double renormalisation_threshold_ = 0.0;  ///< 0: off
  std::vector<double> scratch_, jacobian_base_;
};

}  // namespace fiberdem
