#include "bond_newton_matrix.hpp"

#include <klu.h>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace fiberdem {

namespace {

/// Projector onto the motions body b allows (6 x 6: translation, rotation).
Mat6 motion_projector(const BodyInertia& b) {
  Mat6 p = Mat6::Zero();
  const Mat3 axial = b.axis * b.axis.transpose();
  switch (b.motion) {
    case Motion::free:
      p.setIdentity();
      break;
    case Motion::along_axis:
      p.topLeftCorner<3, 3>() = axial;
      break;
    case Motion::planar:
      p.topLeftCorner<3, 3>() = Mat3::Identity() - axial;
      p.bottomRightCorner<3, 3>() = axial;
      break;
    case Motion::fixed:
      break;
  }
  return p;
}

using Vec6 = Eigen::Matrix<double, 6, 1>;

/// a v with the sum over the columns in two halves: the solve's sweeps are chains of these
/// products, and two shorter chains of additions finish sooner than one of six.
[[gnu::always_inline]] inline Vec6 times(const Mat6& a, const Vec6& v) {
  return a.leftCols<3>() * v.head<3>() + a.rightCols<3>() * v.tail<3>();
}

}  // namespace

std::vector<std::pair<std::size_t, std::size_t>> chain_runs(const MechanicalSystem& system) {
  const std::size_t n = system.body_count();
  // linked[i]: body i couples to body i - 1 (so it continues that body's run)
  std::vector<char> linked(n, 0);
  for (const auto& [a, b] : system.implicit_coupling()) {
    const std::size_t lo = std::min(a, b), hi = std::max(a, b);
    if (hi == lo) continue;
    if (hi != lo + 1) return {};
    linked[hi] = 1;
  }
  std::vector<std::pair<std::size_t, std::size_t>> runs;
  std::size_t first = 0;
  for (std::size_t i = 1; i <= n; ++i)
    if (i == n || !linked[i]) {
      runs.emplace_back(first, i);
      first = i;
    }
  return runs;
}

struct BondNewtonMatrix::Klu {
  klu_common common;
  klu_symbolic* symbolic = nullptr;
  klu_numeric* numeric = nullptr;
  Klu() { klu_defaults(&common); }
  ~Klu() {
    if (numeric) klu_free_numeric(&numeric, &common);
    if (symbolic) klu_free_symbolic(&symbolic, &common);
  }
};

