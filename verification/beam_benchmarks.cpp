#include "verification/beam_benchmarks.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <limits>
#include <map>
#include <numbers>
#include <ostream>
#include <set>
#include <thread>
#include <tuple>

#include "app/model_builder.hpp"
#include "app/simulation.hpp"
#include "verification/beam_reference.hpp"
#include "verification/reissner_elastica.hpp"

namespace fiberdem::verification {

namespace ref = fiberdem::reference;

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The fiber (the same in every benchmark) and the settings shared by all runs.
constexpr double kLength = 0.1;      // m
constexpr double kRadius = 1e-3;     // m
constexpr double kDensity = 1200.0;  // kg/m^3
constexpr double kPoisson = 0.3;
constexpr double kRtol = 1e-5;
constexpr double kRampPeriods = 2.0;    // static load ramp, T_1
constexpr double kStaticPeriods = 8.0;  // static run duration, T_1
constexpr double kStaticBondDamping = 0.1;
constexpr double kSettleTolerance = 1e-6;     // tip movement over the last T_1, / L
constexpr double kVibrationAmplitude = 1e-4;  // max initial speed / (L omega) (rad/s: / omega)
constexpr int kSamplesPerPeriod = 40;

const std::vector<double> kAllModuli{1e1, 1e4, 1e7, 1e10};
const std::vector<std::string> kAllMethods{"explicit", "cvode", "ida", "arkode"};

/// Physical parameters of the fiber for one bond modulus.
struct Beam {
  double E = 0.0, G = 0.0, EI = 0.0, GA = 0.0, rho_A = 0.0, rho_J = 0.0;
  double omega1 = 0.0, T1 = 0.0;
  explicit Beam(double E_b) : E(E_b), G(E_b / (2.0 * (1.0 + kPoisson))) {
    const double A = kPi * kRadius * kRadius;
    const double I = 0.25 * kPi * std::pow(kRadius, 4);
    EI = E * I;
    GA = G * A;
    rho_A = kDensity * A;
    rho_J = kDensity * 2.0 * I;
    omega1 = 2.0 * kPi * ref::bending_frequency(1, kLength, EI, rho_A);
    T1 = 2.0 * kPi / omega1;
  }
};

/// The half-sphere end cap that the fiber builder puts on the tip element, kg.
double cap_mass() {
  return kDensity * 2.0 / 3.0 * kPi * std::pow(kRadius, 3);
}

/// Tip point mass of the end cap relative to the fiber mass (the same for every E_b).
double cap_mass_ratio() {
  return cap_mass() / (kDensity * kPi * kRadius * kRadius * kLength);
}

constexpr const char* kShearNote =
    "the bonds are shear flexible (k_s = G A/l), so the chain converges to a Timoshenko beam "
    "with shear coefficient 1, whose shear deflection is 2e-4 to 3e-4 of the bending one; "
    "without it the tip-load case's order 20->40 would drop to 1.5 (the note column gives the "
    "error against Euler-Bernoulli alone).";

/// One fiber clamped at start from (0,0,0) to (L,0,0), undamped, no loads, default numerics.
CaseSpec base_spec(const Beam& beam, int n, const std::string& method) {
  CaseSpec spec;
  spec.source = "fiberdem verify";
  MaterialSpec m;
  m.name = "fiber";
  m.density = kDensity;
  m.youngs_modulus = beam.E;
  m.poisson_ratio = kPoisson;
  m.bond_modulus = beam.E;
  spec.materials[m.name] = m;
  FiberSpec f;
  f.material = m.name;
  f.radius = kRadius;
  f.start = {0.0, 0.0, 0.0};
  f.end = {kLength, 0.0, 0.0};
  f.elements = n;
  f.clamp = Clamp::start;
  spec.fibers.push_back(f);
  spec.integrator.method = method;
  spec.integrator.rtol = kRtol;
  return spec;
}

// ---------------------------------------------------------------------------------------------
// Running and recording
// ---------------------------------------------------------------------------------------------

struct Job {
  double E_b = 0.0;
  std::string method;
  int n = 0;
  double param = 0.0;
};

std::vector<Job> cartesian(const Grid& g, const std::vector<double>& params) {
  std::vector<Job> jobs;
  for (double p : params)
    for (double E : g.moduli)
      for (const std::string& m : g.methods)
        for (int n : g.elements) jobs.push_back({E, m, n, p});
  // Longest first (explicit, then by n), so that the worker threads finish together.
  std::stable_sort(jobs.begin(), jobs.end(), [](const Job& a, const Job& b) {
    return std::make_pair(a.method != "explicit", -a.n) <
           std::make_pair(b.method != "explicit", -b.n);
  });
  return jobs;
}

RunKey key_of(const std::string& benchmark, const std::string& label, const Job& j) {
  return {benchmark, label, j.E_b, j.method, j.n};
}

/// Records the run and its checks (a failed run adds a failed check) and prints one line.
void finish(Runner& runner, const RunKey& key, const SimulationResult& r, double T1,
            std::vector<Check> checks) {
  const bool ok = record_run(runner, key, r, T1, checks);
  std::string what = "done";
  if (!checks.empty())
    what = fmt::format("{} error {:.3e}", checks.front().quantity, checks.front().error);
  runner.progress(fmt::format("verify: {} {} E_b={} {} n={}: {} {} ({:.2f} s)", key.benchmark,
                              key.label, format_modulus(key.E_b), key.method, key.n, what,
                              checks.empty() ? ""
                              : ok           ? "pass"
                                             : "FAIL",
                              r.wall_time));
  for (Check& c : checks) runner.report().add_check(std::move(c));
}

/// "order n->2n" checks, log2(|e(n)| / |e(2n)|), for every n whose double was run.
void add_orders(Report& report, RunKey key, const std::map<int, double>& errors, double min_order,
                Criterion criterion, const std::string& suffix = "") {
  for (const auto& [n, e] : errors) {
    const auto fine = errors.find(2 * n);
    if (fine == errors.end()) continue;
    const double order = std::log2(std::abs(e) / std::abs(fine->second));
    key.n = 2 * n;
    report.add_check(make_check(key, fmt::format("order {}->{}{}", n, 2 * n, suffix), order, kNaN,
                                kNaN, min_order, criterion));
  }
}

/// Groups per-run errors by (param, E_b, method) into n -> error.
using ErrorTable = std::map<std::tuple<double, double, std::string>, std::map<int, double>>;
ErrorTable group_errors(const std::vector<Job>& jobs, const std::vector<double>& errors) {
  ErrorTable t;
  for (std::size_t i = 0; i < jobs.size(); ++i)
    if (std::isfinite(errors[i]))
      t[{jobs[i].param, jobs[i].E_b, jobs[i].method}][jobs[i].n] = errors[i];
  return t;
}

/// |error| against n, one series per (E_b, method), for the jobs with parameter `param`.
Curve convergence_curve(const std::string& name, const ErrorTable& table, double param) {
  Curve c;
  c.name = fmt::format("{}.loglog", name);
  c.x_label = "n";
  std::set<int> ns;
  for (const auto& [k, errs] : table)
    if (std::get<0>(k) == param)
      for (const auto& [n, e] : errs) ns.insert(n);
  c.x.assign(ns.begin(), ns.end());
  for (const auto& [k, errs] : table) {
    if (std::get<0>(k) != param) continue;
    c.series.push_back(fmt::format("E_b={} {}", format_modulus(std::get<1>(k)), std::get<2>(k)));
    std::vector<double> y;
    for (double n : c.x) {
      const auto it = errs.find(static_cast<int>(n));
      y.push_back(it == errs.end() ? kNaN : std::abs(it->second));
    }
    c.y.push_back(y);
  }
  // A second-order slope through the first point, for the eye.
  if (!c.y.empty() && !c.x.empty() && std::isfinite(c.y.front().front())) {
    c.series.push_back("n^-2");
    std::vector<double> y;
    for (double n : c.x) y.push_back(c.y.front().front() * std::pow(c.x.front() / n, 2));
    c.y.push_back(y);
  }
  return c;
}

// ---------------------------------------------------------------------------------------------
// Static runs
// ---------------------------------------------------------------------------------------------

struct StaticLoad {
  Vector3 force{0.0, 0.0, 0.0};   // at the tip, ramped
  Vector3 moment{0.0, 0.0, 0.0};  // at the tip, ramped
  Vector3 gravity{0.0, 0.0, 0.0};
  double zeta = 1.0;    // global damping, fraction of critical for mode 1
  bool planar = false;  // keep the fiber in the x-y plane (Motion::planar about z)
};

struct StaticRun {
  SimulationResult result;
  FiberRecord fiber;  ///< the fiber's layout (joints: element_end() in each body frame)
  Vec3 tip = Vec3::Zero();
  double speed = kNaN;  // tip speed / (L omega_1) at the end
  double drift = kNaN;  // max |tip(t) - tip(t_end)| / L over the last T_1
};

StaticRun run_static(const Beam& beam, int n, const std::string& method, const StaticLoad& load) {
  CaseSpec spec = base_spec(beam, n, method);
  spec.materials.begin()->second.bond_damping = kStaticBondDamping;
  spec.run.duration = kStaticPeriods * beam.T1;
  spec.run.output_interval = beam.T1 / 20.0;
  spec.run.global_damping = 2.0 * load.zeta * beam.omega1;
  spec.run.gravity = load.gravity;
  if (to_vec3(load.force).squaredNorm() > 0.0 || to_vec3(load.moment).squaredNorm() > 0.0) {
    LoadSpec l;
    l.fiber = 0;
    l.at = LoadPoint::end;
    l.force = load.force;
    l.moment = load.moment;
    l.ramp = kRampPeriods * beam.T1;
    spec.loads.push_back(l);
  }
  BuiltModel model = build_model(spec);
  if (load.planar)
    for (std::size_t b = 0; b < model.system->body_count(); ++b)
      model.system->set_motion(static_cast<int>(b), Motion::planar, Vec3::UnitZ());
  StaticRun out;
  out.result = simulate(spec, model);
  const State& s = out.result.final_state;
  const FiberRecord& f = model.system->fibers().front();
  out.fiber = f;
  const auto b = static_cast<std::size_t>(f.tip_body());
  out.tip = model.system->fiber_tip(s, 0);
  const Vec3 arm = s.q[b] * f.tip_anchor();
  out.speed = (s.v[b] + s.w[b].cross(arm)).norm() / (kLength * beam.omega1);
  const std::size_t tx = out.result.column("fiber0.tip.x");
  out.drift = 0.0;
  for (const std::vector<double>& row : out.result.rows)
    if (row[0] >= out.result.final_time - beam.T1 * (1.0 + 1e-9))
      out.drift =
          std::max(out.drift, (Vec3(row[tx], row[tx + 1], row[tx + 2]) - out.tip).norm() / kLength);
  return out;
}

/// Settled: the tip moved less than 1e-6 L over the last T_1 (samples every T_1/20). The tip
/// speed is not the criterion: the default velocity tolerance (position atol times the highest
/// bond rate, ~2e-4 L omega_1) lets ARKode end with speeds up to ~3e-6 L omega_1 while the
/// position has long converged; it is given in the note.
Check settle_check(const RunKey& key, const StaticRun& run) {
  Check c = make_check(key, "settled: tip drift over last T_1 / L", run.drift, 0.0, run.drift,
                       kSettleTolerance);
  c.note = fmt::format("|v_tip|/(L w1) = {:.1e}", run.speed);
  return c;
}

// ---------------------------------------------------------------------------------------------
// Free vibration runs
// ---------------------------------------------------------------------------------------------

/// Sets the initial velocities; s[i] is the arclength of element i's centre.
using InitialVelocity = std::function<void(State&, const std::vector<double>& s)>;
/// The scalar recorded at each output time.
using Measure = std::function<double(const DemSystem&, const State&)>;

struct VibrationRun {
  SimulationResult result;
  std::vector<double> t, y;
};

VibrationRun run_vibration(const Beam& beam, int n, const std::string& method, double period,
                           double periods, const InitialVelocity& init, const Measure& measure) {
  CaseSpec spec = base_spec(beam, n, method);
  spec.run.duration = periods * period;
  spec.run.output_interval = period / kSamplesPerPeriod;
  BuiltModel model = build_model(spec);
  std::vector<double> s;
  for (int i = 0; i < n; ++i) s.push_back((i + 0.5) * kLength / n);
  init(model.system->initial_state(), s);
  VibrationRun out;
  RunOptions options;
  const DemSystem& sys = *model.system;
  options.on_output = [&](const State& state, double t, int) {
    out.t.push_back(t);
    out.y.push_back(measure(sys, state));
  };
  out.result = simulate(spec, model, options);
  return out;
}

/// Clamped-free bending mode shape phi(s) = cosh - cos - sigma (sinh - sin) and its slope.
struct ModeShape {
  double beta = 0.0, sigma = 0.0, tip = 1.0;
  ModeShape(int mode, double L) {
    const double bl = ref::clamped_free_beta_L(mode);
    beta = bl / L;
    sigma = (std::cosh(bl) + std::cos(bl)) / (std::sinh(bl) + std::sin(bl));
    tip = std::abs(value(L));
  }
  double value(double s) const {
    const double x = beta * s;
    return std::cosh(x) - std::cos(x) - sigma * (std::sinh(x) - std::sin(x));
  }
  double slope(double s) const {
    const double x = beta * s;
    return beta * (std::sinh(x) + std::sin(x) - sigma * (std::cosh(x) - std::cos(x)));
  }
};

/// Root of f in [lo, hi] by bisection; f(lo) and f(hi) must differ in sign.
template <class F>
double bisect(F f, double lo, double hi) {
  double flo = f(lo);
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    if (mid <= lo || mid >= hi) break;
    const double fm = f(mid);
    if ((fm > 0.0) == (flo > 0.0)) {
      lo = mid;
      flo = fm;
    } else {
      hi = mid;
    }
  }
  return 0.5 * (lo + hi);
}

