#include "arkode_integrator.hpp"

#include <arkode/arkode_arkstep.h>
#include <cmath>

#include "sundials_integrator.hpp"

namespace fiberdem {

namespace {

class ArkodeIntegrator final : public SundialsIntegrator {
 public:
  ArkodeIntegrator(MechanicalSystem& system, const State& initial, double t0,
                   const IntegratorSettings& settings)
      : SundialsIntegrator(system, initial, t0, settings), imex_(system.has_explicit_forces()) {
    mem_ =
        ARKStepCreate(imex_ ? explicit_callback : nullptr, implicit_callback, t0, y_.get(), ctx_);
    if (!mem_) throw std::runtime_error("ARKStepCreate failed");
    check(ARKStepSetUserData(mem_, this), "ARKStepSetUserData");
    NVectorPtr atol(N_VClone(y_.get()));
    fill_tolerances(atol.get());
    check(ARKStepSVtolerances(mem_, settings.rtol, atol.get()), "ARKStepSVtolerances");
    check(ARKStepSetLinearSolver(mem_, linear_solver_.get(), matrix_.get()),
          "ARKStepSetLinearSolver");
    check(ARKStepSetJacFn(mem_, jac_callback), "ARKStepSetJacFn");
    check(ARKStepSetOrder(mem_, settings.order.value_or(3)), "ARKStepSetOrder");
    if (settings.max_step) check(ARKStepSetMaxStep(mem_, *settings.max_step), "ARKStepSetMaxStep");
    check(ARKStepSetMaxNumSteps(mem_, -1), "ARKStepSetMaxNumSteps");
    check(ARKStepSetMaxNonlinIters(mem_, 5), "ARKStepSetMaxNonlinIters");
    // Maximum-order predictor (as CVODE's): with the default trivial predictor y_n, the first
    // Newton correction is O(h f), and once the convergence-rate estimate has decayed a stale
    // Newton matrix leaves an uncontrolled part of it in the stage: the error stalled at ~1e-5
    // on an oscillator for every rtol below 1e-5 (tests/test_integrator_convergence.cpp).
    check(ARKStepSetPredictorMethod(mem_, 1), "ARKStepSetPredictorMethod");
    // Newton matrix I - gamma J rebuilt (from the saved J: a KLU refactorisation) once
    // gamma = h A_ii moved by 1 % instead of ARKODE's default 20 %. With the stale matrix the
    // stiff bond modes gained energy: in the small-deflection verification run (20 elements,
    // P = 1e-3 EI/L^2, rtol 1e-5) bond noise grew from 1e-16 J to 1e-6 J, 1e5 times the load's
    // work, before bond damping absorbed it, and the energy stop (app/simulation.hpp) failed the
    // run. With 1 %: 3.7e-12 J dissipated (work minus stored energy, as it should be), the same
    // steps, no more setups there; +2 % steps, +3 % setups on cases/impact_demo.toml.
    check(ARKStepSetDeltaGammaMax(mem_, 0.01), "ARKStepSetDeltaGammaMax");
    if (imex_)
      check(ARKStepSetStabilityFn(mem_, stability_callback, this), "ARKStepSetStabilityFn");
  }
  ~ArkodeIntegrator() override { ARKStepFree(&mem_); }

  std::string name() const override { return "arkode"; }

 private:
  /// (ARKStepReset keeps the counters: nothing to bank)
  SolverStats solver_counters() const override {
    SolverStats s;
    s.steps = sundials_counter(ARKStepGetNumSteps, mem_, "ARKStepGetNumSteps");
    s.failed_steps = sundials_counter(ARKStepGetNumErrTestFails, mem_, "ARKStepGetNumErrTestFails");
    s.jacobian_evaluations = sundials_counter(ARKStepGetNumJacEvals, mem_, "ARKStepGetNumJacEvals");
    s.newton_iterations =
        sundials_counter(ARKStepGetNumNonlinSolvIters, mem_, "ARKStepGetNumNonlinSolvIters");
    s.newton_failures = sundials_counter(ARKStepGetNumNonlinSolvConvFails, mem_,
                                         "ARKStepGetNumNonlinSolvConvFails");
    s.linear_setups =
        sundials_counter(ARKStepGetNumLinSolvSetups, mem_, "ARKStepGetNumLinSolvSetups");
    s.linear_iterations = sundials_counter(ARKStepGetNumLinIters, mem_, "ARKStepGetNumLinIters");
    s.linear_failures =
        sundials_counter(ARKStepGetNumLinConvFails, mem_, "ARKStepGetNumLinConvFails");
    s.stability_limited_steps =
        sundials_counter(ARKStepGetNumExpSteps, mem_, "ARKStepGetNumExpSteps");
    ARKStepGetLastStep(mem_, &s.last_step);
    s.current_order = settings_.order.value_or(3);
    return s;
  }
  void check(int flag, const char* call) const {
    check_sundials(flag, call, ARKStepGetReturnFlagName, t_);
  }
  double one_step(double t_stop) override {
    double t_reached = t_;
    check(ARKStepEvolve(mem_, t_stop, y_.get(), &t_reached, ARK_ONE_STEP), "ARKStepEvolve");
    return t_reached;
  }
  void set_stop_time(double t_stop) override {
    check(ARKStepSetStopTime(mem_, t_stop), "ARKStepSetStopTime");
  }
  /// One-step method: only y_n is needed, the step size and error history are kept.
  void restart(double t) override { check(ARKStepReset(mem_, t, y_.get()), "ARKStepReset"); }

  static int implicit_callback(double t, N_Vector y, N_Vector ydot, void* self) {
    auto* me = static_cast<ArkodeIntegrator*>(self);
    return me->rhs(t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot), !me->imex_);
  }
  static int explicit_callback(double t, N_Vector y, N_Vector ydot, void* self) {
    auto* me = static_cast<ArkodeIntegrator*>(self);
    return me->guarded(
        [&] { me->ode_.explicit_rhs(t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot)); });
  }
  static int jac_callback(double t, N_Vector y, N_Vector, SUNMatrix J, void* self, N_Vector,
                          N_Vector, N_Vector) {
    return static_cast<ArkodeIntegrator*>(self)->jacobian(t, N_VGetArrayPointer(y), J);
  }
  static int stability_callback(N_Vector y, double, double* h_stab, void* self) {
    auto* me = static_cast<ArkodeIntegrator*>(self);
    State s(me->system_.body_count());
    me->ode_.unpack(N_VGetArrayPointer(y), s);
    const double h = me->system_.explicit_step_limit(s);
    *h_stab = std::isfinite(h) ? h : -1.0;  // -1: no limit
    return 0;
  }

  bool imex_;
  void* mem_ = nullptr;
};

}  // namespace

std::unique_ptr<Integrator> make_arkode_integrator(MechanicalSystem& system, const State& initial,
                                                   double t0, const IntegratorSettings& settings) {
  return std::make_unique<ArkodeIntegrator>(system, initial, t0, settings);
}

}  // namespace fiberdem
