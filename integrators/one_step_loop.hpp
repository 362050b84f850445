#pragma once
/// The output loop shared by the one-step methods with their own dense output (explicit,
/// imex): step until the last step reaches t_out, each step at most `cap` and the contacts'
/// stable step, then sample t_out inside the last step (dense_output.hpp). Outputs never
/// shorten a step.

#include <cmath>

#include "integrators/dense_output.hpp"
#include "integrators/integrator.hpp"

namespace fiberdem {

/// state and t are the method's own, advanced by step(h_max), which takes one step of at most
/// h_max; t is set to t_out exactly when a step lands within round-off of it. accelerations()
/// gives F/m at the current state.
template <class Accelerations, class Step>
void advance_one_step_method(double t_out, double cap, MechanicalSystem& system, const State& state,
                             double& t, const EnergyLedger& ledger, StepSampler& sampler,
                             SolverStats& stats, const Accelerations& accelerations,
                             const Step& step) {
  while (t < t_out) {
    double h = cap;
    if (system.has_explicit_forces()) {
      const double limit = system.explicit_step_limit(state);
      if (limit < h) {
        h = limit;
        ++stats.stability_limited_steps;
      }
    }
    if (!std::isfinite(h)) h = t_out - t;  // nothing to resolve before the output
    // Within round-off of the output: landed (a whole extra step would only add round-off).
    if (t_out - t <= 1e-9 * h) {
      t = t_out;
      sampler.start_step(state, t, ledger, accelerations());
      break;
    }
    // Only a step that may reach t_out is sampled inside, so only its start is kept (one that
    // ends short, as imex's halved steps do, leaves the next step to keep its own).
    if (t + h >= t_out) sampler.start_step(state, t, ledger, accelerations());
    step(h);
  }
  sampler.sample(state, t, accelerations(), ledger, t_out);
}

}  // namespace fiberdem
