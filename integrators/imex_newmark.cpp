#include "imex_newmark.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <array>
#include <cmath>
#include <exception>
#include <limits>
#include <stdexcept>

#include "integrators/bond_newton_matrix.hpp"
#include "integrators/dense_output.hpp"
#include "integrators/one_step_loop.hpp"

namespace fiberdem {

namespace {

constexpr double inf = std::numeric_limits<double>::infinity();

/// Where the contacts limit the step below the cap, the step is a rung of a ladder,
/// cap x ratio^k (k = 1, 2, ...), the largest at or below the limit, and the factorisations of
/// the rungs used are kept (up to kept_factorisations, at most kept_bytes, none formed more than
/// factorisation_age steps ago): the contact limit moves from step to step, back and forth across
/// a few rungs, and each return to a rung is a factorisation saved. Measured on the colliding bed
/// (bench/, E_b = 1e10, 5 ms): the hysteresis band it replaced (a factorised step kept while
/// the limit stayed within 10 % above it) took 2,319 steps with 245 factorisations, this ladder
/// 2,336 with 60 and 4 % less time. A finer ladder takes steps closer to the limit (on average
/// 0.975 of it with 0.95, 0.95 with 0.9) but visits twice the rungs: 0.95 with 16 kept for 1,000
/// steps takes 2,276 steps with 34 factorisations (since a Newton failure relinearises only the
/// fibers that failed; 122 with 8 kept before), and is 1 to 2 % slower all the same, as is 0.9
/// with 6 kept for 400 steps (34): on this 2-core machine's shared cache, more than four kept
/// factorisations (1.8 MB each here) cost more in memory traffic than their factorisations (each
/// about one step). The rungs' factorisations hold the masses at the orientations of their time
/// and the K of their fibers' last relinearisation, as one kept for many steps did before.
constexpr double step_ladder_ratio = 0.9;
constexpr std::size_t kept_factorisations = 4;
constexpr std::size_t kept_bytes = std::size_t{256} << 20;
constexpr std::int64_t factorisation_age = 200;
constexpr int max_newton_iterations = 8;
/// The Newton sweep (from 0) at which the iteration is slow: where fibers iterate on their own,
/// each fiber still iterating there is relinearised alone before the next step, else the whole
/// matrix. (Relinearising every fiber that needs a third evaluation instead, sweep 2: 10 times
/// as many fiber relinearisations, fewer sweeps, slower; sweep 1: 100 times, twice as slow.)
constexpr int slow_iteration = 3;
constexpr int max_step_halvings = 6;

/// Angular acceleration I_w^-1 t (inertia: I_w at the body's orientation); zero for bodies
/// that do not turn, the axis component for planar ones.
[[gnu::always_inline]] inline Vec3 angular(const BodyInertia& in, const WorldInertia& inertia,
                                           const Vec3& t) {
  if (in.motion == Motion::free) [[likely]]
    return inertia.solve(t);
  if (!turns(in)) return Vec3::Zero();
  const Vec3 a = inertia.solve(t);
  return a.dot(in.axis) * in.axis;  // planar
}

[[gnu::always_inline]] inline Vec3 momentum(const BodyInertia& in, const WorldInertia& inertia,
                                            const Vec3& w) {
  if (!turns(in)) return Vec3::Zero();
  return inertia.times(w);
}

/// This rank's share of a distributed run (IntegratorSettings::ranks): whole fibers, in
/// contiguous body ranges balanced by body count. Every rank holds the whole state and evaluates
/// the contacts of all bodies; the bond forces, the Newton iteration and the factorisation of
/// the bond matrix are shared out, and each step's corrections are exchanged.
struct Distribution {
  std::shared_ptr<const RankGroup> ranks;  ///< null: one rank
  std::vector<std::size_t> bodies;         ///< rank r: bodies [bodies[r], bodies[r + 1])
  std::vector<std::size_t> entries;        ///< the same, 6 entries per body
  std::size_t first = 0, last = 0;         ///< this rank's bodies
};

Distribution distribute(const MechanicalSystem& system, const State& initial,
                        const IntegratorSettings& settings) {
  Distribution d;
  d.last = system.body_count();
  if (!settings.ranks || settings.ranks->size() < 2) return d;
  const auto runs = chain_runs(system);
  Forces probe;
  ForcePowers none;
  if (runs.empty() || !system.implicit_forces_of(0.0, initial, 0, 0, probe, none))
    throw std::invalid_argument(
        "imex over MPI ranks needs a bond system of fibers (chains of consecutive bodies) whose "
        "forces are evaluated fiber by fiber; this system is not one: run it on one rank");
  d.ranks = settings.ranks;
  d.bodies = balanced_run_partition(runs, d.ranks->size());
  for (const std::size_t b : d.bodies) d.entries.push_back(6 * b);
  d.first = d.bodies[static_cast<std::size_t>(d.ranks->rank())];
  d.last = d.bodies[static_cast<std::size_t>(d.ranks->rank()) + 1];
  return d;
}

std::unique_ptr<SparseLinearSolver> make_backend(const IntegratorSettings& settings,
                                                 const Distribution& d) {
  if (settings.linear_solver == "klu") return nullptr;
  LinearSolverOptions options{settings.linear_solver_options};
  if (d.ranks)
    options.distributed = true, options.first_row = 6 * d.first, options.last_row = 6 * d.last;
  return make_sparse_linear_solver(settings.linear_solver, options);
}

class ImexNewmarkIntegrator final : public Integrator {
 public:
  ImexNewmarkIntegrator(MechanicalSystem& system, const State& initial, double t0,
                        const IntegratorSettings& settings)
      : system_(system),
        inertia_(system.inertia()),
        settings_(settings),
        distribution_(distribute(system, initial, settings)),
        newton_(system, make_backend(settings, distribution_)),
        state_(initial),
        t_(t0),
        sampler_(initial, t0) {
    cap_ = settings.dt ? *settings.dt : settings.max_step.value_or(inf);
    if (!std::isfinite(cap_)) cap_ = 100.0 * system.critical_steps().bond;
    newton_.keep_factorisations(kept_factorisations, kept_bytes);
    ExplicitStepPolicy policy = settings.step_policy;
    policy.ceiling = cap_;
    system.set_explicit_step_policy(policy);
    const std::size_t n = system.body_count();
    inverse_ = inverse_inertia(system.inertia());
    forces_at(t0, state_, bond_, contact_);
    powers_ = LedgerPowers::of(bond_) + LedgerPowers::of(contact_);
    x_base_.resize(n), dtheta_.resize(n), v_base_.resize(n), l_base_.resize(n);
    u_.resize(6 * n), delta_.resize(6 * n);
    length_ = system.length_scale();
    {
      // (an empty range asks whether the system evaluates runs alone)
      Forces probe;
      ForcePowers none;
      by_run_ = newton_.independent_runs().size() > 1 &&
                system.implicit_forces_of(t0, initial, 0, 0, probe, none);
      runs_ = by_run_ ? newton_.independent_runs()
                      : std::vector<std::pair<std::size_t, std::size_t>>{{0, n}};
      if (distributed()) {
        // This rank's fibers: each its own run (block-tridiagonal solve), or one run of them all
        // that the back-end solves together with the other ranks' (collective_).
        const std::size_t first = distribution_.first, last = distribution_.last;
        newton_.set_owned(first, last);
        by_run_ = true;
        collective_ = settings.linear_solver != "klu";
        if (collective_) {
          runs_ = {{first, last}};
        } else {
          std::erase_if(runs_, [&](const auto& r) { return r.first < first || r.second > last; });
        }
      }
      trial_bond_.reset(n);  // a run's evaluation writes only its own entries
      run_norm_.assign(runs_.size(), 0.0);
      run_powers_.assign(runs_.size(), ForcePowers{});
    }
    // Bonds join the explicit part in any step within the explicit method's own stable step
    // (integrator.safety of the smallest critical step, as `explicit` takes).
    if (settings.implicit_bonds == ImplicitBonds::automatic)
      explicit_bond_step_ = settings.safety * system.critical_steps().min();
    newton_floor_ = 1e-12 * length_;
  }

