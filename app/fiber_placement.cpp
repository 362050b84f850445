#include "app/fiber_placement.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <stdexcept>
#include <unordered_map>
#include <utility>

#include "contact/closest_points.hpp"

namespace fiberdem {
namespace {

/// Uniform grid of placed element segments, for the overlap test of random sequential addition.
class PlacementGrid {
 public:
  explicit PlacementGrid(double cell) : cell_(cell) {}

  void add(const Vec3& a, const Vec3& b) {
    const int id = static_cast<int>(segments_.size());
    segments_.push_back({a, b});
    grid_[key(cell_of(0.5 * (a + b)))].push_back(id);
  }

  /// Largest overlap of capsule [a, b] (radius r) with the placed ones (same radius), m.
  double max_overlap(const Vec3& a, const Vec3& b, double r) const {
    const Eigen::Vector3i c = cell_of(0.5 * (a + b));
    double worst = 0.0;
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const auto it = grid_.find(key(c + Eigen::Vector3i(dx, dy, dz)));
          if (it == grid_.end()) continue;
          for (int j : it->second) {
            const auto& [p, q] = segments_[j];
            worst = std::max(worst, 2.0 * r - closest_points_segments(a, b, p, q).distance);
          }
        }
    return worst;
  }

 private:
  Eigen::Vector3i cell_of(const Vec3& x) const {
    return Eigen::Vector3i(static_cast<int>(std::floor(x.x() / cell_)),
                           static_cast<int>(std::floor(x.y() / cell_)),
                           static_cast<int>(std::floor(x.z() / cell_)));
  }
  static std::uint64_t key(const Eigen::Vector3i& c) {
    return (static_cast<std::uint64_t>(c.x() + (1 << 20)) << 42) |
           (static_cast<std::uint64_t>(c.y() + (1 << 20)) << 21) |
           static_cast<std::uint64_t>(c.z() + (1 << 20));
  }

  double cell_;
  std::vector<std::pair<Vec3, Vec3>> segments_;
  std::unordered_map<std::uint64_t, std::vector<int>> grid_;
};

}  // namespace

std::vector<PlacedFiber> place_random_fibers(const FiberPlacement& p, std::mt19937_64& rng,
                                             const std::function<void(int)>& on_placed) {
  const double pi = std::numbers::pi;
  const double r = p.radius, R = p.container_radius, H = p.height;
  const double half_axis = 0.5 * p.axis_length;
  const double element_length = p.axis_length / p.elements_per_fiber;
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  PlacementGrid grid(element_length + 2.0 * r);
  const double tol = p.max_overlap * r;

  std::vector<PlacedFiber> placed;
  placed.reserve(static_cast<std::size_t>(p.fibers));
  std::int64_t attempts = 0;
  std::vector<std::pair<Vec3, Vec3>> segs(static_cast<std::size_t>(p.elements_per_fiber));
  for (int f = 0; f < p.fibers; ++f) {
    for (;;) {
      if (++attempts > 1000LL * p.fibers + 100000)
        throw std::runtime_error("place_random_fibers: bed too dense");
      const double rr = R * std::sqrt(uni(rng)), th = 2.0 * pi * uni(rng);
      const Vec3 c(rr * std::cos(th), rr * std::sin(th), H * uni(rng));
      // One draw per statement: the order of a call's arguments is the compiler's (GCC takes
      // them last to first; this keeps its packings), and a packing must be the seed's alone.
      const double dz = normal(rng), dy = normal(rng), dx = normal(rng);
      Vec3 dir(dx, dy, dz);
      dir.normalize();
      const Vec3 start = c - half_axis * dir, end = c + half_axis * dir;
      // walls: the ends (the deepest points of a capsule against a plane or the inner cylinder)
      bool ok = true;
      for (const Vec3& e : {start, end}) {
        const double radial = Vec3(e.x(), e.y(), 0.0).norm();
        if (e.z() < r - tol || e.z() > H - r || radial > R - r + tol) ok = false;
      }
      if (!ok) continue;
      for (std::size_t i = 0; i < segs.size() && ok; ++i) {
        const Vec3 a = start + (static_cast<double>(i) * element_length) * dir;
        segs[i] = {a, a + element_length * dir};
        ok = grid.max_overlap(segs[i].first, segs[i].second, r) <= tol;
      }
      if (!ok) continue;
      for (const auto& [a, b] : segs) grid.add(a, b);
      placed.push_back({start, end});
      if (on_placed) on_placed(f);
      break;
    }
  }
  return placed;
}

}  // namespace fiberdem
