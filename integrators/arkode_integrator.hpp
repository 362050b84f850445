#pragma once
/// ARKStep additive Runge-Kutta. The implicit part holds the bonds, loads, gravity, damping
/// and the kinematics (x' = v, theta' = J_l^-1 w), solved by Newton with KLU and the analytic
/// Jacobian. The explicit part holds the contact accelerations when the system has contacts
/// (IMEX, with ARKStepSetStabilityFn capping the step at the explicit contact limit); without
/// contacts it is a pure DIRK. Default order 3: ARK3(2)4L[2]SA, whose DIRK is an L-stable
/// ESDIRK (damps unresolved stiff bond modes without the BDF3-5 instability).
/// Orientations are rotation-vector unknowns (rigid_body_ode.hpp): nothing to project.

#include <memory>

#include "integrators/integrator.hpp"

namespace fiberdem {

std::unique_ptr<Integrator> make_arkode_integrator(MechanicalSystem& system, const State& initial,
                                                   double t0, const IntegratorSettings& settings);

}  // namespace fiberdem