  std::string name() const override { return "imex"; }
  double time() const override { return sampler_.t_output; }
  const State& state() const override { return sampler_.output; }
  EnergyLedger ledger() const override { return sampler_.ledger_output; }

  SolverStats stats() const override {
    SolverStats s = stats_;
    s.jacobian_evaluations = newton_.linearisations();
    s.run_linearisations = newton_.run_linearisations();
    s.linear_setups = newton_.factorisations();
    s.linear_iterations = newton_.linear_iterations();
    s.linear_failures = newton_.linear_failures();
    s.rhs_evaluations = stats_.rhs_evaluations + newton_.force_evaluations();
    s.current_order = 2;
    return s;
  }

  IntegratorSnapshot snapshot() const override {
    return {name(),
            t_,
            state_,
            ledger_,
            sampler_.t_output,
            sampler_.output,
            sampler_.ledger_output,
            {bond_, contact_}};
  }

  /// The Newton matrix is rebuilt at the first step (a fresh linearisation, as at the start).
  void restore(const IntegratorSnapshot& s) override {
    check_snapshot(s, name(), state_.size(), 2);
    t_ = s.t;
    state_ = s.state;
    ledger_ = s.ledger;
    bond_ = s.forces[0];
    contact_ = s.forces[1];
    powers_ = LedgerPowers::of(bond_) + LedgerPowers::of(contact_);
    sampler_.t_output = s.output_t;
    sampler_.output = s.output_state;
    sampler_.ledger_output = s.output_ledger;
  }

  void advance_to(double t_out) override {
    advance_one_step_method(
        t_out, cap_, system_, state_, t_, ledger_, sampler_, stats_,
        [this] { return accelerations(); },
        [this](double h) { step(bonds_explicit(h) ? h : choose_step(h)); });
  }

 private:
  /// Bond (implicit) and contact (explicit) forces at (t, s), projected onto the allowed motions.
  void forces_at(double t, const State& s, Forces& bond, Forces& contact) {
    system_.implicit_forces(t, s, bond);
    contact.reset(s.size());
    if (system_.has_explicit_forces()) system_.explicit_forces(t, s, contact);
    stats_.rhs_evaluations += 1;
    const auto& inertia = system_.inertia();
    for (std::size_t i = 0; i < s.size(); ++i) {
      constrain(inertia[i], bond.force[i], bond.torque[i]);
      constrain(inertia[i], contact.force[i], contact.torque[i]);
    }
  }

  /// Linear accelerations at state_ (for the dense output).
  std::vector<Vec3> accelerations() const {
    const auto& inertia = system_.inertia();
    std::vector<Vec3> a(state_.size());
    for (std::size_t i = 0; i < state_.size(); ++i)
      a[i] = inertia[i].motion == Motion::fixed
                 ? Vec3::Zero()
                 : Vec3((bond_.force[i] + contact_.force[i]) / inertia[i].mass);
    return a;
  }

