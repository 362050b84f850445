#pragma once
/// Shared machinery of the SUNDIALS adapters (CVODE, IDA, ARKStep): RAII for the context,
/// vectors, the sparse matrix and KLU; the colour-compressed Jacobian; the one-step loop that
/// keeps the energy ledger; and one return-code checker that names the failing call.
///
/// Linear algebra: the matrix pattern is fixed for the whole run (BlockJacobian), so KLU's
/// symbolic analysis runs once and every later setup is a numeric refactorisation. CVODE and
/// ARKStep zero the matrix before each Jacobian call, so the pattern is rewritten every time.
///
/// Orientations: the ODE's unknowns are rotation vectors theta from a reference orientation per
/// body (rigid_body_ode.hpp), so q is unit by construction: nothing is projected or
/// renormalised, and error control sees the rotation itself (rad). After an accepted step in
/// which some |theta| passed kRebaseAngle, every reference is moved onto its body (theta = 0)
/// and the solver restarts from that y at the same time (restart()):
/// - cvode and ida (multistep): CVodeReInit / IDAReInit (ida with y' = f(t, y)), the first step
///   the solver's own estimate. BDF restarts at order 1 and rebuilds its history and Newton
///   matrix, so the next few steps are first order and shorter. Their counters restart with the
///   ReInit; the reported ones are summed over the restarts (bank_counters()).
/// - arkode (a one-step method): ARKStepReset. Step size and error-controller history are kept
///   (SUNDIALS 6.4 arkInit with RESET_INIT), one extra right-hand side fills the interpolant,
///   and the Newton matrix is rebuilt; the next step only needs y_n, so error control is
///   unchanged.
/// A rebase changes no force and no state (to round-off); it happens once a body has turned
/// 90 degrees, so a bed, whose elements turn a fraction of that in an impact, sees none or a few
/// (SolverStats::orientation_rebases). Measured on a torque-free top over 100 turns
/// (tests/test_orientation_unknowns.cpp): see there.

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

class SundialsIntegrator : public Integrator {
 public:
  void advance_to(double t_out) final;
  double time() const final { return t_; }
  const State& state() const final { return state_; }
  EnergyLedger ledger() const final { return ledger_; }
  /// The solver's counters summed over its restarts, with this class's own (right-hand sides,
  /// step range, rebases).
  SolverStats stats() const final;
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
  /// y_ was rebased at time t: restart the solver from it (see the file comment).
  virtual void restart(double t) = 0;
  /// The solver's own counters since its last (re)initialisation, with its last step and order
  /// where it has them; rhs_evaluations, the step range and the rebases are filled in by stats().
  virtual SolverStats solver_counters() const = 0;
  /// Adds solver_counters() to the banked ones: for a restart that zeroes them (CVodeReInit,
  /// IDAReInit), called just before it.
  void bank_counters();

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

 private:
  void update_ledger(double t_new, double t_old);
  /// Rebases y_ if some |theta| passed kRebaseAngle; true if it did.
  bool rebase_if_turned();
  SolverStats banked_;  ///< counters summed over the runs before each zeroing restart
  std::vector<double> scratch_, jacobian_base_;
};

}  // namespace fiberdem
