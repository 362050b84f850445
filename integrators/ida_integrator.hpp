#pragma once
/// IDA in residual form F(t, y, y') = y' - f(t, y) = 0, BDF (max order 2 by default), KLU, and
/// the Jacobian dF/dy + c_j dF/dy' = c_j I - df/dy from the same colour-compressed df/dy.
/// Orientations are rotation-vector unknowns (rigid_body_ode.hpp): nothing to project.
/// IDA pays off only once bonds become algebraic constraints; it is here for the comparison.

#include <memory>

#include "integrators/integrator.hpp"

namespace fiberdem {

std::unique_ptr<Integrator> make_ida_integrator(MechanicalSystem& system, const State& initial,
                                                double t0, const IntegratorSettings& settings);

}  // namespace fiberdem