  /// Whether a step of h takes the bonds explicitly: within the stable step of velocity Verlet
  /// for the bonds, where the implicit solve would buy nothing (the contacts limit the step).
  bool bonds_explicit(double h) const { return h <= explicit_bond_step_; }

  /// The step to take under `limit`: the cap itself, or the largest rung of the step ladder at
  /// or below the limit.
  double choose_step(double limit) const {
    if (limit >= cap_) return cap_;
    if (!std::isfinite(cap_) || !(limit > 0.0)) return limit;  // (no ladder to anchor)
    const double k = std::ceil(std::log(limit / cap_) / std::log(step_ladder_ratio));
    double h = cap_ * std::pow(step_ladder_ratio, k);
    while (h > limit) h *= step_ladder_ratio;  // (round-off of the logarithms)
    return h;
  }

  void step(double h) {
    if (distributed()) {
      // Every rank holds the same state, so every rank chose the same step; a rank that did
      // not (a state that drifted apart) would leave the others waiting in the next exchange.
      std::array<double, 2> v{h, -h};
      distribution_.ranks->max(v);
      if (v[0] != -v[1])
        throw IntegrationError(
            fmt::format("imex: the MPI ranks disagree on the step at t = {:.9g} s ({:.9g} s to "
                        "{:.9g} s): their states have drifted apart",
                        t_, -v[1], v[0]),
            t_);
    }
    for (int halving = 0;; ++halving) {
      std::string failure;
      try {
        if (try_step(h)) return;
        failure = "the implicit bond solve did not converge";
      } catch (const RecoverableEvaluationError& e) {
        failure = e.what();
      } catch (const LinearSolverError& e) {
        throw IntegrationError(fmt::format("imex: {} at t = {:.9g} s", e.what(), t_), t_);
      }
      ++stats_.failed_steps;
      if (halving == max_step_halvings)
        throw IntegrationError(
            fmt::format("imex: {} at t = {:.9g} s, even at step {:.3g} s ({} halvings)", failure,
                        t_, h, max_step_halvings),
            t_);
      h *= 0.5;
    }
  }

  /// Relinearises the whole bond system about the trial state of the corrections u_ of a step
  /// of h, forgets the kept factorisations and factorises afresh.
  void relinearise_whole(double h) {
    trial_state(h);
    newton_.linearise(t_ + h, trial_);
    newton_.forget_factorisations();
    newton_.factorise(state_, 0.5 * h, 0.25 * h * h, h, stats_.steps);
    h_factorised_ = h;
    rate_ = 1.0;
    linearised_ = true;
    need_linearisation_ = false;
    fresh_ = true;
  }

  /// Relinearises and refactorises the slow runs of the last step alone, about the trial state
  /// of the predictor of a step of h (factorised already): one fiber that converged slowly
  /// (4 or more evaluations) no longer relinearises all 300 of a bed (57 relinearisations of the
  /// whole colliding bed at E_b = 1e10 took 7 % of the run). Where the matrix cannot do one run
  /// alone, everything is relinearised, as before.
  void relinearise_slow_runs(double h) {
    if (!relinearise_runs_about_predictor(h, slow_runs_)) relinearise_whole(h);
  }

  /// The predictor's corrections u = h^2/4 (F^b_n/m, a^b_n) of body i, into u_.
  void predictor_correction(double h2, std::size_t i) {
    const BodyInertia& in = inertia_[i];
    const WorldInertia r(state_.q[i], in.moments, inverse_[i]);
    const Vec3 ab =
        in.motion == Motion::fixed ? Vec3::Zero() : Vec3(inverse_[i].mass * bond_.force[i]);
    const Vec3 alb = angular(in, r, bond_.torque[i]);
    for (int k = 0; k < 3; ++k) u_[6 * i + k] = h2 * ab[k], u_[6 * i + 3 + k] = h2 * alb[k];
  }

  /// Runs `runs` back at the predictor of a step of h (factorised already: its corrections and
  /// trial state), each relinearised and refactorised alone about it; false where the matrix
  /// cannot do one run alone (the caller then relinearises everything).
  bool relinearise_runs_about_predictor(double h, const std::vector<std::size_t>& runs) {
    const double two_over_h = 2.0 / h, h2 = 0.25 * h * h;
    for (const std::size_t g : runs) {
      const auto [first, last] = runs_[g];
      for (std::size_t i = first; i < last; ++i) predictor_correction(h2, i);
      for (std::size_t i = first; i < last; ++i) trial_body(two_over_h, i, false);
      if (!newton_.relinearise_run(t_ + h, trial_, first, last, 0.5 * h, h2)) return false;
    }
    return true;
  }

  /// I_w of body i at trial_.q (formed where it is used: cheaper than keeping it).
  WorldInertia trial_inertia(std::size_t i) const {
    return WorldInertia(trial_.q[i], inertia_[i].moments, inverse_[i]);
  }

