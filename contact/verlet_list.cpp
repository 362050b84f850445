#include "verlet_list.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <unordered_map>

#include "contact/ordered_parallel.hpp"

namespace fiberdem {

VerletList::VerletList(const std::vector<ContactShape>& shapes, double skin) : skin_(skin) {
  exclusion_.assign(shapes.size(), 1);
  for (std::size_t i = 0; i < shapes.size(); ++i) {
    const ContactShape& c = shapes[i];
    if (c.kind == ContactShape::Kind::element && c.half_length > 0.0)
      exclusion_[i] = std::max(
          1, static_cast<int>(std::ceil((2.0 * c.radius + skin) / (2.0 * c.half_length) - 1e-12)));
  }
}

bool VerletList::moved_too_far(const std::vector<ContactShape>& shapes, const State& s,
                               std::size_t i) const {
  const double half = 0.5 * skin_;
  const double shift = (s.x[i] - built_x_[i]).norm();
  const double reach = axis_reach(shapes[i]);
  // Most bodies are far below: acos(c) <= pi sqrt((1 - c) / 2) (asin y <= pi y / 2 on
  // [0, 1]), with c = |q.q_built| / |q| (no normalization; 1e-15 in the root covers its
  // rounding against the exact test's c, and 1e-12 the rest), spares the exact test.
  const double c_bound = std::abs(s.q[i].coeffs().dot(built_q_[i].coeffs())) / s.q[i].norm();
  const double bound =
      shift + reach * (2.0 * std::numbers::pi *
                       std::sqrt(std::max(0.0, 0.5 * (1.0 - c_bound)) + 1e-15) * (1.0 + 1e-12));
  if (bound <= half) return false;
  const double c = std::min(1.0, std::abs(s.q[i].normalized().dot(built_q_[i])));
  return shift + reach * (2.0 * std::acos(c)) > half;
}

bool VerletList::needs_rebuild(const std::vector<ContactShape>& shapes, const State& s) const {
  const std::size_t n = shapes.size();
  const int threads = team_for(n, parallel_bodies);
  bool far = false;
#pragma omp parallel num_threads(threads) if (threads > 1) reduction(|| : far)
  {
    const auto [first, last] = part_range(n, omp_get_thread_num(), omp_get_num_threads());
    for (std::size_t i = first; i < last && !far; ++i) far = moved_too_far(shapes, s, i);
  }
  return far;
}

void VerletList::build(const PairContext& c, const State& s) {
  using Kind = ContactShape::Kind;
  const std::vector<ContactShape>& shapes = c.shapes;
  built_x_ = s.x;
  built_q_.resize(s.q.size());
  for (std::size_t i = 0; i < s.q.size(); ++i) built_q_[i] = s.q[i].normalized();
  pairs_.clear();
  const double skin = skin_;
  const int n = static_cast<int>(shapes.size());

  // Particles (elements, spheres) into a uniform cell grid.
  std::vector<int> particles, plates;
  double max_bound = 0.0;
  for (int i = 0; i < n; ++i) {
    if (shapes[i].kind == Kind::plate) {
      plates.push_back(i);
    } else {
      particles.push_back(i);
      max_bound = std::max(max_bound, c.bounds[i]);
    }
  }
  const double cell = 2.0 * max_bound + skin;
  auto cell_of = [&](const Vec3& x) {
    return Eigen::Vector3i(static_cast<int>(std::floor(x.x() / cell)),
                           static_cast<int>(std::floor(x.y() / cell)),
                           static_cast<int>(std::floor(x.z() / cell)));
  };
  auto hash = [](const Eigen::Vector3i& cc) {
    return (static_cast<std::uint64_t>(cc.x() + (1 << 20)) << 42) |
           (static_cast<std::uint64_t>(cc.y() + (1 << 20)) << 21) |
           static_cast<std::uint64_t>(cc.z() + (1 << 20));
  };
  const std::size_t np = particles.size();
  std::vector<Eigen::Vector3i> cells(np);
  Eigen::Vector3i lo = Eigen::Vector3i::Constant(std::numeric_limits<int>::max());
  Eigen::Vector3i hi = Eigen::Vector3i::Constant(std::numeric_limits<int>::min());
  for (std::size_t p = 0; p < np; ++p) {
    cells[p] = cell_of(s.x[particles[p]]);
    lo = lo.cwiseMin(cells[p]);
    hi = hi.cwiseMax(cells[p]);
  }
  // Each cell's members in increasing body index. A dense array of cells over the particles'
  // bounding box when it is compact (and well inside the hash's 21-bit range, where the two
  // index the same cells); otherwise the hash map. Dense, the particles are sorted by cell
  // (z fastest) with what the pair test needs, so a column of 3 neighbour cells is one
  // contiguous run, read in the order of the cell-by-cell search.
  struct GridEntry {
    Vec3 x;
    double bound;
    int body, fiber, element;
    Kind kind;
  };
  const bool dense =
      np > 0 && lo.minCoeff() > -(1 << 19) && hi.maxCoeff() < (1 << 19) &&
      ((hi - lo).cast<double>().array() + 1.0).prod() <= 8.0 * static_cast<double>(np) + 4096.0;
  const Eigen::Vector3i dims =
      dense ? Eigen::Vector3i((hi - lo).array() + 1) : Eigen::Vector3i::Zero();
  std::vector<int> cell_start;  // dense: the entries of cell c are [start[c], start[c + 1])
  std::vector<GridEntry> entries;
  std::unordered_map<std::uint64_t, std::vector<int>> grid;
  auto dense_index = [&](int cx, int cy, int cz) {
    return (static_cast<std::size_t>(cx - lo.x()) * dims.y() + (cy - lo.y())) * dims.z() +
           (cz - lo.z());
  };
  if (dense) {
    cell_start.assign(static_cast<std::size_t>(dims.prod()) + 1, 0);
    for (std::size_t p = 0; p < np; ++p)
      ++cell_start[dense_index(cells[p].x(), cells[p].y(), cells[p].z()) + 1];
    for (std::size_t k = 1; k < cell_start.size(); ++k) cell_start[k] += cell_start[k - 1];
    std::vector<int> fill(cell_start.begin(), cell_start.end() - 1);
    entries.resize(np);
    for (std::size_t p = 0; p < np; ++p) {
      const int i = particles[p];
      const ContactShape& sh = shapes[i];
      entries[fill[dense_index(cells[p].x(), cells[p].y(), cells[p].z())]++] =
          GridEntry{s.x[i], c.bounds[i], i, sh.fiber, sh.element, sh.kind};
    }
  } else {
    grid.reserve(np);
    for (std::size_t p = 0; p < np; ++p) grid[hash(cells[p])].push_back(particles[p]);
  }

  // The particle-pair test is gap < skin in squared form, |x_i - x_j| <= bound_i + bound_j + skin
  // (no square root per neighbour).
  auto excluded = [&](int a, int b) {
    const ContactShape &sa = shapes[a], &sb = shapes[b];
    return sa.kind == Kind::element && sb.kind == Kind::element && sa.fiber == sb.fiber &&
           std::abs(sa.element - sb.element) <= exclusion_[a];
  };
  // In parallel: each thread a contiguous range of particles, its pairs in the serial order:
  // the neighbour search (target 0), then the test against each plate and wall (one target
  // each). The lists are joined by target, then in thread order.
  const std::size_t targets = 1 + plates.size() + c.walls.size();
  thread_local std::vector<ThreadList<ContactPair>> lists_scratch;
  std::vector<ThreadList<ContactPair>>& lists = lists_scratch;
  const int threads = team_for(np, parallel_bodies / 4);
  const std::size_t per_target = static_cast<std::size_t>(threads);
  if (lists.size() < targets * per_target) lists.resize(targets * per_target);
  int team = 1;
#pragma omp parallel num_threads(threads) if (threads > 1)
  {
    const int id = omp_get_thread_num();
    if (id == 0) team = omp_get_num_threads();
    std::vector<ContactPair>& list = lists[static_cast<std::size_t>(id)].items;
    list.clear();
    const auto [first, last] = part_range(np, id, omp_get_num_threads());
    for (std::size_t p = first; p < last; ++p) {
      const int i = particles[p];
      const ContactShape& si = shapes[i];
      const Eigen::Vector3i cc = cells[p];
      if (dense) {
        const Vec3 xi = s.x[i];
        const double bound_i = c.bounds[i];
        const int z0 = std::max(cc.z() - 1, lo.z()), z1 = std::min(cc.z() + 1, hi.z());
        for (int cx = cc.x() - 1; cx <= cc.x() + 1; ++cx)
          for (int cy = cc.y() - 1; cy <= cc.y() + 1; ++cy) {
            if (cx < lo.x() || cx > hi.x() || cy < lo.y() || cy > hi.y()) continue;
            const std::size_t column = dense_index(cx, cy, z0);
            const GridEntry* end = entries.data() + cell_start[column + (z1 - z0) + 1];
            for (const GridEntry* e = entries.data() + cell_start[column]; e != end; ++e) {
              const int j = e->body;
              if (j <= i) continue;
              if (si.kind == Kind::element && e->kind == Kind::element && si.fiber == e->fiber &&
                  std::abs(si.element - e->element) <= exclusion_[i])
                continue;  // excluded(i, j)
              const double reach = bound_i + e->bound + skin;
              if ((xi - e->x).squaredNorm() > reach * reach) continue;
              list.push_back(body_pair(shapes, i, j));
            }
          }
        continue;
      }
      for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dz = -1; dz <= 1; ++dz) {
            const auto it = grid.find(hash(cc + Eigen::Vector3i(dx, dy, dz)));
            if (it == grid.end()) continue;
            for (int j : it->second) {
              if (j <= i || excluded(i, j)) continue;
              const double reach = c.bounds[i] + c.bounds[j] + skin;
              if ((s.x[i] - s.x[j]).squaredNorm() > reach * reach) continue;
              list.push_back(body_pair(shapes, i, j));
            }
          }
    }
    for (std::size_t target = 1; target < targets; ++target) {
      std::vector<ContactPair>& near = lists[target * per_target + id].items;
      near.clear();
      for (std::size_t p = first; p < last; ++p) {
        const int i = particles[p];
        const std::size_t plate = target - 1;
        const ContactPair pair =
            plate < plates.size()
                ? body_pair(shapes, plates[plate], i)
                : wall_pair(c.walls, static_cast<int>(plate - plates.size()), shapes, i);
        if (pair_gap(c, pair, s).gap < skin) near.push_back(pair);
      }
    }
  }
  std::size_t total = 0;
  for (std::size_t target = 0; target < targets; ++target)
    for (int l = 0; l < team; ++l) total += lists[target * per_target + l].items.size();
  pairs_.reserve(total);
  for (std::size_t target = 0; target < targets; ++target)
    for (int l = 0; l < team; ++l) {
      const std::vector<ContactPair>& part = lists[target * per_target + l].items;
      pairs_.insert(pairs_.end(), part.begin(), part.end());
    }

  // Incidence: each body's pairs in pair order (a counting sort by body).
  incident_first_.assign(shapes.size() + 1, 0);
  for (const ContactPair& pair : pairs_) {
    if (pair.a >= 0) ++incident_first_[static_cast<std::size_t>(pair.a) + 1];
    ++incident_first_[static_cast<std::size_t>(pair.b) + 1];
  }
  for (std::size_t i = 1; i < incident_first_.size(); ++i)
    incident_first_[i] += incident_first_[i - 1];
  incidence_.resize(static_cast<std::size_t>(incident_first_.back()));
  std::vector<int> fill(incident_first_.begin(), incident_first_.end() - 1);
  for (std::size_t k = 0; k < pairs_.size(); ++k) {
    const ContactPair& pair = pairs_[k];
    if (pair.a >= 0) incidence_[fill[pair.a]++] = static_cast<int>(k);
    incidence_[fill[pair.b]++] = static_cast<int>(k);
  }
}

}  // namespace fiberdem