/// n-th beta L of a clamped-free beam with a tip point mass mu rho A L:
/// 1 + cos x cosh x + mu x (cos x sinh x - sin x cosh x) = 0, divided by cosh x.
double tip_mass_beta_L(int n, double mu) {
  const auto g = [mu](double x) {
    return std::cos(x) + 1.0 / std::cosh(x) + mu * x * (std::cos(x) * std::tanh(x) - std::sin(x));
  };
  return bisect(g, (n - 1) * kPi, n * kPi);
}

/// n-th root of x tan x = 1/mu: a clamped-free rod (axial or torsion) whose tip carries mu times
/// the rod's mass (or polar inertia); mu = 0 gives (2n - 1) pi / 2.
double tip_mass_rod_root(int n, double mu) {
  const auto h = [mu](double x) { return mu * x * std::sin(x) - std::cos(x); };
  return bisect(h, (n - 1) * kPi, (n - 0.5) * kPi);
}

/// Extremum of y over the samples [i0, i1], refined by a parabola through its neighbours.
double peak(const std::vector<double>& y, std::size_t i0, std::size_t i1) {
  std::size_t k = i0;
  for (std::size_t i = i0; i <= i1; ++i)
    if (std::abs(y[i]) > std::abs(y[k])) k = i;
  if (k == 0 || k + 1 >= y.size()) return y[k];
  const double a = y[k - 1], b = y[k], c = y[k + 1];
  const double den = a - 2.0 * b + c;
  if (den == 0.0) return b;
  const double d = 0.5 * (a - c) / den;
  return b - 0.25 * (a - c) * d;
}