  /// Builds the trial state of corrections u_ (see the header) of body i into trial_. The
  /// Newton iterates' orientations are unit to round-off (exp of a small rotation times a unit
  /// quaternion); the accepted one is normalised.
  /// (two_over_h: 2 / h of the step, formed once per sweep)
  void trial_body(double two_over_h, std::size_t i, bool normalise) {
    const BodyInertia& in = inertia_[i];
    const Vec3 ux(u_[6 * i], u_[6 * i + 1], u_[6 * i + 2]);
    const Vec3 ut(u_[6 * i + 3], u_[6 * i + 4], u_[6 * i + 5]);
    trial_.x[i] = x_base_[i] + ux;
    trial_.v[i] = v_base_[i] + two_over_h * ux;
    if (!turns(in)) {
      trial_.q[i] = state_.q[i];
      trial_.w[i] = state_.w[i];
      return;
    }
    trial_.q[i] = turned(state_.q[i], dtheta_[i] + ut);
    if (normalise) trial_.q[i] = unit(trial_.q[i]);
    trial_.w[i] = angular(in, trial_inertia(i), l_base_[i]) + two_over_h * ut;
  }
  void trial_state(double h, bool normalise = false) {
    const std::size_t n = state_.size();
    const double two_over_h = 2.0 / h;
#pragma omp parallel for schedule(static) if (n > 512)
    for (std::size_t i = 0; i < n; ++i) trial_body(two_over_h, i, normalise);
  }

  /// The residual of body i at trial_ with the bond forces trial_bond_ (projected here), as
  /// -(M u - h^2/4 F^b) in delta_; returns the body's largest correction, or -1 where its force
  /// is not finite.
  [[gnu::always_inline]] double residual(double h2, std::size_t i) {
    const BodyInertia& in = inertia_[i];
    const Vec3 ux(u_[6 * i], u_[6 * i + 1], u_[6 * i + 2]);
    const Vec3 ut(u_[6 * i + 3], u_[6 * i + 4], u_[6 * i + 5]);
    if (in.motion == Motion::free) [[likely]] {
      // (no projection: element by element, where GCC built the projected vectors on the
      // stack and read them back in wider loads than it stored them with, a stall perf showed)
      const Vec3& f = trial_bond_.force[i];
      const Vec3& t = trial_bond_.torque[i];
      if (!f.allFinite() || !t.allFinite()) return -1.0;
      const Vec3 l = momentum(in, trial_inertia(i), ut);
      double* d = &delta_[6 * i];
      for (int k = 0; k < 3; ++k) d[k] = h2 * f[k] - in.mass * ux[k];
      for (int k = 0; k < 3; ++k) d[3 + k] = h2 * t[k] - l[k];
      return std::max(ux.lpNorm<Eigen::Infinity>(), length_ * ut.lpNorm<Eigen::Infinity>());
    }
    return constrained_residual(h2, i);
  }
  /// residual() of a body that is not free (out of line: rare, and its projections would
  /// otherwise give the free bodies' path a large stack frame).
  [[gnu::noinline]] double constrained_residual(double h2, std::size_t i) {
    const BodyInertia& in = inertia_[i];
    const Vec3 ux(u_[6 * i], u_[6 * i + 1], u_[6 * i + 2]);
    const Vec3 ut(u_[6 * i + 3], u_[6 * i + 4], u_[6 * i + 5]);
    Vec3 f = trial_bond_.force[i], t = trial_bond_.torque[i];
    if (!f.allFinite() || !t.allFinite()) return -1.0;
    constrain(in, f, t);
    trial_bond_.force[i] = f, trial_bond_.torque[i] = t;
    Vec3 rx = Vec3::Zero(), rt = Vec3::Zero();
    if (in.motion != Motion::fixed) {
      rx = in.mass * ux - h2 * f;
      rt = momentum(in, trial_inertia(i), ut) - h2 * t;
    }
    constrain(in, rx, rt);
    for (int k = 0; k < 3; ++k) delta_[6 * i + k] = -rx[k], delta_[6 * i + 3 + k] = -rt[k];
    return std::max(ux.lpNorm<Eigen::Infinity>(), length_ * ut.lpNorm<Eigen::Infinity>());
  }

  /// Adds the solved correction of body i to u_; returns its weighted size.
  double correct(std::size_t i) {
    using Vec6 = Eigen::Matrix<double, 6, 1>;
    const Eigen::Map<const Vec6> d(&delta_[6 * i]);
    Eigen::Map<Vec6>(&u_[6 * i]) += d;
    return std::max(d.head<3>().cwiseAbs().maxCoeff(), length_ * d.tail<3>().cwiseAbs().maxCoeff());
  }

  /// The first half of a modified-Newton iteration of run g (runs_): the trial state of its
  /// corrections, the bond forces there and the residual (in delta_); records the run's largest
  /// correction and its powers. Returns the first body with a non-finite force, or -1 (the run
  /// then stays as it was). A run of all bodies (by_run_ false) runs its loops in parallel; the
  /// runs of fibers are each one thread's work.
  std::ptrdiff_t evaluate_run(double h, std::size_t g) {
    const auto [first, last] = runs_[g];
    const double h2 = 0.25 * h * h;
    double largest = 0.0;
    std::ptrdiff_t non_finite = -1;
    if (by_run_) {
      newton_.prefetch_run(first, last);  // (read by the solve after this evaluation)
      const double two_over_h = 2.0 / h;
      for (std::size_t i = first; i < last; ++i) trial_body(two_over_h, i, false);
      system_.implicit_forces_of(t_ + h, trial_, first, last, trial_bond_, run_powers_[g]);
      for (std::size_t i = first; i < last; ++i) {
        const double l = residual(h2, i);
        if (l < 0.0) return static_cast<std::ptrdiff_t>(i);
        largest = std::max(largest, l);
      }
    } else {
      const auto n = static_cast<std::ptrdiff_t>(last);
      trial_state(h);
      system_.implicit_forces(t_ + h, trial_, trial_bond_);
      run_powers_[g] = {trial_bond_.dissipation_power, trial_bond_.bond_dissipation_power,
                        trial_bond_.external_power};
#pragma omp parallel for schedule(static) reduction(max : largest, non_finite) if (n > 512)
      for (std::ptrdiff_t i = 0; i < n; ++i) {
        const double l = residual(h2, static_cast<std::size_t>(i));
        if (l < 0.0) non_finite = std::max(non_finite, i);
        largest = std::max(largest, l);
      }
      if (non_finite >= 0) return non_finite;
    }
    run_largest_[g] = largest;
    return -1;
  }

