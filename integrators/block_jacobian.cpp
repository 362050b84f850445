#include "block_jacobian.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "rigid_body_ode.hpp"

namespace fiberdem {

BlockJacobian::BlockJacobian(std::size_t bodies,
                             const std::vector<std::pair<std::size_t, std::size_t>>& coupling)
    : n_(static_cast<Index>(bodies * kBodyStride)), bodies_(bodies), neighbours_(bodies) {
  for (std::size_t i = 0; i < bodies; ++i) neighbours_[i].push_back(i);
  for (const auto& [a, b] : coupling) {
    neighbours_[a].push_back(b);
    neighbours_[b].push_back(a);
  }
  for (auto& nb : neighbours_) {
    std::sort(nb.begin(), nb.end());
    nb.erase(std::unique(nb.begin(), nb.end()), nb.end());
  }

  // Greedy distance-2 colouring: a body may not share a colour with any body within two hops.
  colour_.assign(bodies, -1);
  std::vector<int> banned_by(bodies + 1, -1);
  for (std::size_t j = 0; j < bodies; ++j) {
    for (std::size_t a : neighbours_[j])
      for (std::size_t b : neighbours_[a])
        if (colour_[b] >= 0) banned_by[colour_[b]] = static_cast<int>(j);
    int c = 0;
    while (banned_by[c] == static_cast<int>(j)) ++c;
    colour_[j] = c;
    colours_ = std::max(colours_, c + 1);
  }

  // CSC pattern: column (j, c) holds rows of every neighbour block i, 12 rows each, sorted.
  colptr_.assign(n_ + 1, 0);
  diag_.assign(n_, 0);
  block_offset_.resize(bodies);
  for (std::size_t j = 0; j < bodies; ++j) {
    block_offset_[j].resize(neighbours_[j].size());
    for (std::size_t k = 0; k < neighbours_[j].size(); ++k)
      block_offset_[j][k] = static_cast<Index>(k * kBodyStride);
    for (int c = 0; c < kBodyStride; ++c) {
      const Index col = static_cast<Index>(j * kBodyStride + c);
      colptr_[col] = static_cast<Index>(rowind_.size());
      for (std::size_t i : neighbours_[j])
        for (int r = 0; r < kBodyStride; ++r) {
          const Index row = static_cast<Index>(i * kBodyStride + r);
          if (row == col) diag_[col] = static_cast<Index>(rowind_.size());
          rowind_.push_back(row);
        }
    }
  }
  colptr_[n_] = static_cast<Index>(rowind_.size());
}

void BlockJacobian::write_pattern(Index* colptr, Index* rowind) const {
  std::copy(colptr_.begin(), colptr_.end(), colptr);
  std::copy(rowind_.begin(), rowind_.end(), rowind);
}

void BlockJacobian::fill(const Rhs& f, const double* y, const double* f0,
                         const std::vector<double>& typical, double* values) const {
  const double sqrt_eps = std::sqrt(std::numeric_limits<double>::epsilon());
  std::vector<double> yp(y, y + n_), fp(n_), inc(n_);
  for (Index j = 0; j < n_; ++j) inc[j] = sqrt_eps * std::max(std::abs(y[j]), typical[j]);
  for (int colour = 0; colour < colours_; ++colour) {
    for (int c = 0; c < kBodyStride; ++c) {
      for (std::size_t b = 0; b < bodies_; ++b)
        if (colour_[b] == colour) {
          const Index j = static_cast<Index>(b * kBodyStride + c);
          yp[j] = y[j] + inc[j];
          inc[j] = yp[j] - y[j];  // the increment actually representable
        }
      f(yp.data(), fp.data());
      for (std::size_t b = 0; b < bodies_; ++b) {
        if (colour_[b] != colour) continue;
        const Index j = static_cast<Index>(b * kBodyStride + c);
        double* column = values + colptr_[j];
        for (std::size_t k = 0; k < neighbours_[b].size(); ++k) {
          const Index row0 = static_cast<Index>(neighbours_[b][k] * kBodyStride);
          for (int r = 0; r < kBodyStride; ++r)
            column[block_offset_[b][k] + r] = (fp[row0 + r] - f0[row0 + r]) / inc[j];
        }
        yp[j] = y[j];
      }
    }
  }
}

}  // namespace fiberdem