/// Amplitude decay per period, 1 - (|last peak| / |first peak|)^(1 / periods), from the
/// extrema of the half cycles between zero crossings (the first half cycle starts at t = 0).
double decay_per_period(const std::vector<double>& t, const std::vector<double>& y,
                        const std::vector<double>& crossings) {
  std::vector<double> bounds{t.front()};
  bounds.insert(bounds.end(), crossings.begin(), crossings.end());
  std::vector<double> peaks;
  std::size_t i = 0;
  for (std::size_t c = 0; c + 1 < bounds.size(); ++c) {
    while (i < t.size() && t[i] <= bounds[c]) ++i;
    std::size_t j = i;
    while (j + 1 < t.size() && t[j + 1] < bounds[c + 1]) ++j;
    if (i < t.size() && j >= i) peaks.push_back(peak(y, i, j));
  }
  if (peaks.size() < 3) return kNaN;
  const double periods = 0.5 * static_cast<double>(peaks.size() - 1);
  return 1.0 - std::pow(std::abs(peaks.back()) / std::abs(peaks.front()), 1.0 / periods);
}

/// Mass-weighted projection of the element centres' y displacement on a mode shape.
Measure modal_projection(const ModeShape& mode, int n) {
  return [mode, n](const DemSystem& sys, const State& s) {
    double q = 0.0;
    for (int i = 0; i < n; ++i)
      q += sys.inertia()[static_cast<std::size_t>(i)].mass * mode.value((i + 0.5) * kLength / n) *
           s.x[static_cast<std::size_t>(i)].y();
    return q;
  };
}

/// Initial velocity of bending mode `mode`: v_y = A omega phi(s) / |phi(L)|, w_z = d v_y / ds.
InitialVelocity bending_mode_velocity(const ModeShape& mode, double omega) {
  return [mode, omega](State& st, const std::vector<double>& s) {
    const double scale = kVibrationAmplitude * kLength * omega / mode.tip;
    for (std::size_t i = 0; i < s.size(); ++i) {
      st.v[i] = Vec3(0.0, scale * mode.value(s[i]), 0.0);
      st.w[i] = Vec3(0.0, 0.0, scale * mode.slope(s[i]));
    }
  };
}

// ---------------------------------------------------------------------------------------------
// Benchmarks
// ---------------------------------------------------------------------------------------------

std::string trimmed(double v) {
  return fmt::format("{:g}", v);
}

/// The small-deflection check: tip deflection -y against `reference` (1 %), with the error
/// against Euler-Bernoulli bending alone in the note; returns the relative error.
double check_tip_deflection(Runner& runner, const RunKey& key, const StaticRun& run,
                            const Beam& beam, double bending, double reference) {
  const double value = -run.tip.y();
  const double error = (value - reference) / reference;
  Check c = make_check(key, "tip deflection [m]", value, reference, error, 0.01);
  c.note = fmt::format("EB only {:+.3e}", (value - bending) / bending);
  finish(runner, key, run.result, beam.T1, {c, settle_check(key, run)});
  return error;
}