  /// The second half: the solve of run g's residual and its correction; records the run's
  /// correction norm. (Collective where collective_ is: every rank calls it.)
  void correct_run(std::size_t g) {
    const auto [first, last] = runs_[g];
    double norm = 0.0;
    if (by_run_) {
      newton_.solve_run(delta_, first, last);
      for (std::size_t i = first; i < last; ++i) norm = std::max(norm, correct(i));
    } else {
      const auto n = static_cast<std::ptrdiff_t>(last);
      newton_.solve(delta_);
#pragma omp parallel for schedule(static) reduction(max : norm) if (n > 512)
      for (std::ptrdiff_t i = 0; i < n; ++i)
        norm = std::max(norm, correct(static_cast<std::size_t>(i)));
    }
    run_norm_[g] = norm;
  }

  /// One modified-Newton iteration of the active runs: returns the first body with a
  /// non-finite force, or -1. A distributed run agrees on the outcome over the ranks: a failure
  /// on any rank (a non-finite force, an exception) is thrown on every rank, recoverable
  /// (RecoverableEvaluationError) where it was so on every rank that had one.
  std::ptrdiff_t iterate_active_runs(double h) {
    const auto count = static_cast<std::ptrdiff_t>(active_.size());
    std::ptrdiff_t non_finite = -1;
    std::exception_ptr error;
    const auto capture = [&] {
#pragma omp critical(imex_run_error)
      if (!error) error = std::current_exception();
    };
    if (collective_) {
      // The one run of this rank's bodies: the solve is collective, so the ranks agree on the
      // evaluation first (a rank that stopped before the solve would leave the others in it).
      try {
        non_finite = evaluate_run(h, active_[0]);
      } catch (...) {
        capture();
      }
      agree_on(error, non_finite);
      if (non_finite < 0) correct_run(active_[0]);
      return non_finite;
    }
    if (count == 1 && !distributed()) {
      // (the run of all bodies: its solve may throw, and no exception may leave a parallel
      // region, even a serial one)
      return iterate_run(h, active_[0]);
    }
#pragma omp parallel for schedule(dynamic, 4) reduction(max : non_finite) if (count > 16)
    for (std::ptrdiff_t k = 0; k < count; ++k) {
      try {
        non_finite = std::max(non_finite, iterate_run(h, active_[k]));
      } catch (...) {
        capture();
      }
    }
    if (distributed()) {
      agree_on(error, non_finite);
    } else if (error) {
      std::rethrow_exception(error);
    }
    return non_finite;
  }

  std::ptrdiff_t iterate_run(double h, std::size_t g) {
    const std::ptrdiff_t non_finite = evaluate_run(h, g);
    if (non_finite < 0) correct_run(g);
    return non_finite;
  }

  /// A distributed run's agreement on a failure: the largest non-finite body of all ranks, and
  /// an exception of any rank thrown on all (see iterate_active_runs). One rank: rethrows.
  void agree_on(const std::exception_ptr& error, std::ptrdiff_t& non_finite) const {
    double severity = 0.0;
    if (error) {
      try {
        std::rethrow_exception(error);
      } catch (const RecoverableEvaluationError&) {
        severity = 1.0;
      } catch (...) {
        severity = 2.0;
      }
    }
    if (distributed()) {
      std::array<double, 2> v{severity, static_cast<double>(non_finite)};
      distribution_.ranks->max(v);
      severity = v[0];
      non_finite = static_cast<std::ptrdiff_t>(v[1]);
    }
    if (error) std::rethrow_exception(error);
    if (severity >= 2.0) throw LinearSolverError("the bond solve failed on another MPI rank");
    if (severity >= 1.0)
      throw RecoverableEvaluationError("the bond evaluation failed on another MPI rank");
  }

  bool distributed() const {
    return distribution_.ranks != nullptr;
  }

  /// A distributed run's bond forces of this rank's bodies (trial_bond_, from
  /// implicit_forces_of) and their powers p, to every rank: p becomes the sum over the ranks.
  void share_bond_forces(ForcePowers& p) {
    const std::size_t n = state_.size();
    exchange_.resize(6 * n);
    for (std::size_t i = distribution_.first; i < distribution_.last; ++i)
      for (int k = 0; k < 3; ++k) {
        exchange_[6 * i + k] = trial_bond_.force[i][k];
        exchange_[6 * i + 3 + k] = trial_bond_.torque[i][k];
      }
    distribution_.ranks->share(exchange_, distribution_.entries);
    for (std::size_t i = 0; i < n; ++i)
      for (int k = 0; k < 3; ++k) {
        trial_bond_.force[i][k] = exchange_[6 * i + k];
        trial_bond_.torque[i][k] = exchange_[6 * i + 3 + k];
      }
    sum_over_ranks(p);
  }

  void sum_over_ranks(ForcePowers& p) const {
    if (!distributed()) return;
    std::array<double, 3> v{p.dissipation, p.bond_dissipation, p.external};
    distribution_.ranks->sum(v);
    p = {v[0], v[1], v[2]};
  }

