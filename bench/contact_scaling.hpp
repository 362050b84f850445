#pragma once
/// Contact search plus force evaluation per step for random loose fiber beds (the issue's
/// scaling benchmark): time per element and step for 1e3, 1e4 and 1e5 elements, serial and with
/// 2 OpenMP threads.
///
/// The bed: straight fibers of aspect ratio 7 (overall length 7 mm incl. the caps, radius
/// 0.5 mm, 5 elements each) placed by random sequential addition with uniform random centres and
/// orientations inside a cylinder (height = diameter, a fixed bottom plane and the cylinder as
/// ContactWalls) sized so the solid volume fraction is 0.15. A new fiber is accepted when it
/// overlaps nothing by more than `max_overlap` times the radius, so the bed is loose but has real
/// contacts. Each fiber gets a random small rigid-body velocity (translation and spin). The
/// state is then moved kinematically between steps (x += v dt, q = exp(w dt) q, no physics),
/// so the Verlet list gets rebuilt as in a run.
///
/// Timed per step: ContactModel::add_forces and ContactModel::commit_step (which includes the
/// rebuild check and, when due, the list rebuild), i.e. the whole explicit contact cost of a step.

#include <chrono>
#include <cstdint>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "app/fiber_placement.hpp"
#include "contact/contact_model.hpp"
#include "model/dem_system.hpp"

namespace fiberdem {

struct ContactBed {
  DemSystem system;  ///< the fibers (bodies, bonds); the contact benchmark uses its bodies only
  std::vector<ContactShape> shapes;
  std::vector<BodyInertia> inertia;  ///< per body (contact-point effective masses)
  std::vector<ContactWall> walls;
  std::vector<ContactMaterial> materials;
  ContactSettings settings;
  State state;      ///< initial state, with the random velocities
  double dt = 0.0;  ///< s, kinematic step between force evaluations
  int fibers = 0;
  double container_radius = 0.0;  ///< m
  double container_height = 0.0;  ///< m
  double solid_fraction = 0.0;    ///< achieved (fibers placed / container volume)
};

/// A bed of about `elements` elements (a multiple of 5), deterministic for a seed.
/// max_overlap: the largest overlap a placed fiber may have with what is already there, in
/// fiber radii.
ContactBed make_contact_bed(int elements, std::uint32_t seed = 1, double max_overlap = 0.25);

/// Kinematic move: x += v dt, q = exp(w dt) q (velocities unchanged).
void advance_contact_bed(State& s, double dt);

struct ContactStepTiming {
  int steps = 0;
  double add_forces = 0.0;  ///< s, total over the steps
  double commit = 0.0;      ///< s, total over the steps
  std::int64_t rebuilds = 0;
  std::int64_t active_contacts = 0;  ///< at the last commit
  double total() const { return add_forces + commit; }
};

/// Runs steps on `model` from state `s` (moved in place), with time level `t` (advanced), until
/// at least `min_seconds` of timed work and `min_steps` steps are done.
template <class Model>
ContactStepTiming time_contact_steps(Model& model, State& s, double& t, double dt,
                                     double min_seconds, int min_steps) {
  using clock = std::chrono::steady_clock;
  ContactStepTiming r;
  Forces f;
  const std::int64_t builds0 = model.statistics().list_builds;
  while (r.steps < min_steps || r.total() < min_seconds) {
    f.reset(s.size());
    const auto t0 = clock::now();
    model.add_forces(t, s, f);
    const auto t1 = clock::now();
    advance_contact_bed(s, dt);
    t += dt;
    const auto t2 = clock::now();
    model.commit_step(t, dt, s);
    const auto t3 = clock::now();
    r.add_forces += std::chrono::duration<double>(t1 - t0).count();
    r.commit += std::chrono::duration<double>(t3 - t2).count();
    ++r.steps;
  }
  r.rebuilds = model.statistics().list_builds - builds0;
  r.active_contacts = model.statistics().active_contacts;
  return r;
}

struct ContactScalingRow {
  int elements = 0;
  int fibers = 0;
  double solid_fraction = 0.0;
  std::int64_t pairs = 0;              ///< candidate pairs in the Verlet list at the start
  std::int64_t active_contacts = 0;    ///< after the first commit
  std::int64_t wall_contacts = 0;      ///< of which with the plane or the cylinder
  double build_per_element = 0.0;      ///< s: one Verlet-list build (ContactModel construction)
  ContactStepTiming serial, parallel;  ///< 1 thread, 2 threads
};

struct ContactScalingOptions {
  std::vector<int> sizes{1000, 10000, 100000};
  double min_seconds = 1.0;  ///< timed work per size and thread count
  int min_steps = 45;
  int threads = 2;
};

std::vector<ContactScalingRow> run_contact_scaling(const ContactScalingOptions& options);

/// Runs and prints the table (for `fiberdem bench`).
void print_contact_scaling(const ContactScalingOptions& options);

}  // namespace fiberdem