/// Convergence orders (>= 1.5) and the error curve of a study over the element counts.
void add_convergence_study(Runner& runner, const std::string& name, const std::string& label,
                           const std::vector<Job>& jobs, const std::vector<double>& errors,
                           double param) {
  const ErrorTable table = group_errors(jobs, errors);
  for (const auto& [k, errs] : table)
    add_orders(runner.report(), {name, label, std::get<1>(k), std::get<2>(k), 0}, errs, 1.5,
               Criterion::value_at_least);
  runner.report().add_curve(convergence_curve(name, table, param));
}

void small_deflection_tip_load(const Grid& grid, Runner& runner) {
  const std::string name = "small_deflection_tip_load";
  const double alpha = grid.params.front();
  runner.report().add_note(
      name, fmt::format("Tip load P = alpha EI/L^2, alpha = {}, along -y. Quantity: tip deflection "
                        "-y_tip against P L^3/(3 EI) + P L/(G A): {} The chain's bending part "
                        "is P L^3/(3 EI) (1 + 1/(2 n^2)). Error = relative. Assert |error| <= 1 % "
                        "and order >= 1.5.",
                        trimmed(alpha), kShearNote));
  const std::vector<Job> jobs = cartesian(grid, {alpha});
  std::vector<double> errors(jobs.size(), kNaN);
  const std::string label = "alpha=" + trimmed(alpha);
  runner.for_each(jobs.size(), [&](std::size_t i) {
    const Job& j = jobs[i];
    const Beam beam(j.E_b);
    const double P = alpha * beam.EI / (kLength * kLength);
    StaticLoad load;
    load.force = {0.0, -P, 0.0};
    const StaticRun run = run_static(beam, j.n, j.method, load);
    const double bending = ref::cantilever_tip_load_deflection(P, kLength, beam.EI);
    const double reference = bending + P * kLength / beam.GA;
    errors[i] = check_tip_deflection(runner, key_of(name, label, j), run, beam, bending, reference);
  });
  add_convergence_study(runner, name, label, jobs, errors, alpha);
}

void small_deflection_self_weight(const Grid& grid, Runner& runner) {
  const std::string name = "small_deflection_self_weight";
  const double gamma = grid.params.front();
  runner.report().add_note(
      name,
      fmt::format("Self weight g = gamma EI/(rho A L^3), gamma = {}, along -y (not ramped). "
                  "Reference: q L^4/(8 EI) with q = rho A g, plus m_cap g L^3/(3 EI) for the "
                  "half-sphere end cap m_cap = (2/3) pi r^3 rho that the fiber builder puts on the "
                  "tip element (it adds {:.2f} % to the deflection), plus the shear deflection "
                  "q L^2/(2 G A) + m_cap g L/(G A): {} Assert |error| <= 1 % and order >= 1.5.",
                  trimmed(gamma), 100.0 * 8.0 / 3.0 * cap_mass_ratio(), kShearNote));
  const std::vector<Job> jobs = cartesian(grid, {gamma});
  std::vector<double> errors(jobs.size(), kNaN);
  const std::string label = "gamma=" + trimmed(gamma);
  runner.for_each(jobs.size(), [&](std::size_t i) {
    const Job& j = jobs[i];
    const Beam beam(j.E_b);
    const double g = gamma * beam.EI / (beam.rho_A * std::pow(kLength, 3));
    StaticLoad load;
    load.gravity = {0.0, -g, 0.0};
    const StaticRun run = run_static(beam, j.n, j.method, load);
    const double q = beam.rho_A * g, tip_weight = cap_mass() * g;
    const double bending = ref::cantilever_self_weight_deflection(q, kLength, beam.EI) +
                           ref::cantilever_tip_load_deflection(tip_weight, kLength, beam.EI);
    const double reference = bending + (0.5 * q * kLength + tip_weight) * kLength / beam.GA;
    errors[i] = check_tip_deflection(runner, key_of(name, label, j), run, beam, bending, reference);
  });
  add_convergence_study(runner, name, label, jobs, errors, gamma);
}

void large_deflection_tip_load(const Grid& grid, Runner& runner) {
  const std::string name = "large_deflection_tip_load";
  runner.report().add_note(
      name,
      "Dead tip load P = alpha EI/L^2 along -y. value / reference: tip y/L; error: "
      "|tip - tip_ref|/L (x and y). Asserted against the elastica "
      "(reference::elastica_dead_tip_load, inextensible and unshearable): error <= 1 % at "
      "n >= 20 (n = 10 reported). The chain's bonds are extensible and shear flexible, so it "
      "converges to the Reissner rod (reissner_elastica.hpp, axial compliance EI/(EA L^2) = "
      "r^2/(4 L^2), shear EI/(GA L^2) = 2 (1 + nu) r^2/(4 L^2)), which differs from the elastica "
      "by about 5e-4 L at alpha = 10; the convergence order (asserted >= 1.5 for alpha = 10) is "
      "measured against it. Against the elastica the order 20->40 falls to 1.3 at alpha = 10 "
      "(reported).");
  const Beam unit(1.0);  // the compliances do not depend on E_b
  const double axial = unit.EI / (unit.E * kPi * kRadius * kRadius * kLength * kLength);
  const double shear = unit.EI / (unit.GA * kLength * kLength);
  std::map<double, std::pair<ref::PlanarTip, ref::PlanarTip>> tips;
  for (double alpha : grid.params)
    tips[alpha] = {ref::elastica_dead_tip_load(alpha), reissner_dead_tip_load(alpha, axial, shear)};
  auto label = [](double alpha) { return "alpha=" + trimmed(alpha); };
  const std::vector<Job> jobs = cartesian(grid, grid.params);
  std::vector<double> errors(jobs.size(), kNaN), rod_errors(jobs.size(), kNaN);
  runner.for_each(jobs.size(), [&](std::size_t i) {
    const Job& j = jobs[i];
    const Beam beam(j.E_b);
    const double P = j.param * beam.EI / (kLength * kLength);
    StaticLoad load;
    load.force = {0.0, -P, 0.0};
    const StaticRun run = run_static(beam, j.n, j.method, load);
    const auto& [elastica, rod] = tips.at(j.param);
    const double x = run.tip.x() / kLength, y = run.tip.y() / kLength;
    errors[i] = std::hypot(x - elastica.x, y - elastica.y);
    rod_errors[i] = std::hypot(x - rod.x, y - rod.y);
    const RunKey key = key_of(name, label(j.param), j);
    finish(runner, key, run.result, beam.T1,
           {make_check(key, "tip y/L vs elastica", y, elastica.y, errors[i], 0.01,
                       j.n >= 20 ? Criterion::error_at_most : Criterion::report_only),
            make_check(key, "tip y/L vs Reissner rod", y, rod.y, rod_errors[i], 0.01,
                       Criterion::report_only),
            settle_check(key, run)});
  });
  const ErrorTable table = group_errors(jobs, errors), rod_table = group_errors(jobs, rod_errors);
  for (const auto& [k, errs] : table)
    add_orders(runner.report(), {name, label(std::get<0>(k)), std::get<1>(k), std::get<2>(k), 0},
               errs, 1.5, Criterion::report_only, " vs elastica");
  for (const auto& [k, errs] : rod_table)
    add_orders(runner.report(), {name, label(std::get<0>(k)), std::get<1>(k), std::get<2>(k), 0},
               errs, 1.5,
               std::get<0>(k) == 10.0 ? Criterion::value_at_least : Criterion::report_only,
               " vs Reissner rod");
  for (double alpha : grid.params)
    runner.report().add_curve(
        convergence_curve(name + ".alpha" + trimmed(alpha), rod_table, alpha));
}

