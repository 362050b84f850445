#pragma once
/// The Newton matrix of the imex method's implicit bond solve, over 6 unknowns per body (a
/// displacement dx and a world rotation vector dtheta, in that order):
///
///   S = M + c_damping C + c_stiffness K,   M = blockdiag(m 1, I_w(q)),
///
/// with K = -d(F, T)/d(dx, dtheta) and C = -d(F, T)/d(v, w) of the implicit forces (bonds,
/// loads, background damping), linearised about a state. Bodies that may not move freely are
/// projected: S_ij -> P_i S_ij P_j + delta_ij (1 - P_i), P the projector onto the motions the body
/// allows (state.hpp, Motion), so a constrained direction solves to zero.
///
/// Structure: the pattern is the 6x6 blocks of every body with itself and with the bodies it is
/// coupled to (MechanicalSystem::implicit_coupling: the bonds of a fiber), fixed for the run.
/// - Fibers are chains of consecutive bodies, so when every body couples only to its neighbours
///   in body order the matrix is block tridiagonal and is factorised by block LU (the Thomas
///   algorithm on 6x6 blocks, pivoting inside each diagonal block): O(bodies), and 4-5 times
///   faster to solve than a general sparse LU, which pays on every Newton iteration.
/// - Any other pattern goes to KLU: its symbolic analysis runs once, later factorisations are
///   numeric refactorisations.
/// - With a back-end (integrator.linear_solver other than "klu"), every pattern goes to it: the
///   CSC matrix at each factorise(), a solve to the back-end's own tolerance at each solve().
///
/// Linearisation: MechanicalSystem::implicit_linearisation() where the system offers it
/// (analytic), otherwise central finite differences over a distance-2 colouring of the bodies
/// (bodies of one colour share no neighbour, so all are perturbed at once: 24 evaluations of the
/// implicit forces per colour, three colours for chains).

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/LU>

#include "integrators/sparse_linear_solver.hpp"
#include "model/mechanical_system.hpp"

namespace fiberdem {

/// The fibers of the system's implicit coupling as runs [first, last) of consecutive bodies, in
/// body order and covering every body, where every body couples only to the bodies next to it
/// in body order (chains: what the block-tridiagonal solve needs); empty otherwise.
std::vector<std::pair<std::size_t, std::size_t>> chain_runs(const MechanicalSystem& system);

class BondNewtonMatrix {
 public:
  /// backend: null for the built-in direct solvers (block-tridiagonal LU or KLU).
  explicit BondNewtonMatrix(const MechanicalSystem& system,
                            std::unique_ptr<SparseLinearSolver> backend = nullptr);
  ~BondNewtonMatrix();
  BondNewtonMatrix(const BondNewtonMatrix&) = delete;
  BondNewtonMatrix& operator=(const BondNewtonMatrix&) = delete;

  /// Recomputes K and C about (t, s).
  void linearise(double t, const State& s);
  /// Forms S with the last K and C and the masses at orientation s.q, and factorises it; the
  /// factorisation is current from then on, filed under `key` (imex: its step) and the caller's
  /// clock `now` (imex: its step count) for select_factorisation(). Throws std::runtime_error
  /// when KLU fails (a singular matrix).
  void factorise(const State& s, double c_damping, double c_stiffness, double key = 0.0,
                 std::int64_t now = 0);
  /// Keeps up to `count` factorisations (the current one included) on the block-tridiagonal
  /// path, at most `byte_limit` bytes of them: the least recently used is dropped first. Other
  /// paths keep the current one only. Default: 1.
  void keep_factorisations(std::size_t count, std::size_t byte_limit);
  /// Makes the kept factorisation filed under `key` current, if one was formed at or after
  /// `formed_after` (the clock of factorise()); true if the current one is now that.
  bool select_factorisation(double key, std::int64_t formed_after);
  /// Drops every kept factorisation but the current one (after a relinearisation: they hold
  /// the old K and C).
  void forget_factorisations();
  /// One of independent_runs() alone, on the block-tridiagonal path (one fiber): recomputes its
  /// K and C about (t, s) from MechanicalSystem::implicit_linearisation_of and refactorises its
  /// part of S with (c_damping, c_stiffness), which must be those of the last factorise(); the
  /// other runs keep theirs. false, nothing changed: not offered (no tridiagonal path, or the
  /// system has no per-range linearisation); the caller then relinearises everything.
  bool relinearise_run(double t, const State& s, std::size_t first, std::size_t last,
                       double c_damping, double c_stiffness);
  /// Solves S x = b in place; b has 6 entries per body. A back-end solve that does not converge
  /// throws RecoverableEvaluationError (the step is retried shorter); a back-end failure,
  /// LinearSolverError.
  void solve(std::vector<double>& b) const;
  /// Runs [first, last) of consecutive bodies that S couples only among themselves, in body
  /// order and covering every body: S's independent diagonal blocks (one per fiber) where it is
  /// block tridiagonal, else one run of all bodies.
  const std::vector<std::pair<std::size_t, std::size_t>>& independent_runs() const { return runs_; }
  /// Solves the rows of one of independent_runs() in place; b's other entries are neither read
  /// nor written (a run of all bodies: solve()).
  void solve_run(std::vector<double>& b, std::size_t first, std::size_t last) const;
  /// Asks the processor to bring the factors that solve_run(first, last) reads into its
  /// caches, so that work before the solve (the run's evaluation) hides their latency.
  void prefetch_run(std::size_t first, std::size_t last) const;
  /// A distributed run: only the bodies [first, last) (whole runs of chain_runs()) are this
  /// rank's. factorise() then forms and factorises their rows alone, and a back-end made for
  /// those rows solves them; solve() and solve_run() leave the other entries as they were.
  void set_owned(std::size_t first, std::size_t last);
  /// Krylov iterations of the back-end (0 for the direct solvers).
  std::int64_t linear_iterations() const { return backend_ ? backend_->iterations() : 0; }
  /// Back-end solves that did not converge.
  std::int64_t linear_failures() const { return linear_failures_; }

