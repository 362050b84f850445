#include "app/packing_metrics.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <set>
#include <unordered_map>

#include "app/packing_file.hpp"

namespace fiberdem {

using nlohmann::json;

namespace {

/// Squared distance from p to segment [a, b].
double squared_distance(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double len2 = ab.squaredNorm();
  const double u = len2 > 0.0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + u * ab - p).squaredNorm();
}

/// Fiber index of each body (-1: not a fiber element).
std::vector<int> fiber_of_body(const DemSystem& sys) {
  std::vector<int> fiber(sys.body_count(), -1);
  for (std::size_t f = 0; f < sys.fibers().size(); ++f) {
    const FiberRecord& rec = sys.fibers()[f];
    for (int e = 0; e < rec.elements; ++e)
      fiber[static_cast<std::size_t>(rec.first_body + e)] = static_cast<int>(f);
  }
  return fiber;
}

}  // namespace

std::vector<WorldCapsule> element_capsules(const DemSystem& sys, const State& s) {
  std::vector<WorldCapsule> caps;
  for (const FiberRecord& f : sys.fibers())
    for (int e = 0; e < f.elements; ++e) {
      const auto i = static_cast<std::size_t>(f.first_body + e);
      const Quat q = s.q[i].normalized();
      caps.push_back({s.x[i] + q * f.element_start(e), s.x[i] + q * f.element_end(e), f.radius});
    }
  return caps;
}

double lattice_packing_fraction(const std::vector<WorldCapsule>& capsules, const CoreRegion& region,
                                double spacing) {
  if (!(region.radius > 0.0) || !(region.z_max > region.z_min) || capsules.empty()) return 0.0;
  // Capsules binned by the cells their bounding boxes cover (cell = spacing * k).
  double reach = 0.0;
  for (const WorldCapsule& c : capsules) reach = std::max(reach, c.radius);
  const double cell = std::max(4.0 * reach, 8.0 * spacing);
  auto cell_of = [&](double v) { return static_cast<int>(std::floor(v / cell)); };
  auto key = [](int i, int j, int k) {
    return (static_cast<std::uint64_t>(i + (1 << 20)) << 42) |
           (static_cast<std::uint64_t>(j + (1 << 20)) << 21) |
           static_cast<std::uint64_t>(k + (1 << 20));
  };
  std::unordered_map<std::uint64_t, std::vector<int>> grid;
  for (std::size_t n = 0; n < capsules.size(); ++n) {
    const WorldCapsule& c = capsules[n];
    const Vec3 lo = c.a.cwiseMin(c.b) - Vec3::Constant(c.radius);
    const Vec3 hi = c.a.cwiseMax(c.b) + Vec3::Constant(c.radius);
    for (int i = cell_of(lo.x()); i <= cell_of(hi.x()); ++i)
      for (int j = cell_of(lo.y()); j <= cell_of(hi.y()); ++j)
        for (int k = cell_of(lo.z()); k <= cell_of(hi.z()); ++k)
          grid[key(i, j, k)].push_back(static_cast<int>(n));
  }
  std::int64_t inside = 0, total = 0;
  const double R = region.radius;
  const auto n_xy = static_cast<int>(std::floor(2.0 * R / spacing));
  const auto n_z = static_cast<int>(std::floor((region.z_max - region.z_min) / spacing));
  for (int iz = 0; iz < n_z; ++iz) {
    const double z = region.z_min + (iz + 0.5) * spacing;
    for (int ix = 0; ix < n_xy; ++ix) {
      const double x = -R + (ix + 0.5) * spacing;
      for (int iy = 0; iy < n_xy; ++iy) {
        const double y = -R + (iy + 0.5) * spacing;
        if (x * x + y * y > R * R) continue;
        ++total;
        const Vec3 p(x, y, z);
        const auto it = grid.find(key(cell_of(x), cell_of(y), cell_of(z)));
        if (it == grid.end()) continue;
        for (int n : it->second) {
          const WorldCapsule& c = capsules[static_cast<std::size_t>(n)];
          if (squared_distance(p, c.a, c.b) <= c.radius * c.radius) {
            ++inside;
            break;
          }
        }
      }
    }
  }
  return total > 0 ? static_cast<double>(inside) / static_cast<double>(total) : 0.0;
}

