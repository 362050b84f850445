#include "velocity_verlet.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace fiberdem {

VelocityVerletIntegrator::VelocityVerletIntegrator(MechanicalSystem& system, const State& initial,
                                                   double t0, const IntegratorSettings& settings)
    : system_(system), state_(initial), trial_(initial), t_(t0) {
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
  evaluate(t_, state_, forces_);
  momentum_half_.resize(state_.size());
  velocity_half_.resize(state_.size());
}

void VelocityVerletIntegrator::evaluate(double t, const State& s, Forces& out) {
  system_.implicit_forces(t, s, out);
  if (system_.has_explicit_forces()) system_.explicit_forces(t, s, out);
  ++stats_.rhs_evaluations;
  const auto& inertia = system_.inertia();
  for (std::size_t i = 0; i < s.size(); ++i) constrain(inertia[i], out.force[i], out.torque[i]);
  for (std::size_t i = 0; i < s.size(); ++i)
    if (!out.force[i].allFinite() || !out.torque[i].allFinite())
      throw IntegrationError(
          fmt::format("explicit: non-finite force on body {} at t = {:.9g} s", i, t), t);
}

void VelocityVerletIntegrator::step(double h) {
  const auto& inertia = system_.inertia();
  const std::size_t n = state_.size();
  for (std::size_t i = 0; i < n; ++i) {
    const double m = inertia[i].mass;
    const Vec3 v_half = state_.v[i] + 0.5 * h * forces_.force[i] / m;
    const Mat3 iw = world_inertia(state_.q[i], inertia[i].moments);
    momentum_half_[i] = iw * state_.w[i] + 0.5 * h * forces_.torque[i];
    // The drift needs w at mid-step, I_w(q_mid)^-1 L_half: w from I_w(q_n) alone makes the
    // orientation first order for any body with unequal moments. One predictor step for q_mid.
    Vec3 w_half = iw.ldlt().solve(momentum_half_[i]);
    const Quat q_mid = (quat_exp(0.5 * h * w_half) * state_.q[i]).normalized();
    w_half = world_inertia(q_mid, inertia[i].moments).ldlt().solve(momentum_half_[i]);
    trial_.x[i] = state_.x[i] + h * v_half;
    trial_.q[i] = (quat_exp(h * w_half) * state_.q[i]).normalized();
    // predicted end-of-step velocities for the velocity-dependent forces
    trial_.v[i] = v_half + 0.5 * h * forces_.force[i] / m;
    const Mat3 iw_new = world_inertia(trial_.q[i], inertia[i].moments);
    trial_.w[i] = iw_new.ldlt().solve(momentum_half_[i] + 0.5 * h * forces_.torque[i]);
    velocity_half_[i] = v_half;  // kept for the second kick
  }
  evaluate(t_ + h, trial_, new_forces_);
  for (std::size_t i = 0; i < n; ++i) {
    trial_.v[i] = velocity_half_[i] + 0.5 * h * new_forces_.force[i] / inertia[i].mass;
    const Mat3 iw_new = world_inertia(trial_.q[i], inertia[i].moments);
    trial_.w[i] = iw_new.ldlt().solve(momentum_half_[i] + 0.5 * h * new_forces_.torque[i]);
  }
  dissipated_ += 0.5 * h * (forces_.dissipation_power + new_forces_.dissipation_power);
  external_work_ += 0.5 * h * (forces_.external_power + new_forces_.external_power);
  std::swap(state_, trial_);
  std::swap(forces_, new_forces_);
  t_ += h;
  if (system_.has_explicit_forces()) system_.commit_explicit_step(t_, h, state_);
  ++stats_.steps;
  stats_.last_step = h;
  stats_.min_step = stats_.min_step > 0.0 ? std::min(stats_.min_step, h) : h;
  stats_.max_step = std::max(stats_.max_step, h);
}

void VelocityVerletIntegrator::advance_to(double t_out) {
  while (t_ < t_out) {
    double h = dt_;
    if (system_.has_explicit_forces()) {
      const double limit = system_.explicit_step_limit(state_);
      if (limit < h) {
        h = limit;
        ++stats_.stability_limited_steps;
      }
    }
    const double remaining = t_out - t_;
    const double steps = std::isfinite(h) ? std::ceil(remaining / h * (1.0 - 1e-12)) : 1.0;
    h = remaining / std::max(steps, 1.0);
    step(h);
    if (steps <= 1.0) t_ = t_out;  // land exactly, despite round-off
  }
}

}  // namespace fiberdem
