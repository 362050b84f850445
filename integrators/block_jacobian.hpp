#pragma once
/// Sparse Jacobian of the rigid-body ODE by colour-compressed finite differences.
///
/// The pattern is fixed: a full 12x12 block for every body with itself and with every body it
/// is coupled to by implicit forces (bonds), in compressed sparse column form with the full
/// diagonal stored. Bodies are coloured so that no two bodies of one colour share a neighbour
/// (distance-2 colouring; three colours for chains), so all columns of one colour and one
/// unknown are perturbed at once: the Jacobian costs 12 * colours right-hand sides whatever
/// the number of bodies.

#include <cstdint>
#include <functional>
#include <utility>
#include <vector>

namespace fiberdem {

class BlockJacobian {
 public:
  using Index = std::int64_t;  // sunindextype in Debian's SUNDIALS build
  /// f(y, ydot): the right-hand side at fixed time.
  using Rhs = std::function<void(const double* y, double* ydot)>;

  BlockJacobian(std::size_t bodies,
                const std::vector<std::pair<std::size_t, std::size_t>>& coupling);

  Index size() const { return n_; }
  Index nonzeros() const { return static_cast<Index>(rowind_.size()); }
  int colours() const { return colours_; }
  const std::vector<Index>& column_pointers() const { return colptr_; }
  const std::vector<Index>& row_indices() const { return rowind_; }
  /// Position of the diagonal entry of each column in the value array.
  const std::vector<Index>& diagonal_positions() const { return diag_; }

  /// Writes the pattern into CSC arrays of size n+1 and nnz.
  void write_pattern(Index* colptr, Index* rowind) const;

  /// Fills `values` (nnz, CSC order) with df/dy at y, given f0 = f(y). The increment of unknown
  /// j is sqrt(eps) * max(|y_j|, typical[j]). Calls f 12 * colours() times.
  void fill(const Rhs& f, const double* y, const double* f0, const std::vector<double>& typical,
            double* values) const;

 private:
  Index n_;
  std::size_t bodies_;
  std::vector<std::vector<std::size_t>> neighbours_;  // sorted, includes self
  std::vector<int> colour_;
  int colours_ = 0;
  std::vector<Index> colptr_, rowind_, diag_;
  // For column body j and its k-th neighbour i: offset of the (i-block, column) in that column.
  std::vector<std::vector<Index>> block_offset_;
};

}  // namespace fiberdem