void end_moment_circle(const Grid& grid, Runner& runner) {
  const std::string name = "end_moment_circle";
  runner.report().add_note(
      name,
      "Dead end moment M = m EI/L about +z, m = k pi up to the closed circle (m = 2 pi: the tip "
      "returns to the clamp), against the circular arc of radius EI/M. value / reference: tip "
      "y/L; error: max over the joints of |joint - arc point at its arc length| / L. Assert error "
      "<= 1 % at n >= 20 (n = 10 reported) and "
      "order >= 1.5. The fiber is kept in the x-y plane (Motion::planar): a moment of fixed "
      "direction is not conservative in 3D, and from about m = 1.55 pi the planar arc is "
      "dynamically unstable out of plane (round-off of 1e-19 m grows to O(L) within a few T_1, "
      "with zeta = 1 as with zeta = 8), so the unconstrained run never settles; m = 1.25 pi "
      "runs unconstrained too, as a 3D check that settles back to the plane.");
  const std::vector<Job> jobs = cartesian(grid, grid.params);
  std::vector<double> errors(jobs.size(), kNaN);
  auto label = [](double k) { return fmt::format("m={}pi", trimmed(k)); };
  runner.for_each(jobs.size(), [&](std::size_t i) {
    const Job& j = jobs[i];
    const Beam beam(j.E_b);
    const double m = j.param * kPi;
    StaticLoad load;
    load.moment = {0.0, 0.0, m * beam.EI / kLength};
    load.planar = j.param > 1.3;  // beyond the out-of-plane stability limit (see the note)
    const StaticRun run = run_static(beam, j.n, j.method, load);
    const ref::PlanarTip tip = ref::circular_arc_tip(m);
    // Error of the whole shape: every joint (element end) against the arc point at its arc
    // length. (The tip alone is exact at m = 2 pi: the chain's midpoint-rule sum closes.)
    const State& fs = run.result.final_state;
    errors[i] = 0.0;
    for (int e = 0; e < j.n; ++e) {
      const Vec3 joint = fs.x[e] + fs.q[e].normalized() * run.fiber.element_end(e);
      const ref::PlanarTip arc = ref::circular_arc_tip(m * (e + 1) / j.n);
      const double s_frac = double(e + 1) / j.n;  // arc_tip is nondimensional by its own length
      errors[i] = std::max(errors[i], std::hypot(joint.x() / kLength - s_frac * arc.x,
                                                 joint.y() / kLength - s_frac * arc.y));
    }
    const RunKey key = key_of(name, label(j.param), j);
    finish(runner, key, run.result, beam.T1,
           {make_check(key, "tip y/L", run.tip.y() / kLength, tip.y, errors[i], 0.01,
                       j.n >= 20 ? Criterion::error_at_most : Criterion::report_only),
            settle_check(key, run)});
  });
  const ErrorTable table = group_errors(jobs, errors);
  for (const auto& [k, errs] : table)
    add_orders(runner.report(), {name, label(std::get<0>(k)), std::get<1>(k), std::get<2>(k), 0},
               errs, 1.5, Criterion::value_at_least);
  for (double k : grid.params)
    runner.report().add_curve(convergence_curve(name + ".m" + trimmed(k) + "pi", table, k));
}

void bending_frequencies(const Grid& grid, Runner& runner) {
  const std::string name = "bending_frequencies";
  runner.report().add_note(
      name,
      fmt::format("Undamped free vibration started with the velocity of the clamped-free mode "
                  "shape (v_y ~ phi_n, w_z ~ phi_n', max speed 1e-4 L omega_n), 6 periods sampled "
                  "at T_n/40; the mass-weighted projection of the element displacements on phi_n "
                  "gives the frequency from its zero crossings. Reference: Euler-Bernoulli with "
                  "the end cap as a tip point mass ({:.3f} % of the fiber mass), which lowers "
                  "f_n by about 1.3 %; the note column gives the error against the bare "
                  "bending_frequency(). Assert |error| <= 2 % (at n = 20 as at 40); the order "
                  "is reported only: at n = 40 the implicit methods' phase error at the default "
                  "tolerances exceeds the discretisation error, and for modes 2 and 3 the "
                  "reference lacks the shear flexibility and rotary inertia of the rod "
                  "(Timoshenko, about -0.1 % and -0.3 %), which the chain has.",
                  100.0 * cap_mass_ratio()));
  const std::vector<Job> jobs = cartesian(grid, grid.params);
  std::vector<double> errors(jobs.size(), kNaN);
  auto label = [](double mode) { return fmt::format("mode {}", trimmed(mode)); };
  runner.for_each(jobs.size(), [&](std::size_t i) {
    const Job& j = jobs[i];
    const Beam beam(j.E_b);
    const int mode = static_cast<int>(j.param);
    const ModeShape shape(mode, kLength);
    const double f_bare = ref::bending_frequency(mode, kLength, beam.EI, beam.rho_A);
    const double bl = tip_mass_beta_L(mode, cap_mass_ratio());
    const double f_ref =
        bl * bl / (2.0 * kPi * kLength * kLength) * std::sqrt(beam.EI / beam.rho_A);
    const VibrationRun run = run_vibration(beam, j.n, j.method, 1.0 / f_bare, 6.0,
                                           bending_mode_velocity(shape, 2.0 * kPi * f_bare),
                                           modal_projection(shape, j.n));
    const double f = crossing_frequency(zero_crossings(run.t, run.y));
    errors[i] = (f - f_ref) / f_ref;
    const RunKey key = key_of(name, label(j.param), j);
    Check c =
        make_check(key, "frequency [Hz]", f, f_ref, errors[i], 0.02, Criterion::error_at_most);
    c.note = fmt::format("bare EB {:+.2e}", (f - f_bare) / f_bare);
    finish(runner, key, run.result, beam.T1, {c});
  });
  const ErrorTable table = group_errors(jobs, errors);
  for (const auto& [k, errs] : table)
    add_orders(runner.report(), {name, label(std::get<0>(k)), std::get<1>(k), std::get<2>(k), 0},
               errs, 1.5, Criterion::report_only);
  for (double mode : grid.params)
    runner.report().add_curve(convergence_curve(name + ".mode" + trimmed(mode), table, mode));
}

