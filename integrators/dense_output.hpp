#pragma once
/// Dense output between two accepted steps of a one-step method that keeps no interpolant of
/// its own (explicit, imex): positions by the cubic Hermite polynomial through (x_a, v_a) and
/// (x_b, v_b), velocities by its derivative, orientations along the constant-rate rotation from
/// q_a to q_b (slerp), angular velocities linearly. Third order in the positions, second in the
/// rest: below the schemes' own second order, so an output sample costs no accuracy and no step.

#include <utility>
#include <vector>

#include "integrators/energy_ledger.hpp"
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

/// What a one-step integrator without an interpolant of its own (explicit, imex) keeps for its
/// output samples: the start of the last step, and the sample at the last output time.
struct StepSampler {
  State previous, output;
  std::vector<Vec3> acceleration_previous;  ///< m/s^2, at `previous`
  double t_previous = 0.0, t_output = 0.0;
  EnergyLedger ledger_previous, ledger_output;  ///< at t_previous and t_output

  StepSampler(const State& initial, double t0)
      : previous(initial), output(initial), t_previous(t0), t_output(t0) {}
  /// Called before each step from state s at time t with its ledger and accelerations.
  void start_step(const State& s, double t, const EnergyLedger& ledger,
                  std::vector<Vec3> acceleration) {
    previous = s, t_previous = t;
    ledger_previous = ledger;
    acceleration_previous = std::move(acceleration);
  }
  /// The sample at t_out in [t_previous, t]: s, its accelerations and ledger are at t (the end
  /// of the last step); the ledger in between is interpolated linearly.
  void sample(const State& s, double t, const std::vector<Vec3>& acceleration,
              const EnergyLedger& ledger, double t_out);
};

}  // namespace fiberdem