  bool try_step(double h) {
    const auto& inertia = system_.inertia();
    const std::size_t n = state_.size();
    const double h2 = 0.25 * h * h;
    if (trial_.size() != n) trial_ = state_;  // (every entry is written by trial_state)
      // Predictor: everything explicit, the bond acceleration at n+1 taken as the one at n.
#pragma omp parallel for schedule(static) if (n > 512)
    for (std::size_t i = 0; i < n; ++i) {
      const BodyInertia& in = inertia[i];
      const WorldInertia r(state_.q[i], in.moments, inverse_[i]);
      const Vec3 l = momentum(in, r, state_.w[i]);
      const Vec3 ab =
          in.motion == Motion::fixed ? Vec3::Zero() : Vec3(inverse_[i].mass * bond_.force[i]);
      const Vec3 ac =
          in.motion == Motion::fixed ? Vec3::Zero() : Vec3(inverse_[i].mass * contact_.force[i]);
      const Vec3 alb = angular(in, r, bond_.torque[i]);
      const Vec3 alc = angular(in, r, contact_.torque[i] - state_.w[i].cross(l));
      x_base_[i] = state_.x[i] + (h * state_.v[i] + 0.5 * h * h * ac + h2 * ab);
      dtheta_[i] = h * state_.w[i] + 0.5 * h * h * alc + h2 * alb;
      v_base_[i] = state_.v[i] + 0.5 * h * ab + h * ac;
      l_base_[i] = l + 0.5 * h * bond_.torque[i] + h * contact_.torque[i];
      for (int k = 0; k < 3; ++k) u_[6 * i + k] = h2 * ab[k], u_[6 * i + 3 + k] = h2 * alb[k];
      if (in.motion == Motion::fixed)
        x_base_[i] = state_.x[i], dtheta_[i].setZero(), v_base_[i].setZero();
    }
    const bool explicit_bonds = bonds_explicit(h);
    if (explicit_bonds) {
      // Every force explicit (Newmark beta = 0 throughout: velocity Verlet): the predictor's
      // corrections u = h^2/4 (F^b_n/m, a^b_n) are the step, and the bond forces at n+1 are
      // evaluated there, at the predicted velocities, as velocity Verlet takes them.
      trial_state(h, true);
      if (distributed()) {
        ForcePowers p;
        std::exception_ptr error;
        std::ptrdiff_t none = -1;
        try {
          system_.implicit_forces_of(t_ + h, trial_, distribution_.first, distribution_.last,
                                     trial_bond_, p);
        } catch (...) {
          error = std::current_exception();
        }
        agree_on(error, none);
        share_bond_forces(p);
        trial_bond_.dissipation_power = p.dissipation;
        trial_bond_.bond_dissipation_power = p.bond_dissipation;
        trial_bond_.external_power = p.external;
      } else {
        system_.implicit_forces(t_ + h, trial_, trial_bond_);
      }
      ++stats_.rhs_evaluations;
      ++stats_.explicit_bond_steps;
      std::ptrdiff_t non_finite = -1;
#pragma omp parallel for schedule(static) reduction(max : non_finite) if (n > 512)
      for (std::size_t i = 0; i < n; ++i) {
        if (!trial_bond_.force[i].allFinite() || !trial_bond_.torque[i].allFinite())
          non_finite = static_cast<std::ptrdiff_t>(i);
        constrain(inertia[i], trial_bond_.force[i], trial_bond_.torque[i]);
      }
      if (non_finite >= 0)
        throw RecoverableEvaluationError(
            fmt::format("non-finite bond force on body {}", non_finite));
      return finish_step(h, true);
    }
    const bool relinearise_all = need_linearisation_ || !linearised_;
    if (relinearise_all) {
      relinearise_whole(h);
    } else if (h != h_factorised_) {
      if (!newton_.select_factorisation(h, stats_.steps - factorisation_age))
        newton_.factorise(state_, 0.5 * h, h2, h, stats_.steps);
      h_factorised_ = h;
    }
    if (!relinearise_all && !slow_runs_.empty()) relinearise_slow_runs(h);
    slow_runs_.clear();
    bool converged = false;
    const std::size_t runs = runs_.size();
    retry_.clear();
    for (int attempt = 0; attempt < 2 && !converged; ++attempt) {
      // Every run iterates until its own correction passes the test; a run that has passed
      // keeps its corrections and is not evaluated again (contacts are explicit, so the bond
      // system of one fiber does not couple to any other: each run's iteration is its own).
      if (attempt > 0 && !retry_.empty()) {
        // (the retry of the runs that did not converge: the others keep their corrections,
        // largest corrections and powers)
        active_ = retry_;
        for (const std::size_t g : active_) run_previous_[g] = inf, run_largest_[g] = 0.0;
      } else {
        active_.resize(runs);
        for (std::size_t g = 0; g < runs; ++g) active_[g] = g;
        run_previous_.assign(runs, inf);
        run_largest_.assign(runs, 0.0);
      }
      slow_runs_.clear();
      for (int it = 0; it < max_newton_iterations; ++it) {
        // (the runs that need a fourth evaluation: relinearised before the next step)
        if (it == slow_iteration) slow_runs_.assign(active_.begin(), active_.end());
        ++stats_.rhs_evaluations;
        ++stats_.newton_iterations;
        double active = static_cast<double>(active_.size());
        const std::ptrdiff_t non_finite = iterate_active_runs(h);
        if (non_finite >= 0)
          throw RecoverableEvaluationError(
              fmt::format("non-finite bond force on body {}", non_finite));
        double largest = 0.0, ratio = 0.0;
        for (std::size_t g = 0; g < runs; ++g) largest = std::max(largest, run_largest_[g]);
        // Convergence rate of the modified Newton iteration, kept across steps (as CVODE's
        // crate): the error left after a correction is about rate * |correction|.
        if (it > 0 && !collective_)
          for (const std::size_t g : active_)
            ratio = std::max(ratio, run_norm_[g] / run_previous_[g]);
        if (distributed()) {
          // Over all ranks: the largest correction, the rate, and (collective_) the norm of the
          // one run that all ranks solve together.
          std::array<double, 3> v{largest, ratio, collective_ ? run_norm_[0] : 0.0};
          distribution_.ranks->max(v);
          largest = v[0], ratio = v[1];
          if (collective_) run_norm_[0] = v[2];
        }
        if (it > 0) {
          if (collective_) ratio = run_norm_[0] / run_previous_[0];
          rate_ = std::max(0.3 * rate_, ratio);
        }
        // Converged: the error left is below rtol of the largest correction of all bodies (the
        // bond acceleration to rtol), or below round-off of the positions. The first correction
        // is taken at its face value: the rate carried over from earlier steps (where the
        // matrix may have been fresher and the contacts elsewhere) let a first correction ten
        // times too large pass, and settling beds created energy until they blew up (30 fibers,
        // AR 7, E_b = 7.9e9 Pa, contact_fraction 0.05: 0.15 J from 2e-4 J at t = 0.14 s). The
        // cost: a second iteration of every run whose bond forces change much within the step (9 %
        // of the fibers' steps on the colliding bed at E_b = 1e10); a floor of 0.25 on the
        // carried-over rate was as slow.
        const double rate = it == 0 ? 1.0 : std::min(1.0, rate_);
        const double tolerance = settings_.rtol * largest + newton_floor_;
        bool diverging = false;
        std::size_t kept = 0;
        for (const std::size_t g : active_) {
          const double norm = run_norm_[g];
          if (!(norm * rate <= tolerance)) {
            diverging = diverging || !std::isfinite(norm) || (it > 1 && norm > run_previous_[g]);
            run_previous_[g] = norm;
            active_[kept++] = g;
          }
        }
        active_.resize(kept);
        double still = static_cast<double>(kept);
        if (distributed() && !collective_) {
          // (each rank's own runs; the iteration goes on while any rank has one)
          std::array<double, 3> v{active, still, diverging ? 1.0 : 0.0};
          distribution_.ranks->sum(v);
          active = v[0], still = v[1], diverging = v[2] > 0.0;
        }
        stats_.newton_run_iterations += static_cast<std::int64_t>(active);
        if (still == 0.0) {
          converged = true;
          // Slow: relinearise before the next step, only the slow runs where they are fibers
          // of their own (their bond systems couple to no other; relinearise_slow_runs()).
          if (it >= slow_iteration && (!by_run_ || collective_)) need_linearisation_ = true;
          if (need_linearisation_) slow_runs_.clear();
          break;
        }
        if (diverging) break;
      }
      if (converged) break;
      ++stats_.newton_failures;
      if (fresh_) {
        // A fresh linearisation did not help: the caller shortens the step, and the next try
        // linearises again about its own predictor.
        fresh_ = false;
        need_linearisation_ = true;
        return false;
      }
      // Relinearise about the predictor (not about a diverged iterate) and try again from it:
      // where fibers iterate on their own, only the fibers that did not converge, each
      // relinearised alone (the others keep their solution, and the kept factorisations of the
      // step ladder stay; a kept one that has grown stale in a few fibers no longer costs all of
      // them), else everything.
      retry_.clear();
      if (by_run_ && !distributed() && relinearise_runs_about_predictor(h, active_)) {
        retry_ = active_;
        rate_ = 1.0;
        fresh_ = true;
      }
      if (retry_.empty()) {
        for (std::size_t i = 0; i < n; ++i) predictor_correction(h2, i);
        relinearise_whole(h);
      }
    }
    if (!converged) return false;
    fresh_ = false;
    // The bond powers of the last evaluation of every run (within the Newton tolerance).
    ForcePowers powers;
    for (const ForcePowers& p : run_powers_) {
      powers.dissipation += p.dissipation;
      powers.bond_dissipation += p.bond_dissipation;
      powers.external += p.external;
    }
    if (distributed()) {
      // Every rank's corrections of its own bodies, to all: each rank then holds the new state.
      sum_over_ranks(powers);
      distribution_.ranks->share(u_, distribution_.entries);
    }
    trial_bond_.dissipation_power = powers.dissipation;
    trial_bond_.bond_dissipation_power = powers.bond_dissipation;
    trial_bond_.external_power = powers.external;
    trial_state(h, true);
    return finish_step(h, false);
  }

