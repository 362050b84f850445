#pragma once
/// Plain data read from a TOML case file (README, Case files), SI units throughout.
/// The parser (case_file.hpp) fills and validates it; build_system() turns it into a model.

#include <array>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace fiberdem {

using Vector3 = std::array<double, 3>;

struct RunSpec {
  double duration = 0.0;         ///< s, > 0
  double output_interval = 0.0;  ///< s, > 0 (default: duration / 100)
  long long seed = 0;
  Vector3 gravity{0.0, 0.0, 0.0};  ///< m/s^2
  double global_damping = 0.0;     ///< 1/s, mass-proportional background damping (>= 0)
  /// The run stops as failed when energy.balance > energy_tolerance * energy scale
  /// (app/simulation.hpp), > 0.
  double energy_tolerance = 0.5;
  /// Wall seconds between periodic checkpoints (app/checkpoint.hpp), >= 0; 0: at every output
  /// sample (for tests: it writes the whole time series each time).
  double checkpoint_interval = 600.0;
  /// The run stops as failed when a contact's overlap exceeds this fraction of its curvature
  /// radius R* at an output sample (interpenetration: app/simulation.hpp), > 0.
  double max_overlap = 1.0;
};

/// Absolute tolerances; unset ones are derived from the system's length and rate scales.
struct AbsoluteTolerances {
  std::optional<double> position;          ///< m
  std::optional<double> orientation;       ///< rad
  std::optional<double> velocity;          ///< m/s
  std::optional<double> angular_velocity;  ///< rad/s
};

struct IntegratorSpec {
  std::string method = "imex";  ///< a name of integrators/integrator_registry.hpp
  std::string linear_solver = "klu";
  std::string petsc_options;  ///< [integrator.petsc] options: PETSc's, for linear_solver = "petsc"
  double rtol = 1e-4;
  AbsoluteTolerances atol;   ///< `atol = x` sets position; `atol = {position = ...}` each
  std::optional<double> dt;  ///< explicit step, s (default: safety * critical step)
  double safety = 0.8;       ///< fraction of the critical step for the default explicit dt
  /// imex: "auto" (bonds explicit in steps within safety x their stable step) or "always"
  std::string implicit_bonds = "auto";
  std::optional<double> max_step;  ///< s
  std::optional<int> order;
  double contact_fraction = 0.02;  ///< contact step <= this * Hertz contact time     ///< BDF max
                                   ///< order (cvode/ida, default 2); ARK order (default 3)
};

struct MaterialSpec {
  std::string name;
  double density = 0.0;         ///< kg/m^3
  double youngs_modulus = 0.0;  ///< Pa (contact)
  double poisson_ratio = 0.3;
  double restitution = 0.5;
  double friction = 0.5;
  std::optional<double> bond_modulus;  ///< E_b, Pa (default youngs_modulus)
  double bond_damping = 0.0;           ///< beta, fraction of critical
};

enum class Clamp { none, start, end };

struct FiberSpec {
  std::string material;
  double radius = 0.0;
  Vector3 start{}, end{};
  int elements = 0;
  Clamp clamp = Clamp::none;
  Vector3 velocity{0.0, 0.0, 0.0};
  int line = 0;  ///< line of the [[fibers]] table in the case file, for error messages
};

struct SphereSpec {
  std::string material;
  double radius = 0.0;
  Vector3 position{}, velocity{0.0, 0.0, 0.0}, angular_velocity{0.0, 0.0, 0.0};
  bool fixed = false;
  int line = 0;
};

struct PlaneSpec {
  std::string name;
  Vector3 point{}, normal{};
  std::string material;
  std::optional<double> mass;  ///< absent: fixed
  int line = 0;
};

struct CylinderSpec {
  std::string name;
  Vector3 point{}, axis{};
  double radius = 0.0;
  std::string material;
  int line = 0;
};

enum class LoadPoint { start, end };

struct LoadSpec {
  int fiber = 0;
  LoadPoint at = LoadPoint::end;
  Vector3 force{0.0, 0.0, 0.0};   ///< N, fixed direction in space
  Vector3 moment{0.0, 0.0, 0.0};  ///< N m, fixed direction in space
  double ramp = 0.0;              ///< s; linear ramp from zero
  int line = 0;
};

/// Input of `fiberdem pack` (app/packing.hpp): straight fibers placed at random in a cylindrical
/// container on a floor (the receiver load cell), settled under gravity, then the source plate
/// laid on top and settled with them.
struct PackingSpec {
  double container_radius = 0.0;  ///< m
  double height = 0.0;            ///< m, top of the region the fibers are inserted into
  double aspect_ratio = 0.0;      ///< overall fiber length (caps included) / fiber_diameter
  double fiber_diameter = 0.0;    ///< m
  int count = 0;                  ///< number of fibers
  int elements_per_fiber = 0;
  std::string material;                      ///< of the fibers
  std::optional<std::string> wall_material;  ///< floor, container and plate (default: material)
  double plate_mass = 0.0;                   ///< kg, the source load cell; 0: no plate
  double max_overlap = 0.0;                  ///< fiber radii, tolerated at insertion
  double settle_damping = 0.0;               ///< 1/s, background damping while settling
  double max_time = 2.0;                     ///< s simulated, per settling stage
  double check_interval = 1e-3;              ///< s simulated between rest checks
  double rest_kinetic_fraction = 1e-4;       ///< rest: kinetic energy < this * M g d_f
  double rest_force_tolerance = 0.01;        ///< rest: |net vertical force| < this * weight
  /// integrator.contact_fraction while settling (default: the integrator's): the collisions of
  /// settling need not be resolved as finely as the impact's
  std::optional<double> contact_fraction;
  int line = 0;
};

/// Start a run from a packing file written by `fiberdem pack` (the fibers, their state, the
/// source plate and the contact history).
struct BedSpec {
  /// path; a relative one is resolved against the case file's folder (against the working
  /// directory when it comes from --set)
  std::string file;
  int line = 0;
};

/// The impact experiment on a packed bed: a ball dropped on the source plate.
struct ImpactSpec {
  double ball_diameter = 0.04;  ///< m
  double ball_speed = 0.4;      ///< m/s, downward, at the start
  double ball_gap = 1e-4;       ///< m, ball to plate at the start (the record starts before impact)
  std::string ball_material;
  int layers = 20;  ///< horizontal layers between the plates (layers.csv)
  int line = 0;
};

struct OutputSpec {
  std::string dir = "out";
  bool vtk = false;
};

struct CaseSpec {
  std::string source;  ///< file the case came from (for messages)
  RunSpec run;
  IntegratorSpec integrator;
  std::map<std::string, MaterialSpec> materials;
  std::vector<FiberSpec> fibers;
  std::vector<SphereSpec> spheres;
  std::vector<PlaneSpec> planes;
  std::vector<CylinderSpec> cylinders;
  std::vector<LoadSpec> loads;
  std::optional<PackingSpec> packing;
  std::optional<BedSpec> bed;
  std::optional<ImpactSpec> impact;
  OutputSpec output;
};

}  // namespace fiberdem
