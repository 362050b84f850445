#pragma once
/// imex: implicit bonds, explicit contacts, one contact evaluation per step (the default).
///
/// The implicit-explicit Newmark scheme of Hughes and Liu (1978, "Implicit-explicit finite
/// elements in transient analysis", J. Appl. Mech. 45), gamma = 1/2, on rigid bodies:
/// - implicit part (bonds, loads, gravity, background damping): average acceleration
///   (beta = 1/4), unconditionally stable, second order, no numerical damping of resolved
///   modes (unresolved stiff modes keep their amplitude instead of being damped by the scheme);
/// - explicit part (contacts): beta = 0, which is velocity Verlet: stable for h < 2/omega of the
///   contacts, second order, one contact evaluation per step. The step is capped by
///   MechanicalSystem::explicit_step_limit(), so the bond modulus does not enter the step.
///
/// One step of size h from (x, q, v, L = I_w w) with forces F_n = F^c_n + F^b_n (contact and
/// bond parts, and torques alike):
///   x_{n+1} = x_n + h v_n + h^2/2 F^c_n/m + h^2/4 (F^b_n + F^b_{n+1})/m
///   q_{n+1} = exp(h w_n + h^2/2 a^c_n + h^2/4 (a^b_n + a^b_{n+1})) q_n,
///             a = I_w^-1 T (a^c_n also holds the gyroscopic -I_w^-1 (w x L))
///   p_{n+1} = p_n + h/2 (F_n + F_{n+1}),   L_{n+1} = L_n + h/2 (T_n + T_{n+1})
/// The implicit unknowns are the corrections u = (dx, dtheta) = h^2/4 (F^b_{n+1}/m, a^b_{n+1})
/// per body; F^b_{n+1} is evaluated at x_{n+1}, q_{n+1} and at the velocities those corrections
/// imply (v_{n+1} = ... + 2 dx/h), with the contact force at n+1 predicted by the one at n. The
/// residual m dx - h^2/4 F^b(u) = 0 (and I_w dtheta - h^2/4 T^b(u) = 0) is solved by modified
/// Newton with S = M + h/2 C + h^2/4 K (BondNewtonMatrix): K and C are lagged (recomputed only
/// when Newton converges slowly, fiber by fiber where the fibers iterate on their own), and
/// contact-limited steps come from a ladder of step sizes whose recent factorisations of S are
/// kept (imex_newmark.cpp). Then contacts are evaluated once at the new state and close the
/// velocity update, as in velocity Verlet. Without bonds the scheme is velocity Verlet exactly.
///
/// Where the step is short enough for the bonds to be stable explicitly (at most
/// integrator.safety x MechanicalSystem::critical_steps().min(), the step `explicit` takes; with
/// integrator.implicit_bonds = auto, the default), the bonds join the explicit part: beta = 0
/// for every force, which is velocity Verlet, with the bond forces at n+1 evaluated once at the
/// new state and the predicted velocities (no Newton iteration, no matrix). Soft fibers in a
/// colliding bed, whose step the contacts limit far below the bonds' stable step, then cost what
/// `explicit` costs; stiff fibers take the implicit step. Each step chooses for itself; both
/// kinds are second order and share the state (x, q, v, L) and the forces at n.
///
/// Step: min(integrator.max_step or integrator.dt, explicit_step_limit()); without contacts the
/// default cap is 100 explicit bond steps. A step whose Newton iteration does not converge is
/// retried from the predictor after a fresh linearisation (of the fibers that did not converge
/// alone, where fibers iterate on their own; else of everything) and, failing again, halved and
/// retried, up to 6 times, before the run fails.
/// Outputs come by interpolation (dense_output.hpp) and never shorten a step.
///
/// Why this split (measured on bench/colliding_bed, docs in README "Methods"): ARKStep IMEX
/// evaluates the contacts at every stage (3-4 per step where Verlet needs 1) and needs
/// ARKStepReset after any change of the state between steps, which forces a new Jacobian
/// (SUNDIALS 6.4 arkInit RESET_INIT sets initsetup); CVodeReInit likewise restarts BDF at order
/// 1 with a new Jacobian; MRIStep is fixed-step at the slow level. cvode, ida and arkode stay as
/// methods with contacts in their right-hand side.

#include <memory>

#include "integrators/integrator.hpp"

namespace fiberdem {

std::unique_ptr<Integrator> make_imex_integrator(MechanicalSystem& system, const State& initial,
                                                 double t0, const IntegratorSettings& settings);

}  // namespace fiberdem
