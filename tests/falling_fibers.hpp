#pragma once
// A small bed with every kind of contact history a bed has, shared by the tests that compare
// whole runs (restart, linear-solver back-ends).
#include <string>

namespace fiberdem::test {

/// Three 5-element fibers thrown down into a cylinder onto a floor, crossing each other.
inline const std::string kFallingFibers = R"(
[run]
duration = 0.012
output_interval = 4e-4
gravity = [0.0, 0.0, -9.81]
[integrator]
rtol = 1e-6
[materials.fiber]
density = 1200.0
youngs_modulus = 1e7
bond_modulus = 1e8
poisson_ratio = 0.3
restitution = 0.5
friction = 0.3
bond_damping = 0.05
[materials.wall]
density = 7800.0
youngs_modulus = 1e8
poisson_ratio = 0.3
restitution = 0.5
friction = 0.3
[[fibers]]
material = "fiber"
radius = 5e-4
start = [-0.004, 0.0, 0.0012]
end = [0.004, 0.0, 0.0012]
elements = 5
velocity = [0.0, 0.0, -0.3]
[[fibers]]
material = "fiber"
radius = 5e-4
start = [0.0, -0.004, 0.0024]
end = [0.0, 0.004, 0.0026]
elements = 5
velocity = [0.0, 0.05, -0.3]
[[fibers]]
material = "fiber"
radius = 5e-4
start = [-0.003, -0.003, 0.0038]
end = [0.0035, 0.003, 0.0036]
elements = 5
velocity = [0.2, 0.0, -0.3]
[[planes]]
name = "floor"
point = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]
material = "wall"
[[cylinders]]
name = "container"
point = [0.0, 0.0, 0.0]
axis = [0.0, 0.0, 1.0]
radius = 0.0045
material = "wall"
)";

}  // namespace fiberdem::test
