#include "colliding_bed.hpp"

#include <fmt/format.h>
#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <exception>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>
#include <random>
#include <set>
#include <sstream>
#include <stdexcept>

#include "app/model_builder.hpp"
#include "app/run_output.hpp"
#include "app/simulation.hpp"
#include "bench/contact_scaling.hpp"
#include "contact/hertz_mindlin.hpp"

#ifndef FIBERDEM_LAMMPS_INPUT
#define FIBERDEM_LAMMPS_INPUT ""  // bench/CMakeLists.txt sets the source tree's script
#endif

namespace fiberdem {

namespace {

namespace fs = std::filesystem;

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
constexpr double nan = std::numeric_limits<double>::quiet_NaN();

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

/// ratio a/b, NaN when b is 0 or either is not finite
double ratio(double a, double b) {
  return b != 0.0 && std::isfinite(a) && std::isfinite(b) ? a / b : nan;
}

/// NaN as JSON null (nlohmann writes NaN as null anyway; this keeps the intent visible)
nlohmann::json number(double x) {
  return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr);
}

const CollidingBedRow* find_row(const std::vector<CollidingBedRow>& rows, const std::string& m,
                                double eb, int threads) {
  for (const CollidingBedRow& r : rows)
    if (r.method == m && r.bond_modulus == eb && r.threads == threads) return &r;
  return nullptr;
}

/// explicit's row at this modulus: same thread count if there is one, else the first
const CollidingBedRow* explicit_row(const std::vector<CollidingBedRow>& rows, double eb,
                                    int threads) {
  if (const CollidingBedRow* r = find_row(rows, "explicit", eb, threads)) return r;
  for (const CollidingBedRow& r : rows)
    if (r.method == "explicit" && r.bond_modulus == eb) return &r;
  return nullptr;
}

void print_row(const CollidingBedRow& r) {
  const SolverStats& s = r.stats;
  fmt::print(
      "  {:<9} {:>3} {:>7.0e} {:>8.3f} {:>9.3f} {:>9.3f} {:>8} {:>6} {:>8} {:>6} {:>8} {:>8} "
      "{:>8} {:>7} {:>7} {:>7} {:>10.4e} {:>9.2e} {:>9.2e}{}\n",
      r.method, r.threads, r.bond_modulus, r.wall_time, r.wall_per_ms(), r.cpu_per_ms(), s.steps,
      s.failed_steps, s.rhs_evaluations, s.jacobian_evaluations, s.newton_iterations,
      s.newton_run_iterations, s.explicit_bond_steps, s.newton_failures, s.linear_setups,
      r.active_contacts, r.kinetic_energy, r.energy_balance, r.energy_balance_initial,
      r.failed ? "  FAILED: " + r.error : "");
  std::fflush(stdout);
}

/// Comma-separated list, blanks trimmed, empty items dropped.
std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> items;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ',')) {
    const auto b = item.find_first_not_of(" \t");
    if (b == std::string::npos) continue;
    const auto e = item.find_last_not_of(" \t");
    items.push_back(item.substr(b, e - b + 1));
  }
  return items;
}