json packing_report(const BuiltModel& model, const State& s, double t, double container_radius,
                    double floor_z, std::optional<double> plate_z) {
  const double pi = std::numbers::pi;
  const DemSystem& sys = *model.system;
  const std::vector<WorldCapsule> caps = element_capsules(sys, s);
  double d_f = 0.0, fiber_volume = 0.0, top = floor_z;
  for (const FiberRecord& f : sys.fibers()) {
    d_f = std::max(d_f, 2.0 * f.radius);
    const double axis = f.elements * f.element_length;
    fiber_volume += pi * f.radius * f.radius * axis + 4.0 / 3.0 * pi * std::pow(f.radius, 3);
  }
  for (const WorldCapsule& c : caps) top = std::max(top, std::max(c.a.z(), c.b.z()) + c.radius);
  const double H0 = (plate_z ? *plate_z : top) - floor_z;
  const double area = pi * container_radius * container_radius;
  const double phi_bulk = fiber_volume / (area * H0);
  const CoreRegion core{container_radius - 2.0 * d_f, floor_z + 2.0 * d_f,
                        floor_z + H0 - 2.0 * d_f};
  const bool has_core = core.radius > 0.0 && core.z_max > core.z_min;
  const double phi = has_core ? lattice_packing_fraction(caps, core, d_f / 8.0) : phi_bulk;

  // Tilt of each fiber's chord.
  std::vector<double> theta;
  std::vector<int> histogram(9, 0);
  for (const FiberRecord& f : sys.fibers()) {
    const auto b0 = static_cast<std::size_t>(f.start_body());
    const auto b1 = static_cast<std::size_t>(f.tip_body());
    const Vec3 chord = (s.x[b1] + s.q[b1].normalized() * f.tip_anchor()) -
                       (s.x[b0] + s.q[b0].normalized() * f.start_anchor());
    const double deg = std::asin(std::min(1.0, std::abs(chord.z()) / chord.norm())) * 180.0 / pi;
    theta.push_back(deg);
    histogram[static_cast<std::size_t>(std::min(8, static_cast<int>(deg / 10.0)))]++;
  }
  double mean = 0.0, var = 0.0;
  for (double v : theta) mean += v / static_cast<double>(theta.size());
  for (double v : theta) var += (v - mean) * (v - mean) / static_cast<double>(theta.size());

  // Contacts and support forces.
  const std::vector<int> fiber = fiber_of_body(sys);
  int plate = -1;
  for (const auto& [name, body] : model.plate_bodies)
    if (name == "source") plate = body;
  std::int64_t fiber_points = 0, floor_points = 0, wall_points = 0, plate_points = 0;
  std::set<std::pair<int, int>> fiber_pairs;
  double floor_force = 0.0, wall_vertical = 0.0;
  if (model.contacts) {
    for (const ContactForceSample& c : model.contacts->contact_forces(t, s)) {
      const int fa = fiber[static_cast<std::size_t>(c.body_a)];
      const int fb = c.body_b >= 0 ? fiber[static_cast<std::size_t>(c.body_b)] : -1;
      if (fa >= 0 && fb >= 0) {
        ++fiber_points;
        fiber_pairs.insert(std::minmax(fa, fb));
      } else if (c.body_b == -1 - floor_wall) {
        ++floor_points;
        floor_force += c.normal_force;
      } else if (c.body_b == -1 - container_wall) {
        ++wall_points;
        wall_vertical += -c.force_on_b.z();  // on the fiber, upward positive
      } else if (c.body_a == plate || c.body_b == plate) {
        ++plate_points;
      }
    }
  }
  double weight = 0.0;
  const double g = sys.gravity().norm();
  for (std::size_t b = 0; b < s.size(); ++b)
    if (sys.inertia()[b].motion != Motion::fixed) weight += sys.inertia()[b].mass * g;
  const auto n = static_cast<double>(sys.fibers().size());
  json hist = json::array();
  for (std::size_t k = 0; k < histogram.size(); ++k)
    hist.push_back({{"from_deg", 10 * k}, {"to_deg", 10 * (k + 1)}, {"fibers", histogram[k]}});
  return {{"phi", phi},
          {"phi_region",
           {{"radius", has_core ? core.radius : container_radius},
            {"z_min", has_core ? core.z_min : floor_z},
            {"z_max", has_core ? core.z_max : floor_z + H0},
            {"lattice_spacing", d_f / 8.0},
            {"note", has_core ? "core: 2 fiber diameters from wall, floor and top"
                              : "bed thinner than 4 diameters: bulk value"}}},
          {"phi_bulk", phi_bulk},
          {"H0", H0},
          {"fibers", sys.fibers().size()},
          {"fiber_diameter", d_f},
          {"fiber_volume", fiber_volume},
          {"theta_mean_deg", mean},
          {"theta_std_deg", std::sqrt(var)},
          {"theta_histogram", hist},
          {"contacts_per_fiber", n > 0 ? 2.0 * static_cast<double>(fiber_points) / n : 0.0},
          {"coordination_number", n > 0 ? 2.0 * static_cast<double>(fiber_pairs.size()) / n : 0.0},
          {"contact_points",
           {{"fiber_fiber", fiber_points},
            {"floor", floor_points},
            {"container", wall_points},
            {"plate", plate_points}}},
          {"support",
           {{"weight_N", weight},
            {"floor_force_N", floor_force},
            {"container_vertical_force_N", wall_vertical},
            {"floor_share", weight > 0.0 ? floor_force / weight : 0.0}}}};
}

}  // namespace fiberdem
