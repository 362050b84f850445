#include "ida_integrator.hpp"

#include <fmt/format.h>
#include <ida/ida.h>
#include <ida/ida_ls.h>
#include <sunmatrix/sunmatrix_sparse.h>

#include "sundials_integrator.hpp"

namespace fiberdem {

namespace {

class IdaIntegrator final : public SundialsIntegrator {
 public:
  IdaIntegrator(MechanicalSystem& system, const State& initial, double t0,
                const IntegratorSettings& settings)
      : SundialsIntegrator(system, initial, t0, settings), yp_(N_VClone(y_.get())) {
    // Consistent initial derivative: y'(t0) = f(t0, y0).
    ode_.rhs(t0, N_VGetArrayPointer(y_.get()), N_VGetArrayPointer(yp_.get()), true);
    mem_ = IDACreate(ctx_);
    if (!mem_) throw std::runtime_error("IDACreate failed");
    check(IDAInit(mem_, residual_callback, t0, y_.get(), yp_.get()), "IDAInit");
    check(IDASetUserData(mem_, this), "IDASetUserData");
    NVectorPtr atol(N_VClone(y_.get()));
    fill_tolerances(atol.get());
    check(IDASVtolerances(mem_, settings.rtol, atol.get()), "IDASVtolerances");
    check(IDASetLinearSolver(mem_, linear_solver_.get(), matrix_.get()), "IDASetLinearSolver");
    check(IDASetJacFn(mem_, jac_callback), "IDASetJacFn");
    check(IDASetMaxOrd(mem_, settings.order.value_or(2)), "IDASetMaxOrd");
    if (settings.max_step) check(IDASetMaxStep(mem_, *settings.max_step), "IDASetMaxStep");
    check(IDASetMaxNumSteps(mem_, -1), "IDASetMaxNumSteps");
    enable_quaternion_renormalisation();
  }
  ~IdaIntegrator() override { IDAFree(&mem_); }

  std::string name() const override { return "ida"; }

  SolverStats stats() const override {
    SolverStats s = counters();
    add_counters(s, before_restarts_);
    s.rhs_evaluations = ode_.evaluations();
    IDAGetLastStep(mem_, &s.last_step);
    if (s.last_step == 0.0) s.last_step = before_restarts_.last_step;  // no step since IDAReInit
    IDAGetLastOrder(mem_, &s.current_order);
    s.min_step = min_step_;
    s.max_step = max_step_;
    s.quaternion_renormalisations = renormalisations_;
    return s;
  }

 private:
  /// The counters IDAReInit zeroes, summed.
  static void add_counters(SolverStats& into, const SolverStats& from) {
    into.steps += from.steps;
    into.failed_steps += from.failed_steps;
    into.jacobian_evaluations += from.jacobian_evaluations;
    into.newton_iterations += from.newton_iterations;
    into.newton_failures += from.newton_failures;
    into.linear_setups += from.linear_setups;
    into.linear_iterations += from.linear_iterations;
    into.linear_failures += from.linear_failures;
  }
  void check(int flag, const char* call) const {
    check_sundials(flag, call, IDAGetReturnFlagName, t_);
  }
  double one_step(double t_stop) override {
    double t_reached = t_;
    check(IDASolve(mem_, t_stop, &t_reached, y_.get(), yp_.get(), IDA_ONE_STEP), "IDASolve");
    return t_reached;
  }
  void set_stop_time(double t_stop) override {
    check(IDASetStopTime(mem_, t_stop), "IDASetStopTime");
  }
  void set_step_cap(double h_max) override { check(IDASetMaxStep(mem_, h_max), "IDASetMaxStep"); }
  /// IDAReInit from the renormalised y with the consistent y' = f(t, y), first step = the last
  /// one. IDAReInit zeroes IDA's counters: they are kept in before_restarts_.
  void restart(double t) override {
    add_counters(before_restarts_, counters());
    double h = 0.0;
    IDAGetLastStep(mem_, &h);
    if (h > 0.0) before_restarts_.last_step = h;
    const int flag = rhs(t, N_VGetArrayPointer(y_.get()), N_VGetArrayPointer(yp_.get()), true);
    if (flag != 0)
      throw IntegrationError(
          fmt::format("ida: right-hand side failed after renormalising the quaternions at t = "
                      "{:.9g} s{}",
                      t, callback_error_.empty() ? "" : " (" + callback_error_ + ")"),
          t);
    if (before_restarts_.last_step > 0.0)
      check(IDASetInitStep(mem_, before_restarts_.last_step), "IDASetInitStep");
    check(IDAReInit(mem_, t, y_.get(), yp_.get()), "IDAReInit");
  }
  /// IDA's counters since the last IDAInit/IDAReInit.
  SolverStats counters() const {
    SolverStats s;
    s.steps = sundials_counter(IDAGetNumSteps, mem_, "IDAGetNumSteps");
    s.failed_steps = sundials_counter(IDAGetNumErrTestFails, mem_, "IDAGetNumErrTestFails");
    s.jacobian_evaluations = sundials_counter(IDAGetNumJacEvals, mem_, "IDAGetNumJacEvals");
    s.newton_iterations =
        sundials_counter(IDAGetNumNonlinSolvIters, mem_, "IDAGetNumNonlinSolvIters");
    s.newton_failures =
        sundials_counter(IDAGetNumNonlinSolvConvFails, mem_, "IDAGetNumNonlinSolvConvFails");
    s.linear_setups = sundials_counter(IDAGetNumLinSolvSetups, mem_, "IDAGetNumLinSolvSetups");
    s.linear_iterations = sundials_counter(IDAGetNumLinIters, mem_, "IDAGetNumLinIters");
    s.linear_failures = sundials_counter(IDAGetNumLinConvFails, mem_, "IDAGetNumLinConvFails");
    return s;
  }

  static int residual_callback(double t, N_Vector y, N_Vector yp, N_Vector r, void* self_) {
    auto* self = static_cast<IdaIntegrator*>(self_);
    double* res = N_VGetArrayPointer(r);
    const int flag = self->rhs(t, N_VGetArrayPointer(y), res, true);
    if (flag != 0) return flag;
    const double* ypp = N_VGetArrayPointer(yp);
    const sunindextype n = N_VGetLength(y);
    for (sunindextype k = 0; k < n; ++k) res[k] = ypp[k] - res[k];
    return 0;
  }
  static int jac_callback(double t, double cj, N_Vector y, N_Vector, N_Vector, SUNMatrix J,
                          void* self_, N_Vector, N_Vector, N_Vector) {
    auto* self = static_cast<IdaIntegrator*>(self_);
    const int flag = self->jacobian(t, N_VGetArrayPointer(y), J);
    if (flag != 0) return flag;
    double* values = SUNSparseMatrix_Data(J);
    const auto nnz = self->pattern_.nonzeros();
    for (sunindextype k = 0; k < nnz; ++k) values[k] = -values[k];
    for (const auto d : self->pattern_.diagonal_positions()) values[d] += cj;
    return 0;
  }

  NVectorPtr yp_;
  void* mem_ = nullptr;
  SolverStats before_restarts_;  ///< counters summed over the runs before each IDAReInit
};

}  // namespace

std::unique_ptr<Integrator> make_ida_integrator(MechanicalSystem& system, const State& initial,
                                                double t0, const IntegratorSettings& settings) {
  return std::make_unique<IdaIntegrator>(system, initial, t0, settings);
}

}  // namespace fiberdem