/// First axial (torsion = false) or torsional frequency of the clamped-free fiber.
void rod_frequency(const std::string& name, bool torsion, const Grid& grid, Runner& runner) {
  // The cap's share of the rod's mass (axial) or polar inertia (torsion: (2/5) m_cap r^2).
  const double mu = torsion ? 0.4 * cap_mass() * kRadius * kRadius / (Beam(1.0).rho_J * kLength)
                            : cap_mass_ratio();
  runner.report().add_note(
      name,
      fmt::format("Undamped free vibration started with {} ~ sin(pi s/(2L)) (max 1e-4 {}), 6 "
                  "periods sampled at T/40; the frequency comes from the zero crossings of the "
                  "{}. Reference: the clamped-free rod with the end cap at the tip "
                  "({:.3f} % of the rod's {}; x tan x = 1/mu), the note gives the error against "
                  "the bare {}(). Assert |error| <= 2 % (at n = 20 as at 40).",
                  torsion ? "angular velocity about the axis" : "axial velocity",
                  torsion ? "omega (rad/s)" : "L omega",
                  torsion ? "tip element's twist angle" : "tip's axial displacement", 100.0 * mu,
                  torsion ? "polar inertia" : "mass",
                  torsion ? "torsional_frequency" : "axial_frequency"));
  const std::vector<Job> jobs = cartesian(grid, {1.0});
  std::vector<double> errors(jobs.size(), kNaN);
  runner.for_each(jobs.size(), [&](std::size_t i) {
    const Job& j = jobs[i];
    const Beam beam(j.E_b);
    const double modulus = torsion ? beam.G : beam.E;
    const double f_bare = torsion ? ref::torsional_frequency(1, kLength, beam.G, kDensity)
                                  : ref::axial_frequency(1, kLength, beam.E, kDensity);
    const double f_ref =
        tip_mass_rod_root(1, mu) * std::sqrt(modulus / kDensity) / (2.0 * kPi * kLength);
    const double omega = 2.0 * kPi * f_bare;
    const InitialVelocity init = [&](State& st, const std::vector<double>& s) {
      for (std::size_t e = 0; e < s.size(); ++e) {
        const double shape = std::sin(0.5 * kPi * s[e] / kLength);
        if (torsion)
          st.w[e] = Vec3(kVibrationAmplitude * omega * shape, 0.0, 0.0);
        else
          st.v[e] = Vec3(kVibrationAmplitude * kLength * omega * shape, 0.0, 0.0);
      }
    };
    const Measure measure = [torsion](const DemSystem& sys, const State& s) {
      if (!torsion) return sys.fiber_tip(s, 0).x() - kLength;
      const auto tip = static_cast<std::size_t>(sys.fibers().front().tip_body());
      return quat_log(s.q[tip] * sys.initial_state().q[tip].conjugate()).x();
    };
    const VibrationRun run = run_vibration(beam, j.n, j.method, 1.0 / f_bare, 6.0, init, measure);
    const double f = crossing_frequency(zero_crossings(run.t, run.y));
    errors[i] = (f - f_ref) / f_ref;
    const RunKey key = key_of(name, "mode 1", j);
    Check c =
        make_check(key, "frequency [Hz]", f, f_ref, errors[i], 0.02, Criterion::error_at_most);
    c.note = fmt::format("bare {:+.2e}", (f - f_bare) / f_bare);
    finish(runner, key, run.result, beam.T1, {c});
  });
  const ErrorTable table = group_errors(jobs, errors);
  for (const auto& [k, errs] : table)
    add_orders(runner.report(), {name, "mode 1", std::get<1>(k), std::get<2>(k), 0}, errs, 1.5,
               Criterion::report_only);
  runner.report().add_curve(convergence_curve(name, table, 1.0));
}

void axial_frequency(const Grid& grid, Runner& runner) {
  rod_frequency("axial_frequency", false, grid, runner);
}

void torsional_frequency(const Grid& grid, Runner& runner) {
  rod_frequency("torsional_frequency", true, grid, runner);
}

/// x in (0, pi/2) with 3 (tan x - x) / x^3 = r: the exact tip-deflection amplification of a
/// clamped-free column under axial load P = (2 x / pi)^2 P_cr and a small lateral tip load.
double amplification_root(double r) {
  return bisect([r](double x) { return 3.0 * (std::tan(x) - x) - r * x * x * x; }, 1e-2,
                0.5 * kPi - 1e-12);
}

