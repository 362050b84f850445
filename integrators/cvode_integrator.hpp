#pragma once
/// CVODE BDF with KLU and the colour-compressed sparse Jacobian.
///
/// Max BDF order 2 by default: orders 3-5 are not A-stable, and an undamped fiber has bond modes
/// in the band next to the imaginary axis that they miss at any step (measured on a stiff chain:
/// order 5 took 10x the steps of order 2; orders 3 and 4 crawled or let the energy grow).
/// Orientations are rotation-vector unknowns (rigid_body_ode.hpp), so there is no unit-norm
/// constraint to project onto (an earlier version projected quaternions with CVodeSetProjFn).

#include <memory>

#include "integrators/integrator.hpp"

namespace fiberdem {

std::unique_ptr<Integrator> make_cvode_integrator(MechanicalSystem& system, const State& initial,
                                                  double t0, const IntegratorSettings& settings);

}  // namespace fiberdem
