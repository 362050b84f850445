#include <fmt/format.h>
#include <fmt/ranges.h>
#include <algorithm>
#include <cmath>

#include "integrators/arkode_integrator.hpp"
#include "integrators/cvode_integrator.hpp"
#include "integrators/ida_integrator.hpp"
#include "integrators/imex_newmark.hpp"
#include "integrators/integrator.hpp"
#include "integrators/integrator_registry.hpp"
#include "integrators/velocity_verlet.hpp"

namespace fiberdem {

Tolerances resolve_tolerances(const IntegratorSettings& s, const MechanicalSystem& sys) {
  Tolerances t;
  t.position = s.atol_position.value_or(1e-6 * sys.length_scale());
  // Rotations in rad. The defaults are those of the quaternion-component unknowns the SUNDIALS
  // methods had before (1e-6 per component, the half-angle: 2e-6 rad; angular velocity 1e-6 x
  // rate), so that runs repeat.
  t.orientation = s.atol_orientation.value_or(2e-6);
  t.velocity = s.atol_velocity.value_or(t.position * sys.rate_scale());
  t.angular_velocity = s.atol_angular_velocity.value_or(0.5 * t.orientation * sys.rate_scale());
  return t;
}

SolverStats combine_stats(const SolverStats& earlier, const SolverStats& later) {
  SolverStats s = later;
  s.steps += earlier.steps;
  s.failed_steps += earlier.failed_steps;
  s.rhs_evaluations += earlier.rhs_evaluations;
  s.jacobian_evaluations += earlier.jacobian_evaluations;
  s.newton_iterations += earlier.newton_iterations;
  s.newton_failures += earlier.newton_failures;
  s.linear_setups += earlier.linear_setups;
  s.linear_iterations += earlier.linear_iterations;
  s.linear_failures += earlier.linear_failures;
  s.explicit_substeps += earlier.explicit_substeps;
  s.explicit_bond_steps += earlier.explicit_bond_steps;
  s.newton_run_iterations += earlier.newton_run_iterations;
  s.stability_limited_steps += earlier.stability_limited_steps;
  s.orientation_rebases += earlier.orientation_rebases;
  s.run_linearisations += earlier.run_linearisations;
  if (earlier.min_step > 0.0)
    s.min_step =
        later.min_step > 0.0 ? std::min(earlier.min_step, later.min_step) : earlier.min_step;
  s.max_step = std::max(earlier.max_step, later.max_step);
  if (later.steps == 0) s.last_step = earlier.last_step, s.current_order = earlier.current_order;
  return s;
}

/// A snapshot's method-specific parts must fit the integrator that restores them.
void check_snapshot(const IntegratorSnapshot& s, const std::string& method, std::size_t bodies,
                    std::size_t forces) {
  const auto fits = [&](const State& st) { return st.size() == bodies; };
  if (s.method != method)
    throw std::invalid_argument(
        fmt::format("checkpoint of method {} cannot continue as {}", s.method, method));
  if (!fits(s.state) || !fits(s.output_state) || s.forces.size() != forces)
    throw std::invalid_argument(
        fmt::format("{} checkpoint: {} bodies and {} force sets, expected {} and {}", method,
                    s.state.size(), s.forces.size(), bodies, forces));
  for (const Forces& f : s.forces)
    if (f.force.size() != bodies || f.torque.size() != bodies)
      throw std::invalid_argument(
          fmt::format("{} checkpoint: a force set of the wrong size", method));
}

const std::vector<IntegratorMethod>& integrator_methods() {
  static const std::vector<IntegratorMethod> methods{
      {"imex",
       "implicit-explicit Newmark: bonds implicit (average acceleration), contacts explicit "
       "(velocity Verlet), one contact evaluation per step",
       true, make_imex_integrator},
      {"explicit", "velocity Verlet on bonds and contacts, step from the stiffest mode", false,
       [](MechanicalSystem& system, const State& initial, double t0,
          const IntegratorSettings& settings) -> std::unique_ptr<Integrator> {
         return std::make_unique<VelocityVerletIntegrator>(system, initial, t0, settings);
       }},
      {"cvode", "CVODE BDF (max order 2), contacts in the right-hand side under a step cap", true,
       make_cvode_integrator},
      {"ida", "IDA BDF in residual form (max order 2), contacts as in cvode", true,
       make_ida_integrator},
      {"arkode", "ARKStep IMEX: contacts explicit (ERK), bonds implicit (DIRK), order 3", true,
       make_arkode_integrator},
  };
  return methods;
}

const IntegratorMethod* find_integrator_method(std::string_view name) {
  for (const IntegratorMethod& m : integrator_methods())
    if (m.name == name) return &m;
  return nullptr;
}

std::vector<std::string> integrator_method_names() {
  std::vector<std::string> names;
  for (const IntegratorMethod& m : integrator_methods()) names.emplace_back(m.name);
  return names;
}

std::unique_ptr<Integrator> make_integrator(const IntegratorSettings& settings,
                                            MechanicalSystem& system, const State& initial,
                                            double t0) {
  if (const IntegratorMethod* m = find_integrator_method(settings.method)) {
    if (settings.ranks && settings.ranks->size() > 1 && settings.method != "imex")
      throw std::invalid_argument(fmt::format(
          "integrator.method = \"{}\" runs on one MPI rank; a run over {} ranks shares out the "
          "bond solve of imex (the method for beds): set integrator.method = \"imex\", or start "
          "the run without mpirun",
          settings.method, settings.ranks->size()));
    // The step policy is the integrator's: the system's limits take it before the first step.
    system.set_explicit_step_policy(settings.step_policy);
    return m->make(system, initial, t0, settings);
  }
  throw std::invalid_argument(fmt::format("unknown integrator method \"{}\" (expected {})",
                                          settings.method,
                                          fmt::join(integrator_method_names(), ", ")));
}

}  // namespace fiberdem
