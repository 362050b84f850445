#include "sundials_integrator.hpp"

#include "integrators/analytic_jacobian.hpp"
#include "integrators/sundials_linear_solver.hpp"

#include <fmt/format.h>
#include <sunlinsol/sunlinsol_klu.h>
#include <sunmatrix/sunmatrix_sparse.h>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <memory>

namespace fiberdem {

SundialsContext::SundialsContext() {
  if (SUNContext_Create(nullptr, &ctx_) != 0) throw std::runtime_error("SUNContext_Create failed");
}
SundialsContext::~SundialsContext() {
  SUNContext_Free(&ctx_);
}

void check_sundials(int flag, const char* call, FlagNameFn flag_name, double t) {
  if (flag >= 0) return;  // the name is malloc'ed: ask only on failure, and free it
  const std::unique_ptr<char, void (*)(void*)> name(flag_name(flag), std::free);
  throw IntegrationError(
      fmt::format("{} failed with {} ({}) at t = {:.9g} s", call, name ? name.get() : "?", flag, t),
      t);
}

SundialsIntegrator::SundialsIntegrator(MechanicalSystem& system, const State& initial, double t0,
                                       const IntegratorSettings& settings)
    : system_(system),
      settings_(settings),
      tolerances_(resolve_tolerances(settings, system)),
      ode_(system),
      pattern_(system.body_count(), system.implicit_coupling()),
      analytic_(ode_, pattern_),
      state_(initial),
      t_(t0) {
  const auto n = static_cast<sunindextype>(ode_.size());
  y_.reset(N_VNew_Serial(n, ctx_));
  ode_.pack(initial, N_VGetArrayPointer(y_.get()));
  matrix_.reset(SUNSparseMatrix(n, n, pattern_.nonzeros(), CSC_MAT, ctx_));
  pattern_.write_pattern(SUNSparseMatrix_IndexPointers(matrix_.get()),
                         SUNSparseMatrix_IndexValues(matrix_.get()));
  if (settings.linear_solver == "klu") {
    linear_solver_.reset(SUNLinSol_KLU(y_.get(), matrix_.get(), ctx_));
    if (!linear_solver_) throw std::runtime_error("SUNLinSol_KLU failed");
  } else {
    backend_ = make_sparse_linear_solver(settings.linear_solver, {settings.linear_solver_options});
    linear_solver_.reset(make_sundials_linear_solver(
        *backend_, ctx_, [this](const std::string& message) { callback_error_ = message; }));
  }
  const std::vector<double> atol = tolerance_vector(system.body_count(), tolerances_);
  typical_.resize(atol.size());
  for (std::size_t i = 0; i < atol.size(); ++i) typical_[i] = atol[i] / settings.rtol;
  // Rotations are measured in radians, |theta| up to kRebaseAngle: a 1 rad scale keeps their
  // increments well above round-off.
  for (std::size_t b = 0; b < system.body_count(); ++b)
    for (int k = 3; k < 6; ++k) typical_[b * kBodyStride + k] = 1.0;
  scratch_.resize(ode_.size());
  // Powers at the initial state start the trapezoidal energy ledger.
  ode_.rhs(t0, N_VGetArrayPointer(y_.get()), scratch_.data(), true);
  last_powers_ = LedgerPowers::of(ode_.forces());
}

IntegratorSnapshot SundialsIntegrator::snapshot() const {
  return {name(), t_, state_, ledger_, t_, state_, ledger_, {}};
}

void SundialsIntegrator::restore(const IntegratorSnapshot& s) {
  check_snapshot(s, name(), state_.size(), 0);
  if (s.t != t_)
    throw std::invalid_argument(
        fmt::format("{} checkpoint at t = {:.17g} s restored into an integrator made at t = "
                    "{:.17g} s",
                    name(), s.t, t_));
  ledger_ = s.ledger;
}

void SundialsIntegrator::fill_tolerances(N_Vector atol) const {
  const std::vector<double> a = tolerance_vector(system_.body_count(), tolerances_);
  std::copy(a.begin(), a.end(), N_VGetArrayPointer(atol));
}

int SundialsIntegrator::rhs(double t, const double* y, double* ydot, bool include_explicit) {
  return guarded([&] { ode_.rhs(t, y, ydot, include_explicit); });
}

int SundialsIntegrator::jacobian(double t, const double* y, SUNMatrix J) {
  return guarded([&] {
    pattern_.write_pattern(SUNSparseMatrix_IndexPointers(J), SUNSparseMatrix_IndexValues(J));
    // Implicit forces only: contacts stay out of the Newton matrix. Analytic where the system
    // linearises its implicit forces (integrators/analytic_jacobian.hpp), else colour-compressed
    // finite differences, whose base point is evaluated here (the solver's f(y) may include
    // contacts).
    if (analytic_.fill(t, y, SUNSparseMatrix_Data(J))) return;
    auto f = [&](const double* yy, double* ff) { ode_.rhs(t, yy, ff, false); };
    jacobian_base_.resize(ode_.size());
    f(y, jacobian_base_.data());
    pattern_.fill(f, y, jacobian_base_.data(), typical_, SUNSparseMatrix_Data(J));
  });
}

SolverStats SundialsIntegrator::stats() const {
  SolverStats s = combine_stats(banked_, solver_counters());
  s.rhs_evaluations = ode_.evaluations();
  s.min_step = min_step_;
  s.max_step = max_step_;
  s.orientation_rebases = ode_.rebases();
  return s;
}

void SundialsIntegrator::bank_counters() {
  banked_ = combine_stats(banked_, solver_counters());
}

bool SundialsIntegrator::rebase_if_turned() {
  double* y = N_VGetArrayPointer(y_.get());
  if (!(ode_.max_rotation(y) > kRebaseAngle)) return false;
  ode_.rebase(y);
  return true;
}

void SundialsIntegrator::update_ledger(double t_new, double t_old) {
  ode_.rhs(t_new, N_VGetArrayPointer(y_.get()), scratch_.data(), true);
  const LedgerPowers powers = LedgerPowers::of(ode_.forces());
  const double h = t_new - t_old;
  ledger_.add_step(h, last_powers_, powers);
  last_powers_ = powers;
  min_step_ = min_step_ > 0.0 ? std::min(min_step_, h) : h;
  max_step_ = std::max(max_step_, h);
}

void SundialsIntegrator::advance_to(double t_out) {
  if (!(t_out > t_)) return;
  set_stop_time(t_out);
  // The ledger needs the state at every internal step, hence one-step mode with a stop time.
  const bool contacts = system_.has_explicit_forces();
  while (t_ < t_out) {
    const double t_old = t_;
    double t_new;
    if (contacts) {
      double cap = system_.explicit_step_limit(state_);
      if (settings_.max_step) cap = std::min(cap, *settings_.max_step);
      set_step_cap(std::isfinite(cap) ? cap : 0.0);  // 0: no bound (SUNDIALS convention)
    }
    try {
      t_new = one_step(t_out);
    } catch (const IntegrationError& e) {
      const std::string detail = callback_error_.empty() ? "" : " (" + callback_error_ + ")";
      throw IntegrationError(e.what() + detail, t_);
    }
    t_ = t_new;
    if (rebase_if_turned()) {
      restart(t_new);
      if (t_new < t_out) set_stop_time(t_out);  // ARKStepReset clears the stop time
    }
    ode_.unpack(N_VGetArrayPointer(y_.get()), state_);  // state_ = last good state
    update_ledger(t_new, t_old);
    if (contacts) system_.commit_explicit_step(t_new, t_new - t_old, state_);
  }
  t_ = t_out;
}

}  // namespace fiberdem
