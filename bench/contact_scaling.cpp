#include "contact_scaling.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>
#include <stdexcept>
#include <unordered_map>

#include "contact/closest_points.hpp"
#include "model/fiber_builder.hpp"

namespace fiberdem {

namespace {

constexpr double radius = 0.5e-3;     // m
constexpr double aspect_ratio = 7.0;  // overall length / diameter
constexpr int elements_per_fiber = 5;
constexpr double target_fraction = 0.15;
constexpr double density = 1200.0;       // kg/m^3, resin
constexpr double velocity_scale = 0.05;  // m/s, per component
constexpr double spin_scale = 10.0;      // rad/s, per component

const ContactMaterial resin{2.5e9, 0.3, 0.5, 0.3};

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

ContactBed make_contact_bed(int elements, std::uint32_t seed, double max_overlap) {
  const double pi = std::numbers::pi;
  const int fibers = std::max(1, elements / elements_per_fiber);
  const double total_length = aspect_ratio * 2.0 * radius;
  const double axis_length = total_length - 2.0 * radius;
  const double element_half = 0.5 * axis_length / elements_per_fiber;
  const double fiber_volume =
      pi * radius * radius * axis_length + 4.0 / 3.0 * pi * std::pow(radius, 3);
  // cylinder of height = diameter: pi R^2 2R = fibers V_f / phi
  const double R = std::cbrt(fibers * fiber_volume / target_fraction / (2.0 * pi));
  const double H = 2.0 * R;
  if (R < total_length) throw std::invalid_argument("make_contact_bed: too few elements");

  ContactBed bed;
  bed.fibers = fibers;
  bed.container_radius = R;
  bed.container_height = H;
  bed.materials = {resin};
  const FiberMaterial fm{density, resin.youngs_modulus, resin.poisson_ratio, 0.1};

  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<std::pair<Vec3, Vec3>> fiber_motion;  // (v, w) per fiber
  const FiberPlacement placement{fibers, elements_per_fiber, radius, axis_length, R,
                                 H,      max_overlap};
  const std::vector<PlacedFiber> placed = place_random_fibers(placement, rng, [&](int) {
    // One draw per declarator (argument order is the compiler's; GCC's kept).
    const double wz = normal(rng), wy = normal(rng), wx = normal(rng);
    const double vz = normal(rng), vy = normal(rng), vx = normal(rng);
    fiber_motion.emplace_back(velocity_scale * Vec3(vx, vy, vz), spin_scale * Vec3(wx, wy, wz));
  });
  const Vec3 axis_z = Vec3::UnitZ();
  for (const PlacedFiber& pf : placed) {
    FiberGeometry g;
    g.start = pf.start;
    g.end = pf.end;
    g.radius = radius;
    g.elements = elements_per_fiber;
    add_fiber(bed.system, g, fm);
  }

  bed.state = bed.system.initial_state();
  for (const FiberRecord& rec : bed.system.fibers()) {
    const int fi = static_cast<int>(&rec - bed.system.fibers().data());
    const auto& [v, w] = fiber_motion[fi];
    Vec3 centre = Vec3::Zero();
    for (int i = 0; i < rec.elements; ++i) centre += bed.state.x[rec.first_body + i];
    centre /= rec.elements;
    for (int i = 0; i < rec.elements; ++i) {
      const int b = rec.first_body + i;
      bed.state.v[b] = v + w.cross(bed.state.x[b] - centre);
      bed.state.w[b] = w;
      ContactShape& shape = bed.shapes.emplace_back(
          ContactShape{ContactShape::Kind::element, radius, element_half, axis_z, 0, fi, i});
      shape.centre_offset = rec.axis_midpoint(i).z();
    }
  }
  bed.inertia = bed.system.inertia();
  ContactWall floor;
  floor.kind = ContactWall::Kind::plane;
  floor.plane = Plane{Vec3::Zero(), Vec3::UnitZ()};
  ContactWall side;
  side.kind = ContactWall::Kind::cylinder;
  side.cylinder = Cylinder{Vec3::Zero(), Vec3::UnitZ(), R};
  bed.walls = {floor, side};
  bed.solid_fraction = fibers * fiber_volume / (pi * R * R * H);
  // The fastest element moves half the skin (the rebuild threshold) in about 15 steps.
  double vmax = 0.0;
  for (const Vec3& v : bed.state.v) vmax = std::max(vmax, v.norm());
  bed.settings.skin = 0.5 * radius;
  bed.dt = 0.5 * bed.settings.skin / (15.0 * (vmax + spin_scale * element_half));
  return bed;
}

void advance_contact_bed(State& s, double dt) {
  const int n = static_cast<int>(s.size());
#pragma omp parallel for schedule(static) if (n > 20000)
  for (int i = 0; i < n; ++i) {
    s.x[i] += dt * s.v[i];
    s.q[i] = (quat_exp(dt * s.w[i]) * s.q[i]).normalized();
  }
}

std::vector<ContactScalingRow> run_contact_scaling(const ContactScalingOptions& options) {
  using clock = std::chrono::steady_clock;
  const int saved_threads = omp_get_max_threads();
  std::vector<ContactScalingRow> rows;
  for (int n : options.sizes) {
    ContactBed bed = make_contact_bed(n);
    ContactScalingRow row;
    row.elements = static_cast<int>(bed.shapes.size());
    row.fibers = bed.fibers;
    row.solid_fraction = bed.solid_fraction;
    for (std::size_t i = 0; i < bed.shapes.size(); ++i) {
      const Vec3 axis = bed.state.q[i] * Vec3(0.0, 0.0, bed.shapes[i].half_length);
      const SpheroCylinder el{bed.state.x[i] - axis, bed.state.x[i] + axis, radius};
      row.wall_contacts += plane_element_contacts(bed.walls[0].plane, el).count > 0;
      row.wall_contacts += cylinder_element_contacts(bed.walls[1].cylinder, el).count > 0;
    }

    // Verlet-list build: ContactModel construction, less that of a model without bodies (the
    // material mixing root-finds), best of 3.
    omp_set_num_threads(1);
    double build = 1e300, empty = 1e300;
    for (int rep = 0; rep < 3; ++rep) {
      auto t0 = clock::now();
      ContactModel m0(std::vector<ContactShape>{}, std::vector<BodyInertia>{}, bed.walls,
                      bed.materials, bed.settings, State());
      empty = std::min(empty, seconds_since(t0));
      t0 = clock::now();
      ContactModel m(bed.shapes, bed.inertia, bed.walls, bed.materials, bed.settings, bed.state);
      build = std::min(build, seconds_since(t0));
      row.pairs = m.statistics().candidate_pairs;
    }
    row.build_per_element = std::max(0.0, build - empty) / row.elements;

    for (int threads : {1, options.threads}) {
      omp_set_num_threads(threads);
      ContactModel model(bed.shapes, bed.inertia, bed.walls, bed.materials, bed.settings,
                         bed.state);
      State s = bed.state;
      double t = 0.0;
      model.commit_step(t, 0.0, s);  // the initial contacts (their history starts now)
      if (threads == 1) row.active_contacts = model.statistics().active_contacts;
      time_contact_steps(model, s, t, bed.dt, 0.0, 2);  // warm-up
      (threads == 1 ? row.serial : row.parallel) =
          time_contact_steps(model, s, t, bed.dt, options.min_seconds, options.min_steps);
    }
    rows.push_back(row);
  }
  omp_set_num_threads(saved_threads);
  return rows;
}

void print_contact_scaling(const ContactScalingOptions& options) {
  double load = -1.0;
  if (std::FILE* f = std::fopen("/proc/loadavg", "r")) {
    if (std::fscanf(f, "%lf", &load) != 1) load = -1.0;
    std::fclose(f);
  }
  fmt::print(
      "contact_scaling: random loose beds of fibers (aspect ratio 7, r = 0.5 mm, 5 elements),\n"
      "  phi = 0.15 in a cylinder with a floor; ContactModel add_forces + commit_step per step,\n"
      "  state moved kinematically (x += v dt, no physics); {} processors, load average {:.1f}\n"
      "  (the {}-thread column needs an otherwise idle machine; OMP_WAIT_POLICY=passive helps a "
      "busy one)\n",
      omp_get_num_procs(), load, options.threads);
  const std::vector<ContactScalingRow> rows = run_contact_scaling(options);
  fmt::print(
      "  {:>7} {:>7} {:>5} {:>9} {:>8} {:>6} {:>9} | {:>11} {:>11} {:>6} | {:>11} {:>6} {:>7}\n",
      "N", "fibers", "phi", "pairs", "active", "wall", "build", "step 1T", "(forces)", "steps",
      fmt::format("step {}T", options.threads), "steps", "speedup");
  fmt::print(
      "  {:>7} {:>7} {:>5} {:>9} {:>8} {:>6} {:>9} | {:>11} {:>11} {:>6} | {:>11} {:>6} {:>7}\n",
      "", "", "", "", "", "", "[us/el]", "[us/el]", "[us/el]", "(rebld)", "[us/el]", "(rebld)", "");
  for (const ContactScalingRow& r : rows) {
    const double el = r.elements;
    const double s1 = r.serial.total() / (el * r.serial.steps);
    const double s2 = r.parallel.total() / (el * r.parallel.steps);
    fmt::print(
        "  {:>7} {:>7} {:>5.3f} {:>9} {:>8} {:>6} {:>9.4f} | {:>11.4f} {:>11.4f} {:>6} | {:>11.4f} "
        "{:>6} {:>7.2f}\n",
        r.elements, r.fibers, r.solid_fraction, r.pairs, r.active_contacts, r.wall_contacts,
        1e6 * r.build_per_element, 1e6 * s1, 1e6 * r.serial.add_forces / (el * r.serial.steps),
        fmt::format("{}({})", r.serial.steps, r.serial.rebuilds), 1e6 * s2,
        fmt::format("{}({})", r.parallel.steps, r.parallel.rebuilds), s1 / s2);
  }
  if (rows.size() >= 2) {
    const ContactScalingRow &a = rows.front(), &b = rows.back();
    auto per = [](const ContactScalingRow& r, const ContactStepTiming& s) {
      return s.total() / (static_cast<double>(r.elements) * s.steps);
    };
    fmt::print(
        "  growth of time per element-step from N = {} to {} ({}x the elements): {:.2f} (1T), "
        "{:.2f} ({}T); 1 = linear\n",
        a.elements, b.elements, b.elements / a.elements, per(b, b.serial) / per(a, a.serial),
        per(b, b.parallel) / per(a, a.parallel), options.threads);
    bool any_active = true;
    for (const ContactScalingRow& r : rows) any_active = any_active && r.active_contacts > 0;
    fmt::print("  active contacts > 0 in every bed: {}\n", any_active ? "yes" : "NO");
  }
}

}  // namespace fiberdem
