#include "velocity_verlet.hpp"

#include "integrators/dense_output.hpp"
#include "integrators/one_step_loop.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace fiberdem {

VelocityVerletIntegrator::VelocityVerletIntegrator(MechanicalSystem& system, const State& initial,
                                                   double t0, const IntegratorSettings& settings)
    : system_(system), state_(initial), trial_(initial), t_(t0), sampler_(initial, t0) {
  const double critical = system.critical_steps().min();
  if (settings.dt && *settings.dt > critical)
    throw std::invalid_argument(fmt::format(
        "explicit integrator: integrator.dt = {:.9g} s is above the stable step {:.9g} s of the "
        "bonds (velocity Verlet with their damping); set integrator.dt <= {:.9g} s, or leave it "
        "unset for integrator.safety x the stable step",
        *settings.dt, critical, critical));
  dt_ = settings.dt ? *settings.dt : settings.safety * critical;
  // Without bonds, the contacts' own step limit (explicit_step_limit) sets every step.
  if (!std::isfinite(dt_) && system.has_explicit_forces())
    dt_ = std::numeric_limits<double>::infinity();
  else if (!(dt_ > 0.0) || !std::isfinite(dt_))
    throw std::invalid_argument(
        "explicit integrator: no step size: set integrator.dt (the system has no stiff mode to "
        "derive one from)");
  ExplicitStepPolicy policy = settings.step_policy;
  policy.ceiling = dt_;
  system.set_explicit_step_policy(policy);
  evaluate(t_, state_, forces_);
  momentum_half_.resize(state_.size());
  velocity_half_.resize(state_.size());
  inverse_ = inverse_inertia(system.inertia());
}

void VelocityVerletIntegrator::evaluate(double t, const State& s, Forces& out) {
  system_.implicit_forces(t, s, out);
  if (system_.has_explicit_forces()) system_.explicit_forces(t, s, out);
  ++stats_.rhs_evaluations;
  const auto& inertia = system_.inertia();
  for (std::size_t i = 0; i < s.size(); ++i) {
    constrain(inertia[i], out.force[i], out.torque[i]);
    if (!out.force[i].allFinite() || !out.torque[i].allFinite())
      throw IntegrationError(
          fmt::format("explicit: non-finite force on body {} at t = {:.9g} s", i, t), t,
          static_cast<int>(i));
  }
}

void VelocityVerletIntegrator::step(double h) {
  const auto& inertia = system_.inertia();
  const auto n = static_cast<std::ptrdiff_t>(state_.size());
  // Bodies are independent within each half of the step: parallel, and bit for bit the serial
  // result whatever the thread count.
#pragma omp parallel for schedule(static) if (n > 512)
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    const InverseInertia& inverse = inverse_[i];
    const Vec3 a = inverse.mass * forces_.force[i];
    const Vec3 v_half = state_.v[i] + 0.5 * h * a;
    trial_.x[i] = state_.x[i] + h * v_half;
    // predicted end-of-step velocities for the velocity-dependent forces
    trial_.v[i] = v_half + 0.5 * h * a;
    velocity_half_[i] = v_half;  // kept for the second kick
    if (!turns(inertia[i])) {
      trial_.q[i] = state_.q[i];
      trial_.w[i] = state_.w[i];
      continue;
    }
    const Vec3& moments = inertia[i].moments;
    const WorldInertia start(state_.q[i], moments, inverse);
    const Vec3 l_half = start.times(state_.w[i]) + 0.5 * h * forces_.torque[i];
    momentum_half_[i] = l_half;
    // The drift needs w at mid-step, I_w(q_mid)^-1 L_half: w from I_w(q_n) alone makes the
    // orientation first order for any body with unequal moments. One predictor step for q_mid
    // (a product of unit quaternions, unit to round-off: only its rotation is used).
    Vec3 w_half = start.solve(l_half);
    const Quat q_mid = turned(state_.q[i], 0.5 * h * w_half);
    w_half = WorldInertia(q_mid, moments, inverse).solve(l_half);
    trial_.q[i] = unit(turned(state_.q[i], h * w_half));
    trial_.w[i] =
        WorldInertia(trial_.q[i], moments, inverse).solve(l_half + 0.5 * h * forces_.torque[i]);
  }
  evaluate(t_ + h, trial_, new_forces_);
#pragma omp parallel for schedule(static) if (n > 512)
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    trial_.v[i] = velocity_half_[i] + 0.5 * h * inverse_[i].mass * new_forces_.force[i];
    if (!turns(inertia[i])) continue;
    // (I_w at q_{n+1} again: cheaper to form from the axis than to keep and read back)
    trial_.w[i] = WorldInertia(trial_.q[i], inertia[i].moments, inverse_[i])
                      .solve(momentum_half_[i] + 0.5 * h * new_forces_.torque[i]);
  }
  ledger_.add_step(h, LedgerPowers::of(forces_), LedgerPowers::of(new_forces_));
  std::swap(state_, trial_);
  std::swap(forces_, new_forces_);
  t_ += h;
  if (system_.has_explicit_forces()) system_.commit_explicit_step(t_, h, state_);
  ++stats_.steps;
  stats_.last_step = h;
  stats_.min_step = stats_.min_step > 0.0 ? std::min(stats_.min_step, h) : h;
  stats_.max_step = std::max(stats_.max_step, h);
}

std::vector<Vec3> VelocityVerletIntegrator::accelerations() const {
  const auto& inertia = system_.inertia();
  std::vector<Vec3> a(state_.size());
  for (std::size_t i = 0; i < state_.size(); ++i) a[i] = forces_.force[i] / inertia[i].mass;
  return a;
}

IntegratorSnapshot VelocityVerletIntegrator::snapshot() const {
  return {name(),   t_, state_, ledger_, sampler_.t_output, sampler_.output, sampler_.ledger_output,
          {forces_}};
}

void VelocityVerletIntegrator::restore(const IntegratorSnapshot& s) {
  check_snapshot(s, name(), state_.size(), 1);
  t_ = s.t;
  state_ = s.state;
  ledger_ = s.ledger;
  forces_ = s.forces[0];
  sampler_.t_output = s.output_t;
  sampler_.output = s.output_state;
  sampler_.ledger_output = s.output_ledger;
}

void VelocityVerletIntegrator::advance_to(double t_out) {
  if (!(t_out > sampler_.t_output)) return;
  advance_one_step_method(
      t_out, dt_, system_, state_, t_, ledger_, sampler_, stats_,
      [this] { return accelerations(); }, [this](double h) { step(h); });
}

}  // namespace fiberdem