BondNewtonMatrix::BondNewtonMatrix(const MechanicalSystem& system,
                                   std::unique_ptr<SparseLinearSolver> backend)
    : system_(system),
      bodies_(system.body_count()),
      length_scale_(system.length_scale()),
      rate_scale_(system.rate_scale()),
      klu_(std::make_unique<Klu>()),
      backend_(std::move(backend)) {
  runs_ = {{0, bodies_}};
  owned_last_ = bodies_;
  neighbours_.assign(bodies_, {});
  for (std::size_t i = 0; i < bodies_; ++i) neighbours_[i].push_back(i);
  for (const auto& [a, b] : system.implicit_coupling()) {
    neighbours_[a].push_back(b);
    neighbours_[b].push_back(a);
  }
  for (auto& n : neighbours_) {
    std::sort(n.begin(), n.end());
    n.erase(std::unique(n.begin(), n.end()), n.end());
  }
  // Blocks (i, j) for every neighbour i of column body j, stored column by column.
  neighbour_block_.resize(bodies_);
  for (std::size_t j = 0; j < bodies_; ++j)
    for (const std::size_t i : neighbours_[j]) {
      neighbour_block_[j].push_back(static_cast<int>(blocks_.size()));
      blocks_.push_back({i, j, Mat6::Zero(), Mat6::Zero()});
    }
  // CSC pattern: column 6 j + c holds rows 6 i ... 6 i + 5 of every neighbour i, in order.
  const std::size_t n = 6 * bodies_;
  colptr_.assign(n + 1, 0);
  column_start_.resize(blocks_.size());
  for (std::size_t j = 0; j < bodies_; ++j)
    for (int c = 0; c < 6; ++c) {
      const std::size_t col = 6 * j + c;
      colptr_[col + 1] = colptr_[col] + static_cast<int>(6 * neighbours_[j].size());
      for (std::size_t k = 0; k < neighbours_[j].size(); ++k) {
        column_start_[neighbour_block_[j][k]][c] = colptr_[col] + static_cast<int>(6 * k);
        for (int r = 0; r < 6; ++r) rowind_.push_back(static_cast<int>(6 * neighbours_[j][k]) + r);
      }
    }
  values_.assign(rowind_.size(), 0.0);
  // Distance-2 colouring, greedy in body order.
  colour_.assign(bodies_, -1);
  std::vector<char> used;
  for (std::size_t j = 0; j < bodies_; ++j) {
    used.assign(used.size(), 0);
    for (const std::size_t i : neighbours_[j])
      for (const std::size_t k : neighbours_[i])
        if (colour_[k] >= 0) {
          if (static_cast<std::size_t>(colour_[k]) >= used.size()) used.resize(colour_[k] + 1, 0);
          used[colour_[k]] = 1;
        }
    int c = 0;
    while (c < static_cast<int>(used.size()) && used[c]) ++c;
    colour_[j] = c;
    colours_ = std::max(colours_, c + 1);
  }
  s_blocks_.assign(blocks_.size(), Mat6::Zero());
  if (backend_) {
    backend_->set_pattern(n, std::vector<std::int64_t>(colptr_.begin(), colptr_.end()),
                          std::vector<std::int64_t>(rowind_.begin(), rowind_.end()));
    solution_.resize(n);
    return;
  }
  tridiagonal_ = true;
  for (std::size_t j = 0; j < bodies_; ++j)
    for (const std::size_t i : neighbours_[j])
      if (i + 1 < j || i > j + 1) tridiagonal_ = false;
  if (tridiagonal_) {
    lower_.assign(bodies_, -1), upper_.assign(bodies_, -1);
    for (std::size_t i = 1; i < bodies_; ++i) {
      lower_[i] = block_index(i, i - 1);
      upper_[i] = block_index(i - 1, i);
    }
    factors_.assign(bodies_, SolveFactors{Mat6::Zero(), Mat6::Zero(), Mat6::Zero()});
    // Runs end where a body couples neither way to the one before it.
    runs_.clear();
    std::size_t first = 0;
    for (std::size_t i = 1; i <= bodies_; ++i)
      if (i == bodies_ || (lower_[i] < 0 && upper_[i] < 0)) {
        runs_.emplace_back(first, i);
        first = i;
      }
    return;
  }
  klu_->symbolic = klu_analyze(static_cast<int>(n), colptr_.data(), rowind_.data(), &klu_->common);
  if (!klu_->symbolic) throw std::runtime_error("imex: KLU symbolic analysis failed");
}

BondNewtonMatrix::~BondNewtonMatrix() = default;

int BondNewtonMatrix::block_index(std::size_t i, std::size_t j) const {
  const auto& n = neighbours_[j];
  const auto it = std::lower_bound(n.begin(), n.end(), i);
  if (it == n.end() || *it != i) return -1;
  return neighbour_block_[j][static_cast<std::size_t>(it - n.begin())];
}

void BondNewtonMatrix::linearise(double t, const State& s) {
  ++linearisations_;
  for (Block& b : blocks_) b.stiffness.setZero(), b.damping.setZero();
  // (analytic_ keeps its capacity: the blocks of a large bed are hundreds of MB, whose fresh
  // pages cost more to clear than the linearisation itself)
  if (system_.implicit_linearisation(t, s, analytic_)) {
    for (const LinearisationBlock& l : analytic_) {
      if (l.row < owned_first_ || l.row >= owned_last_) continue;  // another rank's
      const int k = block_index(l.row, l.col);
      if (k < 0) throw std::logic_error("imex: linearisation block outside the bond pattern");
      blocks_[k].stiffness += l.stiffness;
      blocks_[k].damping += l.damping;
    }
    return;
  }
  finite_difference_linearisation(t, s);
}

