#include "cvode_integrator.hpp"

#include <cvode/cvode.h>
#include <cvode/cvode_ls.h>
#include <cvode/cvode_proj.h>
#include <cmath>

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
    check(CVodeSetProjFn(mem_, projection_callback), "CVodeSetProjFn");
    check(CVodeSetMaxNumSteps(mem_, -1), "CVodeSetMaxNumSteps");
  }
  ~CvodeIntegrator() override { CVodeFree(&mem_); }

  std::string name() const override { return "cvode"; }

  SolverStats stats() const override {
    SolverStats s;
    s.steps = sundials_counter(CVodeGetNumSteps, mem_, "CVodeGetNumSteps");
    s.failed_steps = sundials_counter(CVodeGetNumErrTestFails, mem_, "CVodeGetNumErrTestFails");
    s.rhs_evaluations = ode_.evaluations();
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
    s.min_step = min_step_;
    s.max_step = max_step_;
    return s;
  }

 private:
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

  static int rhs_callback(double t, N_Vector y, N_Vector ydot, void* self) {
    return static_cast<CvodeIntegrator*>(self)->rhs(t, N_VGetArrayPointer(y),
                                                    N_VGetArrayPointer(ydot), true);
  }
  static int jac_callback(double t, N_Vector y, N_Vector, SUNMatrix J, void* self, N_Vector,
                          N_Vector, N_Vector) {
    return static_cast<CvodeIntegrator*>(self)->jacobian(t, N_VGetArrayPointer(y), J);
  }
  /// corr = P(y) - y for every quaternion block; err loses its component along q.
  static int projection_callback(double, N_Vector ycur, N_Vector corr, double, N_Vector err,
                                 void*) {
    const double* y = N_VGetArrayPointer(ycur);
    double* c = N_VGetArrayPointer(corr);
    double* e = err ? N_VGetArrayPointer(err) : nullptr;
    const sunindextype n = N_VGetLength(ycur);
    for (sunindextype k = 0; k < n; ++k) c[k] = 0.0;
    for (sunindextype b = 0; b < n; b += kBodyStride) {
      const double* q = y + b + 3;
      const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
      if (!(norm > 0.0)) return -1;
      for (int k = 0; k < 4; ++k) c[b + 3 + k] = q[k] / norm - q[k];
      if (e) {
        double dot = 0.0;
        for (int k = 0; k < 4; ++k) dot += e[b + 3 + k] * q[k] / norm;
        for (int k = 0; k < 4; ++k) e[b + 3 + k] -= dot * q[k] / norm;
      }
    }
    return 0;
  }

  void* mem_ = nullptr;
};

}  // namespace

std::unique_ptr<Integrator> make_cvode_integrator(MechanicalSystem& system, const State& initial,
                                                  double t0, const IntegratorSettings& settings) {
  return std::make_unique<CvodeIntegrator>(system, initial, t0, settings);
}

}  // namespace fiberdem
