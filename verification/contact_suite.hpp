#pragma once
/// Internals shared by the contact benchmark families (hertz_benchmarks.cpp,
/// restitution_benchmark.cpp, oblique_impact_benchmark.cpp, sphere_chain_energy_benchmark.cpp,
/// methods_agree_benchmark.cpp): the materials, the Hertz reference, impact scenarios and how
/// one impact is run, measured and recorded.

#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "app/case_spec.hpp"
#include "app/model_builder.hpp"
#include "app/simulation.hpp"
#include "verification/benchmark.hpp"

namespace fiberdem::verification::contact_suite {

inline constexpr double kPi = std::numbers::pi;
inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
inline constexpr double kInf = std::numeric_limits<double>::infinity();

inline constexpr double kLead = 0.1;  ///< first touch after this many t_c
inline constexpr double kTail = 0.3;  ///< runs end this many t_c after the reference contact end

inline constexpr double kHertzTolerance = 0.01;  ///< peak force, max overlap, contact time
inline constexpr double kRestitutionTolerance = 0.01;

/// Implicit methods: relative tolerance, and absolute ones scaled to the impact. The defaults
/// (rtol 1e-4; atol from the fiber length scale, 1e-6 m and 1e-6 m/s without fibers) leave the
/// step at the contact cap, where BDF orders 1-2 damp: the elastic chain then loses 0.5 % of its
/// energy with CVODE and IDA. The velocity tolerance is the one that matters (measured: 1e-5 v
/// loses 3e-3, 1e-6 v 3e-4, 1e-7 v 7e-5 of the 8-sphere chain's energy, 1e-4 with 10).
inline constexpr double kImplicitRtol = 1e-6;
inline constexpr double kImplicitAtolPosition = 1e-4;  ///< of delta_max
inline constexpr double kImplicitAtolVelocity = 2e-8;  ///< of the impact speed

// ---------------------------------------------------------------------------------------------
// Materials and the Hertz reference (closed forms, independent of the contact code)
// ---------------------------------------------------------------------------------------------

struct Mat {
  std::string name;
  double density = 0.0, E = 0.0, nu = 0.3, e = 1.0, mu = 0.0;
};

/// A rigid wall: E = 1e20 Pa (case files must be finite; E* then differs from E/(1 - nu^2) of
/// the partner by 1e-9), e = 1 and a large mu, so that the mixing rule (e = min, mu = min) leaves
/// the partner's values.
inline const Mat kRigid{"rigid", 1.0, 1e20, 0.3, 1.0, 1e3};
/// Chung & Ooi 2011 test 2: aluminium alloy sphere.
inline const Mat kAlAlloy{"al_alloy", 2699.0, 70e9, 0.3, 1.0, 0.0};
/// The study's ball and plate steel (as cases/impact_demo.toml).
inline const Mat kSteel{"steel", 7800.0, 2e11, 0.3, 1.0, 0.0};
/// Chung & Ooi 2011 test 1: glass.
inline const Mat kGlass{"glass", 2800.0, 48e9, 0.2, 1.0, 0.0};
/// Chung & Ooi 2011 test 4: aluminium oxide, e = 0.98, mu = 0.092.
inline const Mat kAlumina{"alumina", 4000.0, 380e9, 0.23, 0.98, 0.092};
/// The study's resin fibers (as cases/impact_demo.toml).
inline const Mat kResin{"resin", 1200.0, 2.5e9, 0.3, 1.0, 0.0};

/// The case-file material of m.
MaterialSpec material_spec(const Mat& m);

/// Effective modulus E* of the pair, Pa.
double e_star(const Mat& a, const Mat& b);

/// kg.
double sphere_mass(const Mat& m, double R);

/// A capsule: cylinder of length l plus two half spheres (the fiber builder's one-element mass),
/// kg.
double capsule_mass(const Mat& m, double r, double l);

/// Undamped Hertz impact at normal relative speed v (Johnson 1985, ch. 11).
struct Hertz {
  double E_star = 0.0, R_star = 0.0, m_star = 0.0, v = 0.0;
  double k() const { return 4.0 / 3.0 * E_star * std::sqrt(R_star); }
  double delta_max() const {
    return std::pow(15.0 * m_star * v * v / (16.0 * E_star * std::sqrt(R_star)), 0.4);
  }
  double force_max() const { return k() * std::pow(delta_max(), 1.5); }
  double duration() const { return 2.9432752 * delta_max() / v; }
  /// The closed form 2.8682657 (m*^2 / (R* E*^2 v))^(1/5) (must equal duration()).
  double duration_closed_form() const {
    return 2.8682657 * std::pow(m_star * m_star / (R_star * E_star * E_star * v), 0.2);
  }
};

// ---------------------------------------------------------------------------------------------
// Running one impact
// ---------------------------------------------------------------------------------------------

/// Overlap (m) and normal contact force (N, > 0 pressing) of the pair under test at a state.
using Probe = std::function<std::pair<double, double>(const BuiltModel&, const State&, double)>;

/// One impact case: the spec (method and sampling are set per run), its reference, how to
/// probe it, and what to measure the rebound on.
struct Scenario {
  std::string label;
  CaseSpec spec;
  Hertz ref;
  double E_moving = 0.0;  ///< shown as the report's E_b
  Probe probe;
  int body = 0;                 ///< the moving body
  int other = -1;               ///< its partner body (-1: a fixed wall)
  Vec3 normal = Vec3::UnitZ();  ///< from the partner to the moving body
};

struct Trace {
  std::vector<double> t, overlap, force;
};

struct ImpactRun {
  SimulationResult result;
  Trace trace;
  double mass_check = kNaN;  ///< mass of the moving body in the built model, kg
};

/// Sets the method and, for the implicit ones, tolerances scaled to the impact.
void set_method(CaseSpec& spec, const std::string& method, const Hertz& ref);

/// sampled: output every t_c/50 with the probe; otherwise a single output at the end (the
/// integrator then takes its default steps, undisturbed by output times).
ImpactRun run_scenario(const Scenario& sc, const std::string& method, bool sampled,
                       double duration);

/// The run's duration, s: kLead t_c to the touch, the reference contact time, then kTail t_c.
double default_duration(const Scenario& sc);

/// Maximum of y over the samples, refined by a parabola through its neighbours.
double refined_max(const std::vector<double>& y);

/// Normal relative velocity of the moving body (minus its partner's) along the normal.
double normal_velocity(const Scenario& sc, const State& s);

RunKey key_of(const std::string& benchmark, const Scenario& sc, const std::string& method,
              int n = 1);

/// Records the run (and a failed check if it failed) and prints one progress line.
void finish(Runner& runner, const RunKey& key, const SimulationResult& r, double t_c,
            std::vector<Check> checks);

// ---------------------------------------------------------------------------------------------
// Scenarios
// ---------------------------------------------------------------------------------------------

/// No bodies, no gravity.
CaseSpec empty_spec();

/// A sphere falling along -z onto the fixed plane z = 0, first touch after kLead t_c.
Scenario sphere_plane(const std::string& label, const Mat& ball, const Mat& wall, double R,
                      double v);

/// The study's steel ball (R 2 cm, 0.4 m/s) on a fixed steel plane, with the ball's restitution.
Scenario steel_ball_plane(double e = 1.0);

// Sphero-cylinder elements: the study's resin fiber, d = 2 mm, one element with a 10 mm cylinder.
inline constexpr double kFiberRadius = 1e-3;
inline constexpr double kElementLength = 1e-2;
inline constexpr double kDropSpeed = 0.4;

/// A one-element fiber of kFiberRadius from start to end, moving at v.
FiberSpec one_element(const Mat& m, const Vec3& start, const Vec3& end, const Vec3& v);

/// The end points of the element's axis.
std::pair<Vec3, Vec3> element_ends(const State& s, std::size_t body);

/// An element dropped flat (axis along x) or end-on (axis along z) onto a fixed steel plane.
Scenario element_drop(bool end_on);

// Chung & Ooi test 4: alumina sphere on a rigid plane, 3.9 m/s at incidence angles 5..85 deg.
inline constexpr double kObliqueRadius = 2.55e-3;
inline constexpr double kObliqueSpeed = 3.9;

/// The test-4 sphere at incidence angle_deg from the normal.
Scenario oblique_scenario(double angle_deg);

// The benchmarks (notes in each).
void sphere_plane_hertz(const Grid& grid, Runner& runner);   // hertz_benchmarks.cpp
void sphere_sphere_hertz(const Grid& grid, Runner& runner);  // hertz_benchmarks.cpp
void spherocylinder_drop(const Grid& grid, Runner& runner);  // hertz_benchmarks.cpp
void restitution(const Grid& grid, Runner& runner);
void oblique_impact(const Grid& grid, Runner& runner);
void sphere_chain_energy(const Grid& grid, Runner& runner);
void methods_agree(const Grid& grid, Runner& runner);

}  // namespace fiberdem::verification::contact_suite