  /// Closes a step whose implicit part is in trial_ (positions, and velocities before the
  /// contact kick) and trial_bond_ (the bond forces evaluated there; explicit_bonds: the step's
  /// bond forces at n+1, else replaced by the Newmark-consistent ones from the corrections):
  /// the contacts at the new positions and predicted velocities, the velocity update, accept.
  bool finish_step(double h, bool explicit_bonds) {
    const auto& inertia = system_.inertia();
    const std::size_t n = state_.size();
    trial_contact_.reset(n);
    if (system_.has_explicit_forces()) system_.explicit_forces(t_ + h, trial_, trial_contact_);
    ++stats_.rhs_evaluations;
    std::ptrdiff_t non_finite = -1;
    const double inverse_h2 = 4.0 / (h * h);
#pragma omp parallel for schedule(static) reduction(max : non_finite) if (n > 512)
    for (std::size_t i = 0; i < n; ++i) {
      const BodyInertia& in = inertia[i];
      constrain(in, trial_contact_.force[i], trial_contact_.torque[i]);
      if (!trial_contact_.force[i].allFinite() || !trial_contact_.torque[i].allFinite())
        non_finite = static_cast<std::ptrdiff_t>(i);
      if (in.motion == Motion::fixed) {
        if (!explicit_bonds) trial_bond_.force[i].setZero(), trial_bond_.torque[i].setZero();
        continue;
      }
      const WorldInertia r = trial_inertia(i);
      Vec3 ut_momentum = Vec3::Zero();  // I_w u_theta (0 for bodies that do not turn)
      if (!explicit_bonds) {
        // The Newmark-consistent bond forces at n+1, from the corrections.
        const Vec3 ux(u_[6 * i], u_[6 * i + 1], u_[6 * i + 2]);
        const Vec3 ut(u_[6 * i + 3], u_[6 * i + 4], u_[6 * i + 5]);
        ut_momentum = momentum(in, r, ut);
        trial_bond_.force[i] = (in.mass * inverse_h2) * ux;
        trial_bond_.torque[i] = inverse_h2 * ut_momentum;
      }
      // trial_.v holds the bond kick of the corrections, (2/h) u = h/2 F^b/m with the predicted
      // F^b_n where the bonds are explicit: that one is replaced by the evaluated F^b_{n+1}.
      Vec3 df = trial_contact_.force[i] - contact_.force[i];
      if (explicit_bonds) df += trial_bond_.force[i] - bond_.force[i];
      trial_.v[i] += (0.5 * h * inverse_[i].mass) * df;
      if (in.motion == Motion::along_axis) continue;
      Vec3 l = l_base_[i] + 0.5 * h * (trial_contact_.torque[i] - contact_.torque[i]);
      if (explicit_bonds) {
        l += 0.5 * h * trial_bond_.torque[i];
      } else {
        l += (2.0 / h) * ut_momentum;
      }
      trial_.w[i] = angular(in, r, l);
    }
    if (non_finite >= 0)
      throw RecoverableEvaluationError(
          fmt::format("non-finite contact force on body {}", non_finite));
    // Accept.
    const LedgerPowers powers = LedgerPowers::of(trial_bond_) + LedgerPowers::of(trial_contact_);
    ledger_.add_step(h, powers_, powers);
    powers_ = powers;
    // The Newmark bond forces carry no power bookkeeping: keep the evaluated ones' (last
    // iterate, within the Newton tolerance).
    std::swap(state_, trial_);
    std::swap(bond_, trial_bond_);
    std::swap(contact_, trial_contact_);
    t_ += h;
    if (system_.has_explicit_forces()) system_.commit_explicit_step(t_, h, state_);
    ++stats_.steps;
    ++stats_.explicit_substeps;
    stats_.last_step = h;
    stats_.min_step = stats_.min_step > 0.0 ? std::min(stats_.min_step, h) : h;
    stats_.max_step = std::max(stats_.max_step, h);
    return true;
  }