void BondNewtonMatrix::finite_difference_linearisation(double t, const State& s) {
  // Central differences; increments are 1e-6 of the system's length and rate scales, so the
  // truncation error (1e-12 relative) stays far below the round-off (1e-10).
  const double length = length_scale_, rate = rate_scale_;
  const double step[4] = {1e-6 * length, 1e-6, 1e-6 * length * rate, 1e-6 * rate};
  State trial = s;
  Forces plus, minus;
  for (int colour = 0; colour < colours_; ++colour)
    for (int k = 0; k < 12; ++k) {
      const int kind = k / 3, axis = k % 3;
      const double eps = step[kind];
      const auto perturb = [&](double sign) {
        for (std::size_t j = 0; j < bodies_; ++j) {
          if (colour_[j] != colour) continue;
          const Vec3 d = sign * eps * Vec3::Unit(axis);
          switch (kind) {
            case 0:
              trial.x[j] = s.x[j] + d;
              break;
            case 1:
              trial.q[j] = unit(turned(s.q[j], d));
              break;
            case 2:
              trial.v[j] = s.v[j] + d;
              break;
            default:
              trial.w[j] = s.w[j] + d;
              break;
          }
        }
      };
      perturb(+1.0);
      system_.implicit_forces(t, trial, plus);
      perturb(-1.0);
      system_.implicit_forces(t, trial, minus);
      force_evaluations_ += 2;
      for (std::size_t j = 0; j < bodies_; ++j) {
        if (colour_[j] != colour) continue;
        trial.x[j] = s.x[j], trial.q[j] = s.q[j], trial.v[j] = s.v[j], trial.w[j] = s.w[j];
        for (std::size_t m = 0; m < neighbours_[j].size(); ++m) {
          const std::size_t i = neighbours_[j][m];
          Block& b = blocks_[neighbour_block_[j][m]];
          Eigen::Matrix<double, 6, 1> d;
          d << plus.force[i] - minus.force[i], plus.torque[i] - minus.torque[i];
          d /= -2.0 * eps;
          if (kind < 2)
            b.stiffness.col(3 * kind + axis) = d;
          else
            b.damping.col(3 * (kind - 2) + axis) = d;
        }
      }
    }
}

void BondNewtonMatrix::set_owned(std::size_t first, std::size_t last) {
  if (first > last || last > bodies_)
    throw std::invalid_argument("BondNewtonMatrix::set_owned: a range outside the bodies");
  if (!tridiagonal_ && !backend_ && (first > 0 || last < bodies_))
    throw std::invalid_argument(
        "BondNewtonMatrix::set_owned: a part of the bodies needs chains or a back-end");
  owned_first_ = first, owned_last_ = last;
}

void BondNewtonMatrix::form_block(std::size_t k, const State& s, double c_damping,
                                  double c_stiffness) {
  const Block& b = blocks_[k];
  const auto& inertia = system_.inertia();
  const std::vector<Mat6>& projector = projectors_;
  Mat6 block = c_damping * b.damping + c_stiffness * b.stiffness;
  // (free bodies, the usual case, project by the identity: skipped, the same numbers)
  if (!free_[b.row] || !free_[b.col]) block = projector[b.row] * block * projector[b.col];
  if (b.row == b.col) {
    const BodyInertia& in = inertia[b.row];
    if (free_[b.row]) {
      block.topLeftCorner<3, 3>().diagonal().array() += in.mass;
      block.bottomRightCorner<3, 3>() += world_inertia(s.q[b.row], in.moments);
    } else {
      Mat6 mass = Mat6::Zero();
      if (in.motion != Motion::fixed) {
        mass.topLeftCorner<3, 3>() = in.mass * Mat3::Identity();
        mass.bottomRightCorner<3, 3>() = world_inertia(s.q[b.row], in.moments);
      }
      block += projector[b.row] * mass * projector[b.row] + (Mat6::Identity() - projector[b.row]);
    }
  }
  s_blocks_[k] = block;
}

void BondNewtonMatrix::keep_factorisations(std::size_t count, std::size_t byte_limit) {
  if (!tridiagonal_) count = 1;
  const std::size_t per = bodies_ * sizeof(SolveFactors);
  if (per > 0) count = std::min(count, std::max<std::size_t>(1, byte_limit / per));
  kept_.resize(count > 0 ? count - 1 : 0);
}

bool BondNewtonMatrix::select_factorisation(double key, std::int64_t formed_after) {
  ++uses_;
  if (current_valid_ && current_key_ == key && current_formed_ >= formed_after) return true;
  for (Kept& k : kept_) {
    if (!k.valid || k.key != key || k.formed < formed_after) continue;
    swap_with_current(k);  // the current one takes its place among the kept
    k.used = uses_;
    return true;
  }
  return false;
}

