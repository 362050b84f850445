/// The free-vibration beam benchmarks: the undamped clamped-free fiber started with a modal
/// velocity, its bending, axial and torsional frequencies against the continuum's, and the
/// numerical damping of each method.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "app/model_builder.hpp"
#include "verification/beam_suite.hpp"

namespace fiberdem::verification::beam_suite {

namespace {

constexpr int kSamplesPerPeriod = 40;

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

/// numerical_damping's guards per method, measured at the defaults over the four E_b at n = 20:
/// the worst |frequency error| and decay per period, and the guards on them (1.5 x measured,
/// rounded up to two digits; ida's decay keeps the former 10 %, 1.44 x measured).
struct DampingGuard {
  std::string method;
  double frequency_measured, frequency_guard;
  double decay_measured, decay_guard;
};

const std::vector<DampingGuard> kDampingGuards{
    {"explicit", 1.470e-3, 2.3e-3, 1.198e-6, 1.8e-6},
    {"cvode", 9.201e-3, 1.4e-2, 7.295e-3, 1.1e-2},
    {"ida", 6.764e-3, 1.1e-2, 6.926e-2, 0.1},
    {"arkode", 1.478e-3, 2.3e-3, 5.980e-4, 9.0e-4},
    {"imex", 1.933e-3, 2.9e-3, 7.803e-7, 1.2e-6},
};

const DampingGuard& damping_guard(const std::string& method) {
  const auto it = std::find_if(kDampingGuards.begin(), kDampingGuards.end(),
                               [&](const DampingGuard& g) { return g.method == method; });
  if (it == kDampingGuards.end())
    throw std::invalid_argument("numerical_damping: no guard for method " + method);
  return *it;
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

}  // namespace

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

void axial_frequency(const Grid& grid, Runner& runner) {
  rod_frequency("axial_frequency", false, grid, runner);
}

void torsional_frequency(const Grid& grid, Runner& runner) {
  rod_frequency("torsional_frequency", true, grid, runner);
}

void numerical_damping(const Grid& grid, Runner& runner) {
  const std::string name = "numerical_damping";
  constexpr double periods = 10.0;
  std::string measured;
  for (const DampingGuard& g : kDampingGuards)
    measured +=
        fmt::format("{}{}: |frequency error| {:.3e} (guard {:.1e}), decay {:.3e} (guard {:.1e})",
                    measured.empty() ? "" : "; ", g.method, g.frequency_measured, g.frequency_guard,
                    g.decay_measured, g.decay_guard);
  runner.report().add_note(
      name,
      "Undamped mode-1 free vibration (as bending_frequencies) over 10 periods at the default "
      "settings: frequency error (against the tip-mass corrected reference) and the amplitude "
      "decay per period of the modal coordinate, from its successive extrema. Asserted per "
      "method: |frequency error| and decay per period within 1.5 x the worst case measured over "
      "the four E_b at n = 20 (rounded up; ida's decay within the former 10 %). Measured worst "
      "cases: " +
          measured + ". The curve shows y_tip/(1e-4 L) against t/T_1 at E_b = 1e7.");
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
    const DampingGuard& guard = damping_guard(j.method);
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
           {make_check(key, "frequency [Hz]", f, f_ref, row.frequency_error, guard.frequency_guard),
            make_check(key, "amplitude decay per period", decay, 0.0, decay, guard.decay_guard)});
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

}  // namespace fiberdem::verification::beam_suite
