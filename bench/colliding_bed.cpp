#include "colliding_bed.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <exception>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <numbers>
#include <random>

#include "app/model_builder.hpp"
#include "app/run_output.hpp"
#include "app/simulation.hpp"
#include "bench/contact_scaling.hpp"

namespace fiberdem {

namespace {

constexpr int fibers = 300;
constexpr int elements = 7;
constexpr double radius = 0.5e-3;           // m
constexpr double element_length = 1.01e-3;  // m, cylinder part of an element
constexpr double density = 1200.0;          // kg/m^3
constexpr double container_radius = 12e-3;  // m
constexpr double height = 60e-3;            // m, highest cap
constexpr double drop_speed = 1.0;          // m/s, downwards
constexpr double gravity = 9.81;            // m/s^2
constexpr double contact_modulus = 1e7;     // Pa
constexpr double poisson = 0.3;
constexpr double restitution = 0.5;
constexpr double friction = 0.3;
const char* const material = "fiber";

double cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double load_average() {
  double load = -1.0;
  if (std::FILE* f = std::fopen("/proc/loadavg", "r")) {
    if (std::fscanf(f, "%lf", &load) != 1) load = -1.0;
    std::fclose(f);
  }
  return load;
}

/// energy.balance / energy scale at the last sample, the scale as in app/simulation.hpp
/// (max over the samples of max(kinetic + bond + contact, dissipated, |external work|)).
double relative_balance(const SimulationResult& r) {
  const std::size_t k = r.column("energy.kinetic"), b = r.column("energy.bond"),
                    c = r.column("energy.contact"), d = r.column("energy.dissipated"),
                    w = r.column("energy.external_work"), bal = r.column("energy.balance");
  double scale = 1e-30;
  for (const std::vector<double>& row : r.rows)
    scale = std::max({scale, row[k] + row[b] + row[c], row[d], std::abs(row[w])});
  return r.rows.back()[bal] / scale;
}

const CollidingBedRow* find_row(const std::vector<CollidingBedRow>& rows, const std::string& m,
                                double eb) {
  for (const CollidingBedRow& r : rows)
    if (r.method == m && r.bond_modulus == eb) return &r;
  return nullptr;
}

void print_row(const CollidingBedRow& r) {
  const SolverStats& s = r.stats;
  fmt::print(
      "  {:<9} {:>7.0e} {:>8.3f} {:>9.3f} {:>9.3f} {:>8} {:>6} {:>8} {:>6} {:>8} {:>7} {:>7} "
      "{:>7} {:>10.4e} {:>9.2e}{}\n",
      r.method, r.bond_modulus, r.wall_time, r.wall_per_ms(), r.cpu_per_ms(), s.steps,
      s.failed_steps, s.rhs_evaluations, s.jacobian_evaluations, s.newton_iterations,
      s.newton_failures, s.linear_setups, r.active_contacts, r.kinetic_energy, r.energy_balance,
      r.failed ? "  FAILED: " + r.error : "");
  std::fflush(stdout);
}

/// ratio a/b, NaN when either is missing or b is 0
double ratio(double a, double b) {
  return b != 0.0 ? a / b : std::nan("");
}

}  // namespace

CaseSpec colliding_bed_case(const std::string& method, double bond_modulus, double duration,
                            std::uint64_t seed) {
  CaseSpec spec;
  spec.source = "bench:colliding_bed";
  spec.run.duration = duration;
  spec.run.output_interval = duration;  // one output, at the end
  spec.run.seed = static_cast<long long>(seed);
  spec.run.gravity = {0.0, 0.0, -gravity};
  spec.integrator.method = method;

  MaterialSpec m;
  m.name = material;
  m.density = density;
  m.youngs_modulus = contact_modulus;
  m.poisson_ratio = poisson;
  m.restitution = restitution;
  m.friction = friction;
  m.bond_modulus = bond_modulus;
  m.bond_damping = 0.0;
  spec.materials[material] = m;

  std::mt19937_64 rng(seed);
  const FiberPlacement placement{fibers,           elements, radius, elements * element_length,
                                 container_radius, height,   0.0};
  for (const PlacedFiber& p : place_random_fibers(placement, rng)) {
    FiberSpec f;
    f.material = material;
    f.radius = radius;
    f.start = {p.start.x(), p.start.y(), p.start.z()};
    f.end = {p.end.x(), p.end.y(), p.end.z()};
    f.elements = elements;
    f.velocity = {0.0, 0.0, -drop_speed};
    spec.fibers.push_back(f);
  }

  PlaneSpec floor;
  floor.name = "floor";
  floor.point = {0.0, 0.0, 0.0};
  floor.normal = {0.0, 0.0, 1.0};
  floor.material = material;
  spec.planes.push_back(floor);
  CylinderSpec wall;
  wall.name = "wall";
  wall.point = {0.0, 0.0, 0.0};
  wall.axis = {0.0, 0.0, 1.0};
  wall.radius = container_radius;
  wall.material = material;
  spec.cylinders.push_back(wall);
  spec.output.dir = "";  // simulate() writes nothing
  return spec;
}

std::vector<CollidingBedRow> run_colliding_bed(const CollidingBedOptions& options, bool print) {
  using clock = std::chrono::steady_clock;
  const int saved_threads = omp_get_max_threads();
  omp_set_num_threads(1);
  std::vector<CollidingBedRow> rows;
  const CaseSpec base = colliding_bed_case("cvode", 1e7, options.duration, options.seed);
  for (double eb : options.bond_moduli)
    for (const std::string& method : options.methods) {
      CaseSpec spec = base;
      spec.integrator.method = method;
      spec.materials[material].bond_modulus = eb;
      CollidingBedRow row;
      row.method = method;
      row.bond_modulus = eb;
      try {
        const auto t0 = clock::now();
        BuiltModel model = build_model(spec);
        row.build_time = std::chrono::duration<double>(clock::now() - t0).count();
        const double cpu0 = cpu_seconds();
        const SimulationResult r = simulate(spec, model);
        row.cpu_time = cpu_seconds() - cpu0;
        row.wall_time = r.wall_time;
        row.simulated_time = r.final_time;
        row.explicit_step = r.explicit_step;
        row.stats = r.stats;
        row.failed = r.failed;
        row.error = r.error;
        if (model.contacts) {
          row.active_contacts = model.contacts->statistics().active_contacts;
          row.list_builds = model.contacts->statistics().list_builds;
        }
        row.kinetic_energy = r.rows.back()[r.column("energy.kinetic")];
        row.energy_balance = relative_balance(r);
      } catch (const std::exception& e) {
        row.failed = true;
        row.error = e.what();
      }
      if (print) print_row(row);
      rows.push_back(row);
    }
  omp_set_num_threads(saved_threads);
  return rows;
}

int print_colliding_bed(const CollidingBedOptions& options) {
  const CaseSpec probe = colliding_bed_case("cvode", 1e7, options.duration, options.seed);
  double lowest = 1e300;
  for (const FiberSpec& f : probe.fibers) lowest = std::min({lowest, f.start[2], f.end[2]});
  const double pi = std::numbers::pi;
  const double axis = elements * element_length;
  const double fiber_volume = pi * radius * radius * axis + 4.0 / 3.0 * pi * std::pow(radius, 3);
  const double phi = fibers * fiber_volume / (pi * container_radius * container_radius * height);
  fmt::print(
      "colliding_bed: {} fibers x {} elements (r = {:g} mm, element length {:g} mm, rho = {:g}),\n"
      "  random non-overlapping (seed {}) in a cylinder R = {:g} mm, z = 0 .. {:g} mm (phi = "
      "{:.3f}, lowest cap centre at z = {:.3g} mm),\n"
      "  thrown down at {:g} m/s, g = {:g}; contact E = {:g} Pa, nu = {:g}, e = {:g}, mu = {:g}; "
      "bond damping 0;\n"
      "  {:g} ms simulated, one output at the end; 1 OpenMP thread; {} processors, load average "
      "{:.1f}\n",
      fibers, elements, 1e3 * radius, 1e3 * element_length, density, options.seed,
      1e3 * container_radius, 1e3 * height, phi, 1e3 * lowest, drop_speed, gravity, contact_modulus,
      poisson, restitution, friction, 1e3 * options.duration, omp_get_num_procs(), load_average());
  fmt::print(
      "  {:<9} {:>7} {:>8} {:>9} {:>9} {:>8} {:>6} {:>8} {:>6} {:>8} {:>7} {:>7} {:>7} {:>10} "
      "{:>9}\n",
      "method", "E_b", "wall", "wall/ms", "cpu/ms", "steps", "errf", "RHS", "Jac", "Newton",
      "NewtF", "linset", "active", "KE end", "balance");
  fmt::print(
      "  {:<9} {:>7} {:>8} {:>9} {:>9} {:>8} {:>6} {:>8} {:>6} {:>8} {:>7} {:>7} {:>7} {:>10} "
      "{:>9}\n",
      "", "[Pa]", "[s]", "[s/ms]", "[s/ms]", "", "", "", "", "iter", "", "", "cont.", "[J]",
      "/E_s");
  const std::vector<CollidingBedRow> rows = run_colliding_bed(options, true);

  nlohmann::json ratios = nlohmann::json::array();
  auto add_ratio = [&](const std::string& what, const CollidingBedRow* a,
                       const CollidingBedRow* b) {
    if (!a || !b) return;
    const double wall = ratio(a->wall_per_ms(), b->wall_per_ms());
    const double cpu = ratio(a->cpu_per_ms(), b->cpu_per_ms());
    const double steps =
        ratio(static_cast<double>(a->stats.steps), static_cast<double>(b->stats.steps));
    const double ke = ratio(a->kinetic_energy, b->kinetic_energy);
    fmt::print("  {:<38} wall/ms {:>7.3f}  cpu/ms {:>7.3f}  steps {:>7.3f}  KE end {:>7.4f}\n",
               what, wall, cpu, steps, ke);
    ratios.push_back({{"ratio", what},
                      {"wall_per_ms", wall},
                      {"cpu_per_ms", cpu},
                      {"steps", steps},
                      {"kinetic", ke}});
  };
  fmt::print("  ratios:\n");
  const std::string reference = options.methods.empty() ? "" : options.methods.front();
  for (double eb : options.bond_moduli)
    for (const std::string& m : options.methods)
      if (m != reference)
        add_ratio(fmt::format("{} / {} at E_b = {:.0e}", reference, m, eb),
                  find_row(rows, reference, eb), find_row(rows, m, eb));
  if (options.bond_moduli.size() >= 2) {
    const double lo = options.bond_moduli.front(), hi = options.bond_moduli.back();
    for (const std::string& m : options.methods)
      add_ratio(fmt::format("{}: E_b = {:.0e} / E_b = {:.0e}", m, hi, lo), find_row(rows, m, hi),
                find_row(rows, m, lo));
  }

  namespace fs = std::filesystem;
  const fs::path dir(options.output_dir);
  fs::create_directories(dir);
  {
    std::ofstream csv(dir / "colliding_bed.csv");
    csv << "method,bond_modulus,wall_s,wall_s_per_sim_ms,cpu_s,cpu_s_per_sim_ms,simulated_s,build_"
           "s,steps,failed_steps,"
           "rhs_evaluations,jacobian_evaluations,newton_iterations,newton_failures,linear_"
           "setups,min_step,max_step,explicit_step,active_contacts,list_builds,kinetic_energy,"
           "energy_balance_rel,failed\n";
    for (const CollidingBedRow& r : rows)
      csv << fmt::format(
          "{},{:g},{:.6g},{:.6g},{:.6g},{:.6g},{:.9g},{:.6g},{},{},{},{},{},{},{},{:.6g},{:.6g},"
          "{:.6g},{},{},{:.9g},{:.6g},{}\n",
          r.method, r.bond_modulus, r.wall_time, r.wall_per_ms(), r.cpu_time, r.cpu_per_ms(),
          r.simulated_time, r.build_time, r.stats.steps, r.stats.failed_steps,
          r.stats.rhs_evaluations, r.stats.jacobian_evaluations, r.stats.newton_iterations,
          r.stats.newton_failures, r.stats.linear_setups, r.stats.min_step, r.stats.max_step,
          r.explicit_step, r.active_contacts, r.list_builds, r.kinetic_energy, r.energy_balance,
          r.failed ? 1 : 0);
  }
  nlohmann::json j;
  j["benchmark"] = "colliding_bed";
  j["bed"] = {{"fibers", fibers},
              {"elements_per_fiber", elements},
              {"radius", radius},
              {"element_length", element_length},
              {"density", density},
              {"container_radius", container_radius},
              {"height", height},
              {"solid_fraction", phi},
              {"drop_speed", drop_speed},
              {"gravity", gravity},
              {"contact_modulus", contact_modulus},
              {"poisson_ratio", poisson},
              {"restitution", restitution},
              {"friction", friction},
              {"bond_damping", 0.0},
              {"seed", options.seed}};
  j["duration"] = options.duration;
  j["omp_threads"] = 1;
  j["load_average"] = load_average();
  nlohmann::json jr = nlohmann::json::array();
  for (const CollidingBedRow& r : rows) {
    jr.push_back({{"method", r.method},
                  {"bond_modulus", r.bond_modulus},
                  {"wall_s", r.wall_time},
                  {"wall_s_per_sim_ms", r.wall_per_ms()},
                  {"cpu_s", r.cpu_time},
                  {"cpu_s_per_sim_ms", r.cpu_per_ms()},
                  {"simulated_s", r.simulated_time},
                  {"build_s", r.build_time},
                  {"explicit_step", r.explicit_step},
                  {"active_contacts", r.active_contacts},
                  {"list_builds", r.list_builds},
                  {"kinetic_energy", r.kinetic_energy},
                  {"energy_balance_rel", r.energy_balance},
                  {"failed", r.failed},
                  {"error", r.error},
                  {"solver_statistics", solver_statistics_json(r.stats)}});
  }
  j["rows"] = jr;
  j["ratios"] = ratios;
  std::ofstream(dir / "colliding_bed.json") << j.dump(2) << "\n";
  fmt::print("  written: {}, {}\n", (dir / "colliding_bed.csv").string(),
             (dir / "colliding_bed.json").string());

  bool any_failed = false;
  for (const CollidingBedRow& r : rows) any_failed = any_failed || r.failed;
  return any_failed ? 1 : 0;
}

}  // namespace fiberdem