void BondNewtonMatrix::swap_with_current(Kept& k) {
  std::swap(k.factors, factors_);
  std::swap(k.key, current_key_);
  std::swap(k.formed, current_formed_);
  std::swap(k.valid, current_valid_);
}

void BondNewtonMatrix::forget_factorisations() {
  for (Kept& k : kept_) k.valid = false;
}

void BondNewtonMatrix::factorise(const State& s, double c_damping, double c_stiffness, double key,
                                 std::int64_t now) {
  ++uses_;
  if (!kept_.empty() && current_valid_) {
    // File the current factorisation away in the free or least recently used place, and
    // factorise into that place's storage.
    Kept* slot = &kept_.front();
    for (Kept& k : kept_)
      if (!k.valid || (slot->valid && k.used < slot->used)) slot = &k;
    swap_with_current(*slot);
    slot->used = uses_;
    if (factors_.size() != bodies_)
      factors_.assign(bodies_, SolveFactors{Mat6::Zero(), Mat6::Zero(), Mat6::Zero()});
  }
  current_key_ = key, current_formed_ = now, current_valid_ = true;
  const auto& inertia = system_.inertia();
  const auto owned = [&](std::size_t i) { return i >= owned_first_ && i < owned_last_; };
  if (projectors_.empty()) {
    projectors_.resize(bodies_);
    free_.resize(bodies_);
    for (std::size_t i = 0; i < bodies_; ++i) {
      projectors_[i] = motion_projector(inertia[i]);
      free_[i] = inertia[i].motion == Motion::free;
    }
  }
  // Every block and every fiber's LU is its own: in parallel, the same numbers at every thread
  // count.
  const auto block_count = static_cast<std::ptrdiff_t>(blocks_.size());
#pragma omp parallel for schedule(static) if (block_count > 1536)
  for (std::ptrdiff_t k = 0; k < block_count; ++k) {
    // (owned rows couple to owned columns only: the owned bodies are whole runs)
    if (!owned(blocks_[static_cast<std::size_t>(k)].row)) continue;
    form_block(static_cast<std::size_t>(k), s, c_damping, c_stiffness);
  }
  ++factorisations_;
  if (tridiagonal_) {
    // Block LU run by run (a run's first body couples to no body before it).
    const auto run_count = static_cast<std::ptrdiff_t>(runs_.size());
#pragma omp parallel for schedule(static) if (run_count > 64 && bodies_ > 512)
    for (std::ptrdiff_t g = 0; g < run_count; ++g) {
      const auto [first, last] = runs_[static_cast<std::size_t>(g)];
      if (first < owned_first_ || last > owned_last_) continue;  // (owned: whole runs)
      factorise_run(first, last);
    }
    return;
  }
  for (std::size_t k = 0; k < blocks_.size(); ++k)
    for (int c = 0; c < 6; ++c)
      for (int r = 0; r < 6; ++r) values_[column_start_[k][c] + r] = s_blocks_[k](r, c);
  if (backend_) {
    backend_->setup(values_);
    return;
  }
  klu_common& common = klu_->common;
  if (klu_->numeric &&
      klu_refactor(colptr_.data(), rowind_.data(), values_.data(), klu_->symbolic, klu_->numeric,
                   &common) &&
      klu_rcond(klu_->symbolic, klu_->numeric, &common) && common.rcond > 1e-14)
    return;
  // First factorisation, or the pivots of the last one no longer suit: factorise afresh.
  if (klu_->numeric) klu_free_numeric(&klu_->numeric, &common);
  klu_->numeric =
      klu_factor(colptr_.data(), rowind_.data(), values_.data(), klu_->symbolic, &common);
  if (!klu_->numeric)
    throw std::runtime_error("imex: KLU factorisation of the bond Newton matrix failed (status " +
                             std::to_string(common.status) + ")");
}