  std::int64_t linearisations() const { return linearisations_; }
  /// relinearise_run() calls that changed a run.
  std::int64_t run_linearisations() const { return run_linearisations_; }
  std::int64_t factorisations() const { return factorisations_; }
  std::int64_t force_evaluations() const { return force_evaluations_; }

 private:
  struct Klu;
  void finite_difference_linearisation(double t, const State& s);
  /// The block LU of run [first, last) of the tridiagonal path (factorise()).
  void factorise_run(std::size_t first, std::size_t last);
  /// S block k (blocks_ order) from K, C and the masses at s.q, into s_blocks_[k].
  void form_block(std::size_t k, const State& s, double c_damping, double c_stiffness);
  /// Index of block (row body i, column body j) in blocks_, or -1.
  int block_index(std::size_t i, std::size_t j) const;

  const MechanicalSystem& system_;
  std::size_t bodies_;
  double length_scale_, rate_scale_;  ///< of the system, for the difference increments
  /// Sorted neighbour lists (self included) and the block of each (body, neighbour) entry.
  std::vector<std::vector<std::size_t>> neighbours_;
  std::vector<std::vector<int>> neighbour_block_;
  struct Block {
    std::size_t row, col;
    Eigen::Matrix<double, 6, 6> stiffness, damping;
  };
  std::vector<Block> blocks_;
  std::vector<LinearisationBlock>
      analytic_;                    ///< the system's linearisation (kept for its capacity)
  std::vector<Mat6> projectors_;    ///< of each body's motions (made at the first use)
  std::vector<std::uint8_t> free_;  ///< bodies whose projector is the identity
  std::vector<int> colour_;
  int colours_ = 0;
  // CSC pattern of S (6N x 6N) and, for each block, the value position of its (0, 0) entry per
  // column: value index of (6 row + r, 6 col + c) = column_start_[block][c] + r.
  std::vector<int> colptr_, rowind_;
  std::vector<double> values_;
  std::vector<std::array<int, 6>> column_start_;
  std::unique_ptr<Klu> klu_;  ///< general patterns only
  std::unique_ptr<SparseLinearSolver> backend_;
  mutable std::vector<double> solution_;  ///< the back-end's x
  mutable std::int64_t linear_failures_ = 0;
  /// Block tridiagonal path: the block LU D'_first = D_first, W_i = L_i D'_{i-1}^-1,
  /// D'_i = D_i - W_i U_{i-1} (L_i = S(i, i-1), U_i = S(i, i+1)), as what a solve reads, body by
  /// body in one place: W_i, D'_i^-1 and G_i = D'_i^-1 U_i (zero where a body has no such
  /// neighbour). The solve: z_i = b_i - W_i z_{i-1}, then x_i = D'_i^-1 z_i - G_i x_{i+1}, in
  /// which each sweep's chain of dependent products is one 6x6 product long per body.
  struct SolveFactors {
    Mat6 multiplier, inverse, upper_solved;
  };
  bool tridiagonal_ = false;
  std::vector<std::pair<std::size_t, std::size_t>> runs_;  ///< independent_runs()
  std::size_t owned_first_ = 0, owned_last_ = 0;           ///< set_owned(); all by default
  std::vector<Mat6> s_blocks_;      ///< S by block (blocks_ order), formed for a factorisation
  std::vector<int> lower_, upper_;  ///< block index of (i, i-1) and (i-1, i), -1: none
  std::vector<SolveFactors> factors_;
  /// The current factorisation's key and clock, and the others kept (their factors, swapped in
  /// and out of factors_).
  struct Kept {
    double key = 0.0;
    std::int64_t formed = 0;
    bool valid = false;
    std::int64_t used = 0;  ///< for least-recently-used replacement
    std::vector<SolveFactors> factors;
  };
  /// Exchanges k's factorisation (S blocks, factors, key, clock, validity) with the current one.
  void swap_with_current(Kept& k);
  double current_key_ = 0.0;
  std::int64_t current_formed_ = 0;
  bool current_valid_ = false;
  std::vector<Kept> kept_;
  std::int64_t uses_ = 0;
  std::int64_t linearisations_ = 0, factorisations_ = 0, force_evaluations_ = 0;
  std::int64_t run_linearisations_ = 0;
  std::vector<LinearisationBlock> run_analytic_;  ///< relinearise_run()'s blocks
};

}  // namespace fiberdem