void euler_buckling(const Grid& grid, Runner& runner) {
  const std::string name = "euler_buckling";
  const double load_ratio = 0.5, alpha_H = 1e-4;
  runner.report().add_note(
      name,
      fmt::format("Clamped-free column: tiny lateral tip load H = {} EI/L^2 (-y) alone gives the "
                  "tip deflection d0, with the compressive dead load P = {} P_cr (-x) d1; the "
                  "Southwell (linear amplification) estimate P / (1 - d0/d1) is checked against "
                  "P_cr = pi^2 EI/(4 L^2) within 2 % at n >= 20 (n = 10 reported). For this "
                  "load case the continuum's own amplification is 3 (tan x - x)/x^3 with "
                  "x = (pi/2) sqrt(P/P_cr) (1.9863 at P = P_cr/2), not 1/(1 - P/P_cr), so the "
                  "Southwell estimate carries a +0.70 % model bias; the 'exact amplification' "
                  "row inverts the exact formula instead (pure discretisation error, asserted "
                  "within 1 % at n >= 20; its order and the curve are reported). "
                  "global_damping: zeta = 0.71.",
                  trimmed(alpha_H), trimmed(load_ratio)));
  const std::vector<Job> jobs = cartesian(grid, {0.0, load_ratio});
  std::vector<double> deflection(jobs.size(), kNaN);
  auto label = [](double p) {
    return p == 0.0 ? std::string("H only") : fmt::format("H+{}Pcr", trimmed(p));
  };
  runner.for_each(jobs.size(), [&](std::size_t i) {
    const Job& j = jobs[i];
    const Beam beam(j.E_b);
    const double P = j.param * ref::euler_buckling_load_clamped_free(kLength, beam.EI);
    StaticLoad load;
    load.force = {-P, -alpha_H * beam.EI / (kLength * kLength), 0.0};
    load.zeta = std::sqrt(0.5);
    const StaticRun run = run_static(beam, j.n, j.method, load);
    if (!run.result.failed) deflection[i] = -run.tip.y();
    const RunKey key = key_of(name, label(j.param), j);
    finish(runner, key, run.result, beam.T1, {settle_check(key, run)});
  });
  std::map<std::tuple<double, std::string, int>, std::pair<double, double>> pairs;
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    auto& p = pairs[{jobs[i].E_b, jobs[i].method, jobs[i].n}];
    (jobs[i].param == 0.0 ? p.first : p.second) = deflection[i];
  }
  std::vector<Job> estimates;
  std::vector<double> errors;
  for (const auto& [k, d] : pairs) {
    const auto& [E_b, method, n] = k;
    const Beam beam(E_b);
    const double P_cr = ref::euler_buckling_load_clamped_free(kLength, beam.EI);
    const double P = load_ratio * P_cr;
    const double southwell = P / (1.0 - d.first / d.second);
    const double x = amplification_root(d.second / d.first);
    const double exact = P * std::pow(0.5 * kPi / x, 2);
    const Job job{E_b, method, n, load_ratio};
    const RunKey key = key_of(name, "P_cr", job);
    const Criterion crit = n >= 20 ? Criterion::error_at_most : Criterion::report_only;
    Check c = make_check(key, "P_cr Southwell [N]", southwell, P_cr, (southwell - P_cr) / P_cr,
                         0.02, crit);
    c.note = fmt::format("d1/d0 = {:.5f}", d.second / d.first);
    runner.report().add_check(c);
    runner.report().add_check(make_check(key, "P_cr exact amplification [N]", exact, P_cr,
                                         (exact - P_cr) / P_cr, 0.01, crit));
    estimates.push_back(job);
    errors.push_back((exact - P_cr) / P_cr);
  }
  const ErrorTable table = group_errors(estimates, errors);
  for (const auto& [k, errs] : table)
    add_orders(runner.report(), {name, "P_cr", std::get<1>(k), std::get<2>(k), 0}, errs, 1.5,
               Criterion::report_only, " (exact amplification)");
  runner.report().add_curve(convergence_curve(name, table, load_ratio));
}

void numerical_damping(const Grid& grid, Runner& runner) {
  const std::string name = "numerical_damping";
  constexpr double periods = 10.0;
  runner.report().add_note(
      name,
      "Undamped mode-1 free vibration (as bending_frequencies) over 10 periods at the default "
      "settings: frequency error (against the tip-mass corrected reference) and the amplitude "
      "decay per period of the modal coordinate, from its successive extrema. Asserted loosely: "
      "|frequency error| <= 2 % and decay per period <= 10 %. The curve shows y_tip/(1e-4 L) "
      "against t/T_1 at E_b = 1e7.");
  const std::vector<Job> jobs = cartesian(grid, {1.0});
  std::vector<SimulationResult> results(jobs.size());
  const double curve_modulus =
      std::find(grid.moduli.begin(), grid.moduli.end(), 1e7) != grid.moduli.end()
          ? 1e7
          : grid.moduli.front();
  runner.for_each(jobs.size(), [&](std::size_t i) {
    const Job& j = jobs[i];
    const Beam beam(j.E_b);
    const ModeShape shape(1, kLength);
    const double f_ref = std::pow(tip_mass_beta_L(1, cap_mass_ratio()), 2) /
                         (2.0 * kPi * kLength * kLength) * std::sqrt(beam.EI / beam.rho_A);
    VibrationRun run =
        run_vibration(beam, j.n, j.method, beam.T1, periods,
                      bending_mode_velocity(shape, beam.omega1), modal_projection(shape, j.n));
    const std::vector<double> crossings = zero_crossings(run.t, run.y);
    const double f = crossing_frequency(crossings);
    const double decay = decay_per_period(run.t, run.y, crossings);
    const std::vector<double> kinetic = run.result.series("energy.kinetic");
    const std::vector<double> bond = run.result.series("energy.bond");
    const double e0 = kinetic.front() + bond.front();
    const RunKey key = key_of(name, "mode 1", j);
    DampingRow row;
    row.E_b = j.E_b;
    row.method = j.method;
    row.n = j.n;
    row.frequency_error = (f - f_ref) / f_ref;
    row.decay_per_period = decay;
    row.energy_drift = (kinetic.back() + bond.back() - e0) / e0;
    row.wall_time = run.result.wall_time;
    row.steps = run.result.stats.steps;
    runner.report().add_damping(row);
    finish(runner, key, run.result, beam.T1,
           {make_check(key, "frequency [Hz]", f, f_ref, row.frequency_error, 0.02),
            make_check(key, "amplitude decay per period", decay, 0.0, decay, 0.1)});
    results[i] = std::move(run.result);
  });
  Curve c;
  c.name = name;
  c.x_label = "t/T_1";
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    if (jobs[i].E_b != curve_modulus) continue;
    const Beam beam(jobs[i].E_b);
    const std::vector<double> t = results[i].series("t");
    const std::vector<double> y = results[i].series("fiber0.tip.y");
    if (c.x.empty())
      for (double ti : t) c.x.push_back(ti / beam.T1);
    std::vector<double> ys;
    for (double yi : y) ys.push_back(yi / (kVibrationAmplitude * kLength));
    ys.resize(c.x.size(), kNaN);
    c.series.push_back(fmt::format("{} n={}", jobs[i].method, jobs[i].n));
    c.y.push_back(ys);
  }
  runner.report().add_curve(c);
}

}  // namespace

