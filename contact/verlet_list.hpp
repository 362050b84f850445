#pragma once
/// The broad phase: a Verlet list of candidate pairs. Candidate pairs are found with a uniform
/// cell grid (cell = the largest bounding diameter + skin, so the cost grows linearly with the
/// number of bodies): every pair whose gap function (pair_kinds.hpp) is below the skin (two
/// particles: up to it, |x_a - x_b| <= bound_a + bound_b + skin, tested squared). The list is
/// kept until some body has moved by more than half the skin since it was built, so no
/// pair can close from beyond the skin to contact unseen. The skin limit on the step (no body
/// crosses half the skin in one step) is the model's.
///
/// Self-contact: elements of one fiber never touch when they overlap, or come within the skin,
/// in the rest shape (fibers are straight at rest): elements i and j with
/// |i - j| <= max(1, ceil((2 r + skin) / l)), l the element length, are never candidates.
/// Neighbours are always excluded; an element shorter than the diameter excludes more (an
/// aspect-ratio-3 fiber of 10 elements would otherwise push itself apart at rest).
///
/// Order: particle pairs by the first body in body order (then the grid's cell order), then
/// plate pairs by plate, then wall pairs by wall, each in body order. With the list comes its
/// incidence: the pairs of each body in increasing pair index, which the per-body sums gather
/// in pair order (ordered_parallel.hpp).

#include <cstdint>
#include <vector>

#include "contact/pair_kinds.hpp"

namespace fiberdem {

class VerletList {
 public:
  VerletList() = default;
  /// Skin (m, > 0) for the bodies `shapes`; no pairs until build().
  VerletList(const std::vector<ContactShape>& shapes, double skin);

  /// Builds the list at state s (parallel above a few thousand particles; the same list for
  /// every thread count).
  void build(const PairContext& c, const State& s);
  /// Body i has moved more than half the skin since the build: its translation plus the reach
  /// of its shape times the angle it turned.
  bool moved_too_far(const std::vector<ContactShape>& shapes, const State& s, std::size_t i) const;
  /// Some body has moved too far (moved_too_far()).
  bool needs_rebuild(const std::vector<ContactShape>& shapes, const State& s) const;

  double skin() const { return skin_; }
  const std::vector<ContactPair>& pairs() const { return pairs_; }
  std::size_t size() const { return pairs_.size(); }
  /// The indices of the pairs body i is in, increasing: incident_begin(i) ... incident_end(i).
  const int* incident_begin(std::size_t i) const { return incidence_.data() + incident_first_[i]; }
  const int* incident_end(std::size_t i) const {
    return incidence_.data() + incident_first_[i + 1];
  }

 private:
  double skin_ = 0.0;
  std::vector<int> exclusion_;  ///< per element body: same-fiber exclusion span (see above)
  std::vector<ContactPair> pairs_;
  std::vector<int> incident_first_;  ///< per body + 1: start of its pairs in incidence_
  std::vector<int> incidence_;
  std::vector<Vec3> built_x_;
  std::vector<Quat> built_q_;  ///< normalized
};

}  // namespace fiberdem
