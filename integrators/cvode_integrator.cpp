#include "cvode_integrator.hpp"

#include <cvode/cvode.h>
#include <cvode/cvode_ls.h>

#include "sundials_integrator.hpp"

namespace fiberdem {

namespace {

class CvodeIntegrator final : public SundialsIntegrator {
 public:
  CvodeIntegrator(MechanicalSystem& system, const State& initial, double t0,
                  const IntegratorSettings& settings)
      : SundialsIntegrator(system, initial, t0, settings) {
    mem_ = CVodeCreate(CV_BDF, ctx_);
    if (!mem_) throw std::runtime_error("CVodeCreate failed");
    check(CVodeInit(mem_, rhs_callback, t0, y_.get()), "CVodeInit");
    check(CVodeSetUserData(mem_, this), "CVodeSetUserData");
    NVectorPtr atol(N_VClone(y_.get()));
    fill_tolerances(atol.get());
    check(CVodeSVtolerances(mem_, settings.rtol, atol.get()), "CVodeSVtolerances");
    check(CVodeSetLinearSolver(mem_, linear_solver_.get(), matrix_.get()), "CVodeSetLinearSolver");
    check(CVodeSetJacFn(mem_, jac_callback), "CVodeSetJacFn");
    check(CVodeSetMaxOrd(mem_, settings.order.value_or(2)), "CVodeSetMaxOrd");
    if (settings.max_step) check(CVodeSetMaxStep(mem_, *settings.max_step), "CVodeSetMaxStep");
    check(CVodeSetMaxNumSteps(mem_, -1), "CVodeSetMaxNumSteps");
  }
  ~CvodeIntegrator() override { CVodeFree(&mem_); }

  std::string name() const override { return "cvode"; }

 private:
  SolverStats solver_counters() const override {
    SolverStats s;
    s.steps = sundials_counter(CVodeGetNumSteps, mem_, "CVodeGetNumSteps");
    s.failed_steps = sundials_counter(CVodeGetNumErrTestFails, mem_, "CVodeGetNumErrTestFails");
    s.jacobian_evaluations = sundials_counter(CVodeGetNumJacEvals, mem_, "CVodeGetNumJacEvals");
    s.newton_iterations =
        sundials_counter(CVodeGetNumNonlinSolvIters, mem_, "CVodeGetNumNonlinSolvIters");
    s.newton_failures =
        sundials_counter(CVodeGetNumNonlinSolvConvFails, mem_, "CVodeGetNumNonlinSolvConvFails");
    s.linear_setups = sundials_counter(CVodeGetNumLinSolvSetups, mem_, "CVodeGetNumLinSolvSetups");
    s.linear_iterations = sundials_counter(CVodeGetNumLinIters, mem_, "CVodeGetNumLinIters");
    s.linear_failures = sundials_counter(CVodeGetNumLinConvFails, mem_, "CVodeGetNumLinConvFails");
    CVodeGetLastStep(mem_, &s.last_step);
    CVodeGetLastOrder(mem_, &s.current_order);
    return s;
  }
  void check(int flag, const char* call) const {
    check_sundials(flag, call, CVodeGetReturnFlagName, t_);
  }
  double one_step(double t_stop) override {
    double t_reached = t_;
    const int flag = CVode(mem_, t_stop, y_.get(), &t_reached, CV_ONE_STEP);
    check(flag, "CVode");
    return t_reached;
  }
  void set_stop_time(double t_stop) override {
    check(CVodeSetStopTime(mem_, t_stop), "CVodeSetStopTime");
  }
  void set_step_cap(double h_max) override {
    check(CVodeSetMaxStep(mem_, h_max), "CVodeSetMaxStep");
  }
  /// CVodeReInit from the rebased y; it zeroes CVODE's counters. CVODE estimates the first
  /// step itself: starting from the last step instead gave a tumbling top 1.2 to 1.6 times
  /// the energy error (tests/test_orientation_unknowns.cpp).
  void restart(double t) override {
    bank_counters();
    check(CVodeReInit(mem_, t, y_.get()), "CVodeReInit");
  }

  static int rhs_callback(double t, N_Vector y, N_Vector ydot, void* self) {
    return static_cast<CvodeIntegrator*>(self)->rhs(t, N_VGetArrayPointer(y),
                                                    N_VGetArrayPointer(ydot), true);
  }
  static int jac_callback(double t, N_Vector y, N_Vector, SUNMatrix J, void* self, N_Vector,
                          N_Vector, N_Vector) {
    return static_cast<CvodeIntegrator*>(self)->jacobian(t, N_VGetArrayPointer(y), J);
  }
  void* mem_ = nullptr;
};

}  // namespace

std::unique_ptr<Integrator> make_cvode_integrator(MechanicalSystem& system, const State& initial,
                                                  double t0, const IntegratorSettings& settings) {
  return std::make_unique<CvodeIntegrator>(system, initial, t0, settings);
}

}  // namespace fiberdem