/// An executable: `name` itself when it holds a '/', else the first match on PATH.
std::optional<fs::path> find_executable(const std::string& name) {
  if (name.empty()) return std::nullopt;
  if (name.find('/') != std::string::npos)
    return ::access(name.c_str(), X_OK) == 0 ? std::optional<fs::path>(name) : std::nullopt;
  const char* path = std::getenv("PATH");
  if (!path) return std::nullopt;
  std::stringstream in(path);
  std::string dir;
  while (std::getline(in, dir, ':')) {
    const fs::path candidate = fs::path(dir.empty() ? "." : dir) / name;
    std::error_code ec;
    if (fs::is_regular_file(candidate, ec) && ::access(candidate.c_str(), X_OK) == 0)
      return candidate;
  }
  return std::nullopt;
}

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (const char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

/// LAMMPS's damping tsuji coefficient for a given "restitution" input (pair_granular.cpp: the
/// Tsuji et al. fit alpha(e), applied as F = -alpha sqrt(m* k_n a) v_n, k_n = 4/3 E*, the same
/// form as fiberdem's Tsuji dashpot).
double lammps_tsuji_alpha(double e) {
  return 1.2728 - 4.2783 * e + 11.087 * std::pow(e, 2) - 22.348 * std::pow(e, 3) +
         27.467 * std::pow(e, 4) - 18.022 * std::pow(e, 5) + 4.8218 * std::pow(e, 6);
}

/// The input e in [0, 1] whose lammps_tsuji_alpha is `alpha` (the fit decreases monotonically
/// from 1.2728 at e = 0 to 3e-4 at e = 1); bisection to 1e-12.
double lammps_tsuji_input(double alpha) {
  if (!(alpha <= lammps_tsuji_alpha(0.0) && alpha >= lammps_tsuji_alpha(1.0)))
    throw std::invalid_argument(
        fmt::format("LAMMPS damping tsuji cannot represent alpha = {:g}", alpha));
  double lo = 0.0, hi = 1.0;
  while (hi - lo > 1e-12) {
    const double mid = 0.5 * (lo + hi);
    (lammps_tsuji_alpha(mid) > alpha ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

/// Values of a LAMMPS log: the loop time and the FIBERDEM_TWIN line (colliding_bed.in).
void parse_lammps_log(const fs::path& log, LammpsRow& row) {
  std::ifstream in(log);
  if (!in) {
    row.failed = true;
    row.error = "no LAMMPS log " + log.string();
    return;
  }
  std::string line, first_error;
  bool have_loop = false, have_twin = false;
  while (std::getline(in, line)) {
    double loop = 0.0;
    if (std::sscanf(line.c_str(), "Loop time of %lf", &loop) == 1) {
      row.loop_time = loop;
      have_loop = true;
    }
    double cpu = 0.0;
    if (std::sscanf(line.c_str(), "%lf%% CPU use with", &cpu) == 1 && have_loop)
      row.cpu_time = row.loop_time * cpu / 100.0;
    double t = 0.0, ke = 0.0, erot = 0.0, ebond = 0.0, eangle = 0.0;
    if (std::sscanf(line.c_str(), "FIBERDEM_TWIN time %lf ke %lf erot %lf ebond %lf eangle %lf", &t,
                    &ke, &erot, &ebond, &eangle) == 5) {
      row.kinetic_energy = ke + erot;
      row.bond_energy = ebond + eangle;
      have_twin = true;
    }
    if (first_error.empty() && line.rfind("ERROR", 0) == 0) first_error = line;
  }
  if (!have_loop || !have_twin) {
    row.failed = true;
    row.error = first_error.empty()
                    ? "LAMMPS log without the loop time or the final energies: " + log.string()
                    : first_error;
  }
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

CollidingBedRuns run_colliding_bed(const CollidingBedOptions& options, bool print) {
  const int saved_threads = omp_get_max_threads();
  CollidingBedRuns out;
  std::set<std::string> skipped;
  const CaseSpec base = colliding_bed_case("explicit", 1e7, options.duration, options.seed);
  for (const int threads : options.threads)
    for (const double eb : options.bond_moduli)
      for (const std::string& method : options.methods) {
        if (skipped.count(method)) continue;
        omp_set_num_threads(threads);
        CaseSpec spec = base;
        spec.integrator.method = method;
        spec.materials[material].bond_modulus = eb;
        CollidingBedRow row;
        row.method = method;
        row.threads = threads;
        row.bond_modulus = eb;
        row.ke_vs_explicit = nan;
        try {
          const auto t0 = std::chrono::steady_clock::now();
          BuiltModel model = build_model(spec);
          row.build_time =
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
          const double cpu0 = cpu_seconds();
          SimulationResult r;
          try {
            r = simulate(spec, model);
          } catch (const std::invalid_argument& e) {  // make_integrator: an unknown method
            skipped.insert(method);
            out.skipped.emplace_back(method, e.what());
            if (print) fmt::print("  skipped: {}\n", e.what());
            continue;
          }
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
          const std::size_t k = r.column("energy.kinetic"), b = r.column("energy.bond"),
                            c = r.column("energy.contact"), bal = r.column("energy.balance");
          const std::vector<double>& first = r.rows.front();
          const std::vector<double>& last = r.rows.back();
          row.kinetic_energy = last[k];
          row.initial_energy = first[k] + first[b] + first[c];
          row.energy_balance = ratio(last[bal], r.energy_scale);
          row.energy_balance_initial = ratio(std::abs(last[bal]), row.initial_energy);
        } catch (const std::exception& e) {
          row.failed = true;
          row.error = e.what();
        }
        if (print) print_row(row);
        out.rows.push_back(row);
      }
  omp_set_num_threads(saved_threads);
  for (CollidingBedRow& r : out.rows)
    if (const CollidingBedRow* ex = explicit_row(out.rows, r.bond_modulus, r.threads);
        ex && !ex->failed && !r.failed)
      r.ke_vs_explicit = ratio(r.kinetic_energy - ex->kinetic_energy, ex->kinetic_energy);
  return out;
}

BeadChainTwin colliding_bed_twin(double bond_modulus, double duration) {
  const double pi = std::numbers::pi;
  BeadChainTwin t;
  t.bond_modulus = bond_modulus;
  t.spacing = element_length;
  t.bead_radius = radius;
  const double area = pi * radius * radius, inertia = pi * std::pow(radius, 4) / 4.0;
  t.interior_mass = density * area * element_length;
  t.end_mass =
      density * area * element_length / 2.0 + 2.0 / 3.0 * pi * std::pow(radius, 3) * density;
  t.bond_k = bond_modulus * area / element_length / 2.0;
  t.angle_k = bond_modulus * inertia / element_length / 2.0;
  ContactMaterial m;
  m.youngs_modulus = contact_modulus;
  m.poisson_ratio = poisson;
  m.restitution = restitution;
  m.friction = friction;
  const MaterialPair pair = mix_materials(m, m);  // fiber-fiber and fiber-wall alike
  t.contact_modulus = contact_modulus;
  t.wall_modulus = contact_modulus / (1.0 + poisson);
  t.poisson = poisson;
  t.tsuji_input = lammps_tsuji_input(pair.damping_alpha);
  t.tangential_stiffness = 8.0 * pair.G_star;
  // fiberdem: gamma_t = 2 sqrt(5/6) beta sqrt(k_t m*), k_t = 8 G* a; normal dashpot
  // alpha sqrt(m* 4/3 E* a): the ratio, which LAMMPS applies as x_gamma,t
  t.tangential_damping = 2.0 * std::sqrt(5.0 / 6.0) * pair.damping_beta / pair.damping_alpha *
                         std::sqrt(8.0 * pair.G_star / (4.0 / 3.0 * pair.E_star));
  t.friction = pair.friction;
  t.bond_step = element_length / std::sqrt(bond_modulus / density);
  // Hertz bead-bead (m* = m/2, R* = r/2) at twice the largest fall speed:
  // t_c = 2.943 delta_max / v, delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5)
  const double v = 2.0 * (drop_speed + gravity * duration);
  const double m_star = t.interior_mass / 2.0, r_star = radius / 2.0;
  const double delta =
      std::pow(15.0 * m_star * v * v / (16.0 * pair.E_star * std::sqrt(r_star)), 0.4);
  t.contact_time = 2.943 * delta / v;
  // at most min(0.8 dt_bond, t_c / 50), and a whole number of steps to the duration
  const double limit = std::min(0.8 * t.bond_step, t.contact_time / 50.0);
  t.steps = std::max<std::int64_t>(
      1, static_cast<std::int64_t>(std::ceil(duration / limit * (1.0 - 1e-12))));
  t.timestep = duration / static_cast<double>(t.steps);
  return t;
}

void write_lammps_data(const CaseSpec& spec, const BeadChainTwin& twin, const fs::path& file) {
  const double pi = std::numbers::pi;
  const double bead_volume = 4.0 / 3.0 * pi * std::pow(twin.bead_radius, 3);
  std::int64_t atoms = 0, bonds = 0, angles = 0;
  double z_max = 0.0;
  for (const FiberSpec& f : spec.fibers) {
    atoms += f.elements + 1;
    bonds += f.elements;
    angles += f.elements - 1;
    z_max = std::max({z_max, f.start[2], f.end[2]});
  }
  double box = twin.bead_radius;
  for (const CylinderSpec& c : spec.cylinders) box = std::max(box, c.radius);
  box += 1e-3;
  std::ofstream out(file);
  if (!out) throw std::runtime_error("cannot write " + file.string());
  out << fmt::format(
      "LAMMPS data file: bead-chain twin of fiberdem colliding_bed (bench/lammps/README.md), "
      "E_b = {:g} Pa; Atoms: id type x y z diameter density fiber; Velocities: id v w\n\n"
      "{} atoms\n1 atom types\n{} bonds\n1 bond types\n{} angles\n1 angle types\n\n"
      "{:.9g} {:.9g} xlo xhi\n{:.9g} {:.9g} ylo yhi\n{:.9g} {:.9g} zlo zhi\n\n"
      "Masses\n\n1 {:.9g}\n\n"
      "Atoms # hybrid\n\n",
      twin.bond_modulus, atoms, bonds, angles, -box, box, -box, box, -1e-3,
      z_max + twin.bead_radius + 2e-3, twin.interior_mass);
  std::int64_t id = 1;
  for (std::size_t f = 0; f < spec.fibers.size(); ++f) {
    const FiberSpec& fs_ = spec.fibers[f];
    for (int j = 0; j <= fs_.elements; ++j, ++id) {
      const double s = static_cast<double>(j) / fs_.elements;
      const bool end = j == 0 || j == fs_.elements;
      const double mass = end ? twin.end_mass : twin.interior_mass;
      out << fmt::format("{} 1 {:.12g} {:.12g} {:.12g} {:.9g} {:.9g} {}\n", id,
                         fs_.start[0] + s * (fs_.end[0] - fs_.start[0]),
                         fs_.start[1] + s * (fs_.end[1] - fs_.start[1]),
                         fs_.start[2] + s * (fs_.end[2] - fs_.start[2]), 2.0 * twin.bead_radius,
                         mass / bead_volume, f + 1);
    }
  }
  out << "\nVelocities\n\n";
  id = 1;
  for (const FiberSpec& f : spec.fibers)
    for (int j = 0; j <= f.elements; ++j, ++id)
      out << fmt::format("{} {:.12g} {:.12g} {:.12g} 0 0 0\n", id, f.velocity[0], f.velocity[1],
                         f.velocity[2]);
  out << "\nBonds\n\n";
  std::int64_t first = 1, n = 1;
  for (const FiberSpec& f : spec.fibers) {
    for (int j = 0; j < f.elements; ++j)
      out << fmt::format("{} 1 {} {}\n", n++, first + j, first + j + 1);
    first += f.elements + 1;
  }
  out << "\nAngles\n\n";
  first = 1;
  n = 1;
  for (const FiberSpec& f : spec.fibers) {
    for (int j = 1; j < f.elements; ++j)
      out << fmt::format("{} 1 {} {} {}\n", n++, first + j - 1, first + j, first + j + 1);
    first += f.elements + 1;
  }
}

LammpsRow run_lammps_twin(const CaseSpec& spec, double bond_modulus, double duration,
                          const std::string& lmp, const fs::path& input, const fs::path& dir) {
  LammpsRow row;
  row.bond_modulus = bond_modulus;
  row.ke_vs_explicit = nan;
  const BeadChainTwin t = colliding_bed_twin(bond_modulus, duration);
  row.timestep = t.timestep;
  row.steps = t.steps;
  row.simulated_time = static_cast<double>(row.steps) * t.timestep;
  const std::string tag = fmt::format("lammps_Eb{:.0e}", bond_modulus);
  const fs::path data = fs::absolute(dir / (tag + ".data")),
                 log = fs::absolute(dir / (tag + ".log"));
  write_lammps_data(spec, t, data);
  double rcyl = 0.0;
  for (const CylinderSpec& c : spec.cylinders) rcyl = c.radius;
  row.command = fmt::format(
      "OMP_NUM_THREADS=1 {} -in {} -log {} -screen none -nocite -var data {} -var nsteps {} -var "
      "dt {:.12g} -var Kb {:.9g} -var r0 {:.9g} -var Ka {:.9g} -var E {:.9g} -var Ewall {:.9g} "
      "-var nu {:.9g} -var ein {:.12g} -var kt {:.9g} -var xgt {:.9g} -var mu {:.9g} -var rcyl "
      "{:.9g} -var g {:.9g}",
      shell_quote(lmp), shell_quote(fs::absolute(input).string()), shell_quote(log.string()),
      shell_quote(data.string()), row.steps, t.timestep, t.bond_k, t.spacing, t.angle_k,
      t.contact_modulus, t.wall_modulus, t.poisson, t.tsuji_input, t.tangential_stiffness,
      t.tangential_damping, t.friction, rcyl, -spec.run.gravity[2]);
  std::error_code ec;
  fs::remove(log, ec);
  const auto t0 = std::chrono::steady_clock::now();
  const int rc = std::system((row.command + " > /dev/null 2>&1").c_str());
  row.process_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  parse_lammps_log(log, row);
  if (rc != 0 && !row.failed) {
    row.failed = true;
    row.error = fmt::format("lmp exited with status {}", rc);
  }
  return row;
}

int print_colliding_bed(const CollidingBedOptions& options_in) {
  CollidingBedOptions options = options_in;
  if (const char* m = std::getenv("FIBERDEM_BENCH_METHODS"); m && *m) {
    options.methods = split_list(m);
    if (options.methods.empty()) {
      fmt::print(stderr, "colliding_bed: FIBERDEM_BENCH_METHODS names no method\n");
      return 2;
    }
  }
  if (const char* t = std::getenv("FIBERDEM_BENCH_THREADS"); t && *t) {
    options.threads.clear();
    for (const std::string& item : split_list(t)) {
      char* end = nullptr;
      const long n = std::strtol(item.c_str(), &end, 10);
      if (*end != '\0' || n < 1 || n > 1024) {
        fmt::print(stderr, "colliding_bed: FIBERDEM_BENCH_THREADS: '{}' is not a thread count\n",
                   item);
        return 2;
      }
      options.threads.push_back(static_cast<int>(n));
    }
    if (options.threads.empty()) {
      fmt::print(stderr, "colliding_bed: FIBERDEM_BENCH_THREADS names no thread count\n");
      return 2;
    }
  }
  if (const char* b = std::getenv("FIBERDEM_BENCH_MODULI"); b && *b) {
    options.bond_moduli.clear();
    for (const std::string& item : split_list(b)) {
      char* end = nullptr;
      const double eb = std::strtod(item.c_str(), &end);
      if (*end != '\0' || !(eb > 0.0) || !std::isfinite(eb)) {
        fmt::print(stderr, "colliding_bed: FIBERDEM_BENCH_MODULI: '{}' is not a modulus in Pa\n",
                   item);
        return 2;
      }
      options.bond_moduli.push_back(eb);
    }
    if (options.bond_moduli.empty()) {
      fmt::print(stderr, "colliding_bed: FIBERDEM_BENCH_MODULI names no modulus\n");
      return 2;
    }
  }
  if (const char* l = std::getenv("FIBERDEM_BENCH_LAMMPS"); l && *l)
    options.lammps = std::string(l) == "none" ? std::string() : std::string(l);
  if (const char* l = std::getenv("FIBERDEM_BENCH_LAMMPS_INPUT"); l && *l) options.lammps_input = l;
  if (options.lammps_input.empty()) options.lammps_input = FIBERDEM_LAMMPS_INPUT;

  const CaseSpec probe = colliding_bed_case("explicit", 1e7, options.duration, options.seed);
  double lowest = 1e300;
  for (const FiberSpec& f : probe.fibers) lowest = std::min({lowest, f.start[2], f.end[2]});
  const double pi = std::numbers::pi;
  const double axis = elements * element_length;
  const double fiber_volume = pi * radius * radius * axis + 4.0 / 3.0 * pi * std::pow(radius, 3);
  const double phi = fibers * fiber_volume / (pi * container_radius * container_radius * height);
  std::string thread_list, method_list;
  for (const int t : options.threads)
    thread_list += (thread_list.empty() ? "" : ",") + std::to_string(t);
  for (const std::string& m : options.methods) method_list += (method_list.empty() ? "" : ",") + m;
  fmt::print(
      "colliding_bed: {} fibers x {} elements (r = {:g} mm, element length {:g} mm, rho = {:g}),\n"
      "  random non-overlapping (seed {}) in a cylinder R = {:g} mm, z = 0 .. {:g} mm (phi = "
      "{:.3f}, lowest cap centre at z = {:.3g} mm),\n"
      "  thrown down at {:g} m/s, g = {:g}; contact E = {:g} Pa, nu = {:g}, e = {:g}, mu = {:g}; "
      "bond damping 0;\n"
      "  {:g} ms simulated, one output at the end; methods {}; OpenMP threads {}; {} processors, "
      "load average {:.1f}\n",
      fibers, elements, 1e3 * radius, 1e3 * element_length, density, options.seed,
      1e3 * container_radius, 1e3 * height, phi, 1e3 * lowest, drop_speed, gravity, contact_modulus,
      poisson, restitution, friction, 1e3 * options.duration, method_list, thread_list,
      omp_get_num_procs(), load_average());
  fmt::print(
      "  {:<9} {:>3} {:>7} {:>8} {:>9} {:>9} {:>8} {:>6} {:>8} {:>6} {:>8} {:>8} {:>8} {:>7} "
      "{:>7} {:>7} {:>10} {:>9} {:>9}\n",
      "method", "thr", "E_b", "wall", "wall/ms", "cpu/ms", "steps", "errf", "RHS", "Jac", "Newton",
      "fiber", "explicit", "NewtF", "linset", "active", "KE end", "balance", "balance");
  fmt::print(
      "  {:<9} {:>3} {:>7} {:>8} {:>9} {:>9} {:>8} {:>6} {:>8} {:>6} {:>8} {:>8} {:>8} {:>7} "
      "{:>7} {:>7} {:>10} {:>9} {:>9}\n",
      "", "", "[Pa]", "[s]", "[s/ms]", "[s/ms]", "", "", "", "", "iter", "iter", "bonds", "", "",
      "cont.", "[J]", "/E_s", "/E_0");
  const CollidingBedRuns runs = run_colliding_bed(options, true);
  const std::vector<CollidingBedRow>& rows = runs.rows;

  // The LAMMPS twin, one run per modulus.
  const fs::path dir(options.output_dir);
  fs::create_directories(dir);
  std::vector<LammpsRow> twin;
  std::string twin_skipped;
  if (options.lammps.empty()) {
    twin_skipped = "FIBERDEM_BENCH_LAMMPS=none";
  } else if (const std::optional<fs::path> lmp = find_executable(options.lammps); !lmp) {
    twin_skipped = fmt::format("'{}' not found{} (Debian: apt-get install lammps)", options.lammps,
                               options.lammps.find('/') == std::string::npos ? " on PATH" : "");
  } else if (std::error_code ec;
             options.lammps_input.empty() || !fs::is_regular_file(options.lammps_input, ec)) {
    twin_skipped =
        fmt::format("no twin script '{}' (FIBERDEM_BENCH_LAMMPS_INPUT)", options.lammps_input);
  } else {
    fmt::print(
        "  LAMMPS bead-chain twin ({}, 1 process, OMP_NUM_THREADS=1; {} beads per fiber, "
        "bench/lammps/README.md):\n",
        lmp->string(), elements + 1);
    fmt::print("  {:<9} {:>7} {:>10} {:>8} {:>9} {:>9} {:>9} {:>9} {:>10} {:>11}\n", "", "E_b",
               "dt", "steps", "loop", "wall/ms", "cpu/ms", "process", "KE end", "KE vs expl");
    fmt::print("  {:<9} {:>7} {:>10} {:>8} {:>9} {:>9} {:>9} {:>9} {:>10} {:>11}\n", "", "[Pa]",
               "[s]", "", "[s]", "[s/ms]", "[s/ms]", "[s]", "[J]", "");
    for (const double eb : options.bond_moduli) {
      LammpsRow r;
      try {
        r = run_lammps_twin(probe, eb, options.duration, lmp->string(), options.lammps_input, dir);
      } catch (const std::exception& e) {
        r.bond_modulus = eb;
        r.ke_vs_explicit = nan;
        r.failed = true;
        r.error = e.what();
      }
      if (const CollidingBedRow* ex = explicit_row(rows, eb, options.threads.front());
          ex && !ex->failed && !r.failed)
        r.ke_vs_explicit = ratio(r.kinetic_energy - ex->kinetic_energy, ex->kinetic_energy);
      fmt::print(
          "  {:<9} {:>7.0e} {:>10.4g} {:>8} {:>9.3f} {:>9.4f} {:>9.4f} {:>9.3f} {:>10.4e} "
          "{:>+11.2e}{}\n",
          "lammps", eb, r.timestep, r.steps, r.loop_time, r.wall_per_ms(), r.cpu_per_ms(),
          r.process_time, r.kinetic_energy, r.ke_vs_explicit,
          r.failed ? "  FAILED: " + r.error : "");
      std::fflush(stdout);
      twin.push_back(r);
    }
  }
  if (!twin_skipped.empty()) fmt::print("  LAMMPS twin skipped: {}\n", twin_skipped);
  auto twin_row = [&](double eb) -> const LammpsRow* {
    for (const LammpsRow& r : twin)
      if (r.bond_modulus == eb && !r.failed) return &r;
    return nullptr;
  };

  // Summary per modulus: KE agreement, method / explicit, fiberdem / LAMMPS.
  nlohmann::json ratios = nlohmann::json::array();
  auto ratio_entry = [](const std::string& what, const CollidingBedRow& a,
                        const CollidingBedRow& b) {
    return nlohmann::json{
        {"ratio", what},
        {"wall_per_ms", number(ratio(a.wall_per_ms(), b.wall_per_ms()))},
        {"cpu_per_ms", number(ratio(a.cpu_per_ms(), b.cpu_per_ms()))},
        {"steps",
         number(ratio(static_cast<double>(a.stats.steps), static_cast<double>(b.stats.steps)))},
        {"rhs_evaluations", number(ratio(static_cast<double>(a.stats.rhs_evaluations),
                                         static_cast<double>(b.stats.rhs_evaluations)))},
        {"kinetic", number(ratio(a.kinetic_energy, b.kinetic_energy))}};
  };
  for (const double eb : options.bond_moduli) {
    fmt::print("  summary at E_b = {:.0e} Pa:\n", eb);
    fmt::print(
        "  {:<9} {:>3} {:>9} {:>8} {:>8} {:>9} {:>10} {:>11} {:>10} {:>9} {:>9} {:>9} {:>9} "
        "{:>9}\n",
        "method", "thr", "wall/ms", "steps", "RHS", "bal/E_0", "KE end", "KE vs expl", "wall/expl",
        "cpu/expl", "steps/ex", "RHS/expl", "wall/LMP", "cpu/LMP");
    for (const CollidingBedRow& r : rows) {
      if (r.bond_modulus != eb) continue;
      const CollidingBedRow* ex = explicit_row(rows, eb, r.threads);
      const bool vs = ex && ex != &r && !ex->failed && !r.failed;
      const LammpsRow* lr = twin_row(eb);
      const double vs_lammps = lr ? ratio(r.wall_per_ms(), lr->wall_per_ms()) : nan;
      const double cpu_vs_lammps = lr ? ratio(r.cpu_per_ms(), lr->cpu_per_ms()) : nan;
      fmt::print(
          "  {:<9} {:>3} {:>9.3f} {:>8} {:>8} {:>9.2e} {:>10.4e} {:>+11.2e} {:>10.3f} {:>9.3f} "
          "{:>9.3f} {:>9.3f} {:>9.1f} {:>9.1f}{}\n",
          r.method, r.threads, r.wall_per_ms(), r.stats.steps, r.stats.rhs_evaluations,
          r.energy_balance_initial, r.kinetic_energy, r.ke_vs_explicit,
          vs ? ratio(r.wall_per_ms(), ex->wall_per_ms()) : nan,
          vs ? ratio(r.cpu_per_ms(), ex->cpu_per_ms()) : nan,
          vs ? ratio(static_cast<double>(r.stats.steps), static_cast<double>(ex->stats.steps))
             : nan,
          vs ? ratio(static_cast<double>(r.stats.rhs_evaluations),
                     static_cast<double>(ex->stats.rhs_evaluations))
             : nan,
          vs_lammps, cpu_vs_lammps, r.failed ? "  FAILED" : "");
      if (vs)
        ratios.push_back(ratio_entry(
            fmt::format("{} / explicit at E_b = {:.0e}, {} thread(s)", r.method, eb, r.threads), r,
            *ex));
      if (lr)
        ratios.push_back({{"ratio", fmt::format("{} / lammps at E_b = {:.0e}, {} thread(s)",
                                                r.method, eb, r.threads)},
                          {"wall_per_ms", number(vs_lammps)},
                          {"cpu_per_ms", number(cpu_vs_lammps)}});
    }
  }
  if (options.bond_moduli.size() >= 2) {
    const double lo = options.bond_moduli.front(), hi = options.bond_moduli.back();
    fmt::print("  E_b = {:.0e} / E_b = {:.0e}:\n", hi, lo);
    auto print_eb = [](const std::string& m, int threads, double wall, double cpu, double steps,
                       double rhs) {
      fmt::print("  {:<9} {:>3} wall/ms {:>8.3f}  cpu/ms {:>8.3f}  steps {:>8.3f}  RHS {:>8.3f}\n",
                 m, threads, wall, cpu, steps, rhs);
    };
    for (const int t : options.threads)
      for (const std::string& m : options.methods) {
        const CollidingBedRow *a = find_row(rows, m, hi, t), *b = find_row(rows, m, lo, t);
        if (!a || !b || a->failed || b->failed) continue;
        const nlohmann::json e = ratio_entry(
            fmt::format("{}: E_b = {:.0e} / E_b = {:.0e}, {} thread(s)", m, hi, lo, t), *a, *b);
        print_eb(m, t, ratio(a->wall_per_ms(), b->wall_per_ms()),
                 ratio(a->cpu_per_ms(), b->cpu_per_ms()),
                 ratio(static_cast<double>(a->stats.steps), static_cast<double>(b->stats.steps)),
                 ratio(static_cast<double>(a->stats.rhs_evaluations),
                       static_cast<double>(b->stats.rhs_evaluations)));
        ratios.push_back(e);
      }
    const LammpsRow *a = twin_row(hi), *b = twin_row(lo);
    if (a && b) {
      const double wall = ratio(a->wall_per_ms(), b->wall_per_ms());
      const double cpu = ratio(a->cpu_per_ms(), b->cpu_per_ms());
      print_eb("lammps", 1, wall, cpu,
               ratio(static_cast<double>(a->steps), static_cast<double>(b->steps)), nan);
      ratios.push_back(
          {{"ratio", fmt::format("lammps: E_b = {:.0e} / E_b = {:.0e}", hi, lo)},
           {"wall_per_ms", number(wall)},
           {"cpu_per_ms", number(cpu)},
           {"steps", number(ratio(static_cast<double>(a->steps), static_cast<double>(b->steps)))}});
    }
  }
  nlohmann::json speedups = nlohmann::json::array();
  if (options.threads.size() >= 2) {
    const int t1 = options.threads.front();
    fmt::print("  thread speedup wall({}) / wall(n):\n", t1);
    for (const double eb : options.bond_moduli)
      for (const std::string& m : options.methods) {
        const CollidingBedRow* a = find_row(rows, m, eb, t1);
        if (!a || a->failed) continue;
        for (std::size_t i = 1; i < options.threads.size(); ++i) {
          const CollidingBedRow* b = find_row(rows, m, eb, options.threads[i]);
          if (!b || b->failed) continue;
          const double s = ratio(a->wall_per_ms(), b->wall_per_ms());
          fmt::print(
              "  {:<9} E_b = {:.0e}: {} -> {} threads: {:.3f}x (parallel efficiency {:.2f})\n", m,
              eb, t1, b->threads, s, s * t1 / b->threads);
          speedups.push_back({{"method", m},
                              {"bond_modulus", eb},
                              {"threads_from", t1},
                              {"threads_to", b->threads},
                              {"speedup", number(s)}});
        }
      }
  }

  auto vs_lammps = [&](const CollidingBedRow& r) {
    const LammpsRow* lr = twin_row(r.bond_modulus);
    return lr ? ratio(r.wall_per_ms(), lr->wall_per_ms()) : nan;
  };
  auto cpu_vs_lammps = [&](const CollidingBedRow& r) {
    const LammpsRow* lr = twin_row(r.bond_modulus);
    return lr ? ratio(r.cpu_per_ms(), lr->cpu_per_ms()) : nan;
  };
  {
    std::ofstream csv(dir / "colliding_bed.csv");
    csv << "method,bond_modulus,wall_s,wall_s_per_sim_ms,cpu_s,cpu_s_per_sim_ms,simulated_s,build_"
           "s,steps,failed_steps,"
           "rhs_evaluations,jacobian_evaluations,newton_iterations,newton_failures,linear_"
           "setups,min_step,max_step,explicit_step,active_contacts,list_builds,kinetic_energy,"
           "energy_balance_rel,failed,threads,initial_energy,energy_balance_rel_initial,ke_rel_"
           "diff_explicit,wall_over_lammps,cpu_over_lammps,newton_run_iterations,explicit_bond_"
           "steps\n";
    for (const CollidingBedRow& r : rows)
      csv << fmt::format(
          "{},{:g},{:.6g},{:.6g},{:.6g},{:.6g},{:.9g},{:.6g},{},{},{},{},{},{},{},{:.6g},{:.6g},"
          "{:.6g},{},{},{:.9g},{:.6g},{},{},{:.9g},{:.6g},{:.6g},{:.6g},{:.6g},{},{}\n",
          r.method, r.bond_modulus, r.wall_time, r.wall_per_ms(), r.cpu_time, r.cpu_per_ms(),
          r.simulated_time, r.build_time, r.stats.steps, r.stats.failed_steps,
          r.stats.rhs_evaluations, r.stats.jacobian_evaluations, r.stats.newton_iterations,
          r.stats.newton_failures, r.stats.linear_setups, r.stats.min_step, r.stats.max_step,
          r.explicit_step, r.active_contacts, r.list_builds, r.kinetic_energy, r.energy_balance,
          r.failed ? 1 : 0, r.threads, r.initial_energy, r.energy_balance_initial, r.ke_vs_explicit,
          vs_lammps(r), cpu_vs_lammps(r), r.stats.newton_run_iterations,
          r.stats.explicit_bond_steps);
  }
  if (!twin.empty()) {
    std::ofstream csv(dir / "colliding_bed_lammps.csv");
    csv << "bond_modulus,timestep,steps,simulated_s,loop_s,wall_s_per_sim_ms,process_s,kinetic_"
           "energy,bond_energy,ke_rel_diff_explicit,failed,cpu_s,cpu_s_per_sim_ms\n";
    for (const LammpsRow& r : twin)
      csv << fmt::format(
          "{:g},{:.9g},{},{:.9g},{:.6g},{:.6g},{:.6g},{:.9g},{:.9g},{:.6g},{},{:.6g},{:.6g}\n",
          r.bond_modulus, r.timestep, r.steps, r.simulated_time, r.loop_time, r.wall_per_ms(),
          r.process_time, r.kinetic_energy, r.bond_energy, r.ke_vs_explicit, r.failed ? 1 : 0,
          r.cpu_time, r.cpu_per_ms());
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
  j["methods"] = options.methods;
  j["omp_threads"] = options.threads;
  j["load_average"] = load_average();
  nlohmann::json jr = nlohmann::json::array();
  for (const CollidingBedRow& r : rows) {
    jr.push_back({{"method", r.method},
                  {"threads", r.threads},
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
                  {"initial_energy", r.initial_energy},
                  {"energy_balance_rel", number(r.energy_balance)},
                  {"energy_balance_rel_initial", number(r.energy_balance_initial)},
                  {"ke_rel_diff_explicit", number(r.ke_vs_explicit)},
                  {"wall_over_lammps", number(vs_lammps(r))},
                  {"cpu_over_lammps", number(cpu_vs_lammps(r))},
                  {"failed", r.failed},
                  {"error", r.error},
                  {"solver_statistics", solver_statistics_json(r.stats)}});
  }
  j["rows"] = jr;
  nlohmann::json js = nlohmann::json::array();
  for (const auto& [m, message] : runs.skipped) js.push_back({{"method", m}, {"message", message}});
  j["skipped"] = js;
  j["ratios"] = ratios;
  j["thread_speedups"] = speedups;
  nlohmann::json jl;
  jl["skipped"] = twin_skipped.empty() ? nlohmann::json(nullptr) : nlohmann::json(twin_skipped);
  jl["input"] = options.lammps_input;
  nlohmann::json jlr = nlohmann::json::array();
  for (const LammpsRow& r : twin) {
    const BeadChainTwin t = colliding_bed_twin(r.bond_modulus, options.duration);
    jlr.push_back({{"bond_modulus", r.bond_modulus},
                   {"timestep", r.timestep},
                   {"steps", r.steps},
                   {"simulated_s", r.simulated_time},
                   {"loop_s", r.loop_time},
                   {"wall_s_per_sim_ms", r.wall_per_ms()},
                   {"cpu_s", r.cpu_time},
                   {"cpu_s_per_sim_ms", r.cpu_per_ms()},
                   {"process_s", r.process_time},
                   {"kinetic_energy", r.kinetic_energy},
                   {"bond_energy", r.bond_energy},
                   {"ke_rel_diff_explicit", number(r.ke_vs_explicit)},
                   {"failed", r.failed},
                   {"error", r.error},
                   {"command", r.command},
                   {"twin",
                    {{"bead_spacing", t.spacing},
                     {"bead_radius", t.bead_radius},
                     {"interior_mass", t.interior_mass},
                     {"end_mass", t.end_mass},
                     {"bond_K", t.bond_k},
                     {"angle_K", t.angle_k},
                     {"contact_modulus", t.contact_modulus},
                     {"wall_modulus_input", t.wall_modulus},
                     {"tsuji_input", t.tsuji_input},
                     {"tangential_stiffness_input", t.tangential_stiffness},
                     {"tangential_damping_ratio", t.tangential_damping},
                     {"bond_step", t.bond_step},
                     {"contact_time", t.contact_time}}}});
  }
  jl["runs"] = jlr;
  j["lammps"] = jl;
  std::ofstream(dir / "colliding_bed.json") << j.dump(2) << "\n";
  fmt::print("  written: {}, {}{}\n", (dir / "colliding_bed.csv").string(),
             (dir / "colliding_bed.json").string(),
             twin.empty() ? "" : ", " + (dir / "colliding_bed_lammps.csv").string());

  bool any_failed = false;
  for (const CollidingBedRow& r : rows) any_failed = any_failed || r.failed;
  return any_failed ? 1 : 0;
}

}  // namespace fiberdem
