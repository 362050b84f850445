#pragma once
/// Explicit velocity Verlet for rigid bodies, all forces (implicit and explicit parts) together.
///
/// Translation is the usual kick-drift-kick. Rotation kicks the world angular momentum
/// L = I_w w (so the gyroscopic torque needs no explicit term), drifts the orientation by the
/// exponential map q <- exp(h w_half) q, and recovers w = I_w^-1 L. Velocity-dependent forces
/// (damping) at the new positions are evaluated with the predicted velocity
/// v_half + h/2 a_old, which keeps the scheme second order for damped systems (using v_half
/// alone would make it first order).
///
/// Step: user `dt`, or safety * the smallest critical step of the bond modes
/// (MechanicalSystem::critical_steps().min(), which accounts for damping evaluated at the
/// predicted velocity); a user `dt` above that stable step is rejected with
/// std::invalid_argument before anything runs. When contacts are present each step is also
/// capped by the system's explicit_step_limit(). Outputs never shorten a step: the sample at an
/// output time is interpolated within the step that passes it (dense_output.hpp), and time(),
/// state() and the energy ledger describe that sample.

#include "integrators/dense_output.hpp"
#include "integrators/integrator.hpp"

namespace fiberdem {

class VelocityVerletIntegrator final : public Integrator {
 public:
  VelocityVerletIntegrator(MechanicalSystem& system, const State& initial, double t0,
                           const IntegratorSettings& settings);

  void advance_to(double t_out) override;
  double time() const override { return sampler_.t_output; }
  const State& state() const override { return sampler_.output; }
  SolverStats stats() const override { return stats_; }
  std::string name() const override { return "explicit"; }
  EnergyLedger ledger() const override { return sampler_.ledger_output; }

  IntegratorSnapshot snapshot() const override;
  void restore(const IntegratorSnapshot& s) override;

  double step_size() const { return dt_; }

 private:
  void evaluate(double t, const State& s, Forces& out);
  void step(double h);
  std::vector<Vec3> accelerations() const;  ///< F/m at state_

  MechanicalSystem& system_;
  State state_, trial_;
  Forces forces_, new_forces_;
  std::vector<Vec3> momentum_half_, velocity_half_;
  std::vector<InverseInertia> inverse_;  ///< of system_.inertia()
  double t_;
  StepSampler sampler_;  ///< the last step's start and the output sample
  double dt_;
  SolverStats stats_;
  EnergyLedger ledger_;
};

}  // namespace fiberdem
