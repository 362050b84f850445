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
  }
  ~IdaIntegrator() override { IDAFree(&mem_); }

  std::string name() const override { return "ida"; }

 private:
  SolverStats solver_counters() const override {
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
    IDAGetLastStep(mem_, &s.last_step);
    IDAGetLastOrder(mem_, &s.current_order);
    return s;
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
  /// IDAReInit from the rebased y with the consistent y' = f(t, y); it zeroes IDA's counters.
  /// IDA estimates the first step itself (see cvode_integrator.cpp).
  void restart(double t) override {
    bank_counters();
    const int flag = rhs(t, N_VGetArrayPointer(y_.get()), N_VGetArrayPointer(yp_.get()), true);
    if (flag != 0)
      throw IntegrationError(
          fmt::format("ida: right-hand side failed after rebasing the orientations at t = "
                      "{:.9g} s{}",
                      t, callback_error_.empty() ? "" : " (" + callback_error_ + ")"),
          t);
    check(IDAReInit(mem_, t, y_.get(), yp_.get()), "IDAReInit");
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
};

}  // namespace

std::unique_ptr<Integrator> make_ida_integrator(MechanicalSystem& system, const State& initial,
                                                double t0, const IntegratorSettings& settings) {
  return std::make_unique<IdaIntegrator>(system, initial, t0, settings);
}

}  // namespace fiberdem