bool BondNewtonMatrix::relinearise_run(double t, const State& s, std::size_t first,
                                       std::size_t last, double c_damping, double c_stiffness) {
  if (!tridiagonal_ || projectors_.empty() || first < owned_first_ || last > owned_last_ ||
      !system_.implicit_linearisation_of(t, s, first, last, run_analytic_))
    return false;
  for (std::size_t j = first; j < last; ++j)
    for (const int k : neighbour_block_[j]) {
      Block& b = blocks_[static_cast<std::size_t>(k)];
      b.stiffness.setZero(), b.damping.setZero();
    }
  for (const LinearisationBlock& l : run_analytic_) {
    const int k = l.row >= first && l.row < last ? block_index(l.row, l.col) : -1;
    if (k < 0) throw std::logic_error("imex: run linearisation block outside the run");
    blocks_[static_cast<std::size_t>(k)].stiffness += l.stiffness;
    blocks_[static_cast<std::size_t>(k)].damping += l.damping;
  }
  for (std::size_t j = first; j < last; ++j)
    for (const int k : neighbour_block_[j])
      form_block(static_cast<std::size_t>(k), s, c_damping, c_stiffness);
  factorise_run(first, last);
  ++run_linearisations_;
  return true;
}

void BondNewtonMatrix::factorise_run(std::size_t first, std::size_t last) {
  // Block LU: D'_first = D_first; W_i = L_i D'_{i-1}^-1, D'_i = D_i - W_i U_{i-1}.
  Eigen::PartialPivLU<Mat6> lu;
  for (std::size_t i = first; i < last; ++i) {
    SolveFactors& f = factors_[i];
    Mat6 d = s_blocks_[block_index(i, i)];
    if (i > first && lower_[i] >= 0) {
      f.multiplier = s_blocks_[lower_[i]] * factors_[i - 1].inverse;
      if (upper_[i] >= 0) d -= f.multiplier * s_blocks_[upper_[i]];
    } else {
      f.multiplier.setZero();
    }
    // D'_i^-1 (a 6x6 product per solve instead of LU solves), by column: Eigen unrolls the
    // triangular solves of a fixed-size vector, not those of a matrix (1.5x faster).
    lu.compute(d);
    for (int c = 0; c < 6; ++c) f.inverse.col(c) = lu.solve(Mat6::Identity().col(c));
    if (i + 1 < last && upper_[i + 1] >= 0)
      f.upper_solved = f.inverse * s_blocks_[upper_[i + 1]];
    else
      f.upper_solved.setZero();
  }
}

void BondNewtonMatrix::solve_run(std::vector<double>& b, std::size_t first,
                                 std::size_t last) const {
  if (!tridiagonal_) {
    solve(b);
    return;
  }
  if (first >= last) return;
  const auto part = [&](std::size_t i) { return Eigen::Map<Vec6>(b.data() + 6 * i); };
  Vec6 z = part(first);
  part(first) = times(factors_[first].inverse, z);
  for (std::size_t i = first + 1; i < last; ++i) {
    const SolveFactors& f = factors_[i];
    z = part(i) - times(f.multiplier, z);
    part(i) = times(f.inverse, z);
  }
  for (std::size_t i = last - 1; i-- > first;)
    part(i) -= times(factors_[i].upper_solved, part(i + 1));
}

void BondNewtonMatrix::prefetch_run(std::size_t first, std::size_t last) const {
  if (!tridiagonal_ || first >= last) return;
  const char* begin = reinterpret_cast<const char*>(factors_.data() + first);
  const std::size_t bytes = (last - first) * sizeof(SolveFactors);
  for (std::size_t offset = 0; offset < bytes; offset += 64) __builtin_prefetch(begin + offset);
}

void BondNewtonMatrix::solve(std::vector<double>& b) const {
  if (tridiagonal_) {
    solve_run(b, owned_first_, owned_last_);  // all (owned) bodies as one run: the same sweeps
    return;
  }
  if (backend_) {
    if (!backend_->solve(b, solution_, 0.0) && ++linear_failures_)
      throw RecoverableEvaluationError(
          "the bond Newton system did not converge in the linear "
          "solver (" +
          backend_->last_failure() + ")");
    std::copy(solution_.begin() + static_cast<std::ptrdiff_t>(6 * owned_first_),
              solution_.begin() + static_cast<std::ptrdiff_t>(6 * owned_last_),
              b.begin() + static_cast<std::ptrdiff_t>(6 * owned_first_));
    return;
  }
  if (!klu_solve(klu_->symbolic, klu_->numeric, static_cast<int>(6 * bodies_), 1, b.data(),
                 &klu_->common))
    throw std::runtime_error("imex: KLU solve failed");
}

}  // namespace fiberdem