  MechanicalSystem& system_;
  const std::vector<BodyInertia>& inertia_;  ///< system_.inertia(), read per body in every sweep
  IntegratorSettings settings_;
  Distribution distribution_;
  BondNewtonMatrix newton_;
  State state_, trial_;
  double t_;
  StepSampler sampler_;  ///< the last step's start and the output sample
  Forces bond_, contact_, trial_bond_, trial_contact_;
  /// The predictor's parts of the step (try_step): x_n + the explicit displacement, the
  /// explicit rotation, v and L with the kicks known at n.
  std::vector<Vec3> x_base_, dtheta_, v_base_, l_base_;
  std::vector<InverseInertia> inverse_;  ///< of system_.inertia()
  std::vector<double> u_, delta_;
  double cap_ = inf;
  double h_factorised_ = 0.0;
  bool linearised_ = false, need_linearisation_ = false, fresh_ = false;
  double rate_ = 1.0;    ///< estimated convergence rate of the Newton iteration
  double length_ = 1.0;  ///< m, system length scale (weights rotations in the Newton test)
  double newton_floor_ = 0.0;
  /// Independent runs of bodies for the Newton iteration: the matrix's (one per fiber) where the
  /// system evaluates a run's forces alone (by_run_), else one run of all bodies.
  std::vector<std::pair<std::size_t, std::size_t>> runs_;
  bool by_run_ = false;
  /// Distributed with a back-end: the one run of this rank's bodies solves collectively, so
  /// every rank iterates until all have converged (the norms are the largest over the ranks).
  bool collective_ = false;
  std::vector<double> exchange_;        ///< a distributed run's forces, 6 per body
  std::vector<std::size_t> active_;     ///< runs still iterating
  std::vector<std::size_t> retry_;      ///< runs retried alone after a Newton failure
  std::vector<std::size_t> slow_runs_;  ///< runs of the last step that reached slow_iteration
  std::vector<double> run_norm_, run_previous_, run_largest_;
  std::vector<ForcePowers> run_powers_;
  /// s: steps up to this take the bonds explicitly (0: never, integrator.implicit_bonds)
  double explicit_bond_step_ = 0.0;
  EnergyLedger ledger_;
  LedgerPowers powers_;  ///< at state_
  SolverStats stats_;
};

}  // namespace

std::unique_ptr<Integrator> make_imex_integrator(MechanicalSystem& system, const State& initial,
                                                 double t0, const IntegratorSettings& settings) {
  return std::make_unique<ImexNewmarkIntegrator>(system, initial, t0, settings);
}

}  // namespace fiberdem