bool record_run(Runner& runner, const RunKey& key, const SimulationResult& r, double time_unit,
                std::vector<Check>& checks) {
  RunRecord rec;
  rec.key = key;
  rec.wall_time = r.wall_time;
  rec.steps = r.stats.steps;
  rec.rhs_evaluations = r.stats.rhs_evaluations;
  rec.jacobian_evaluations = r.stats.jacobian_evaluations;
  rec.simulated_periods = r.final_time / time_unit;
  rec.failed = r.failed;
  rec.error = r.error;
  runner.report().add_run(rec);
  if (r.failed) {
    Check c = make_check(key, "run completed", kNaN, kNaN, kNaN, 0.0);
    c.note = r.error;
    checks.insert(checks.begin(), c);
  }
  return std::all_of(checks.begin(), checks.end(), [](const Check& c) { return c.passed; });
}

// ---------------------------------------------------------------------------------------------
// Runner, helpers, registry
// ---------------------------------------------------------------------------------------------

Runner::Runner(Report& report, std::ostream& progress, unsigned threads)
    : report_(report), progress_(progress), threads_(std::max(1u, threads)) {}

void Runner::for_each(std::size_t count, const std::function<void(std::size_t)>& job) {
  std::atomic<std::size_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto worker = [&] {
    for (std::size_t i = next++; i < count; i = next++) {
      try {
        job(i);
      } catch (...) {
        std::lock_guard lock(error_mutex);
        if (!error) error = std::current_exception();
      }
    }
  };
  std::vector<std::thread> pool;
  const std::size_t n = std::min<std::size_t>(threads_, count);
  for (std::size_t t = 1; t < n; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

void Runner::progress(const std::string& line) {
  std::lock_guard lock(progress_mutex_);
  progress_ << line << '\n';
  progress_.flush();
}

std::vector<double> zero_crossings(const std::vector<double>& t, const std::vector<double>& y) {
  std::vector<double> c;
  for (std::size_t i = 2; i < std::min(t.size(), y.size()); ++i) {
    const double a = y[i - 1], b = y[i];
    if ((a < 0.0) == (b < 0.0) || a == b) continue;
    c.push_back(t[i - 1] + (t[i] - t[i - 1]) * a / (a - b));
  }
  return c;
}

double crossing_frequency(const std::vector<double>& crossings) {
  if (crossings.size() < 3) return kNaN;
  const double half_periods = static_cast<double>(crossings.size() - 1);
  return half_periods / (2.0 * (crossings.back() - crossings.front()));
}

std::string beam_suite_description() {
  return fmt::format(
      "A clamped-free fiber, L = {} m, r = {} m, rho = {} kg/m^3, nu = {}, as a chain of n "
      "elements clamped at (0,0,0) along +x. For every bond modulus E_b the loads, damping and "
      "durations scale with EI = E_b pi r^4/4, rho A and omega_1 = 1.875104^2 "
      "sqrt(EI/(rho A))/L^2 so that the nondimensional problem is the same; the numerical "
      "settings are the defaults (integrator.rtol = {}, default atol, dt and safety) for every "
      "E_b and method. Static benchmarks ramp the load over {} T_1 with run.global_damping = "
      "2 zeta omega_1 (zeta = 1 unless stated) and bond_damping = {}, run to {} T_1 and are "
      "sampled every T_1/20; each has a 'settled' check (the tip moved less than {} L over the "
      "last T_1). Vibration benchmarks are undamped and start from the undeformed state with "
      "a small modal velocity.",
      kLength, kRadius, kDensity, kPoisson, kRtol, kRampPeriods, kStaticBondDamping, kStaticPeriods,
      kSettleTolerance);
}

std::vector<Benchmark> beam_benchmarks() {
  auto grid = [](std::vector<double> moduli, std::vector<std::string> methods,
                 std::vector<int> elements, std::vector<double> params) {
    return Grid{std::move(moduli), std::move(methods), std::move(elements), std::move(params)};
  };
  std::vector<Benchmark> b;
  b.push_back({"small_deflection_tip_load", small_deflection_tip_load,
               grid(kAllModuli, kAllMethods, {10, 20, 40}, {1e-3}),
               grid({1e4, 1e10}, {"cvode", "explicit"}, {10, 20}, {1e-3})});
  b.push_back({"small_deflection_self_weight", small_deflection_self_weight,
               grid(kAllModuli, kAllMethods, {10, 20, 40}, {1e-3}), Grid{}});
  b.push_back({"large_deflection_tip_load", large_deflection_tip_load,
               grid(kAllModuli, kAllMethods, {10, 20, 40}, {1.0, 3.0, 10.0}),
               grid({1e1, 1e10}, {"cvode", "ida", "arkode"}, {20}, {10.0})});
  b.push_back({"end_moment_circle", end_moment_circle,
               grid(kAllModuli, kAllMethods, {10, 20, 40}, {1.0, 1.25, 2.0}),
               grid({1e4}, {"cvode"}, {20}, {1.25, 2.0})});
  b.push_back({"bending_frequencies", bending_frequencies,
               grid(kAllModuli, kAllMethods, {20, 40}, {1.0, 2.0, 3.0}),
               grid({1e7}, {"explicit", "cvode"}, {20}, {1.0})});
  b.push_back(
      {"axial_frequency", axial_frequency, grid(kAllModuli, kAllMethods, {20, 40}, {}), Grid{}});
  b.push_back({"torsional_frequency", torsional_frequency,
               grid(kAllModuli, kAllMethods, {20, 40}, {}), Grid{}});
  b.push_back({"euler_buckling", euler_buckling, grid(kAllModuli, kAllMethods, {10, 20, 40}, {}),
               grid({1e10}, {"cvode"}, {20}, {})});
  b.push_back(
      {"numerical_damping", numerical_damping, grid(kAllModuli, kAllMethods, {20}, {}), Grid{}});
  return b;
}

}  // namespace fiberdem::verification
