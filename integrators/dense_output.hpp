#pragma once
/// Dense output between two accepted steps of a one-step method that keeps no interpolant of
/// its own (explicit, imex): positions by the cubic Hermite polynomial through (x_a, v_a) and
/// (x_b, v_b), velocities by its derivative, orientations along the constant-rate rotation from
/// q_a to q_b (slerp), angular velocities linearly. Third order in the positions, second in the
/// rest: below the schemes' own second order, so an output sample costs no accuracy and no step.

#include <vector>

#include "model/state.hpp"

namespace fiberdem {

/// The state at t in [t_a, t_b] between states a (at t_a) and b (at t_b).
void interpolate_state(const State& a, const State& b, double t_a, double t_b, double t,
                       State& out);

/// Same, with the linear accelerations at both ends (m/s^2): positions by the quintic Hermite
/// through (x, v, a) at both ends, velocities by the cubic through (v, a): fifth and fourth
/// order, so that energies sampled inside a contact step stay at the scheme's own accuracy.
void interpolate_state(const State& a, const State& b, const std::vector<Vec3>& acceleration_a,
                       const std::vector<Vec3>& acceleration_b, double t_a, double t_b, double t,
                       State& out);

/// Energy ledger (J) at fraction s of a step of length h (s) that the trapezoidal rule
/// integrated from e0 with powers p0 -> p1 (W): the integral of the linear power, so that s = 1
/// gives the step's own trapezoid.
inline double ledger_at(double e0, double p0, double p1, double h, double s) {
  return e0 + h * s * (p0 + 0.5 * s * (p1 - p0));
}

}  // namespace fiberdem
