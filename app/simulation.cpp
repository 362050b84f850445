#include "simulation.hpp"

#include "app/spec_json.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <ostream>
#include <stdexcept>
#include <utility>

namespace fiberdem {

std::size_t SimulationResult::column(const std::string& name) const {
  for (std::size_t i = 0; i < columns.size(); ++i)
    if (columns[i] == name) return i;
  throw std::out_of_range("no time-series column " + name);
}

std::vector<double> SimulationResult::series(const std::string& name) const {
  const std::size_t c = column(name);
  std::vector<double> s;
  s.reserve(rows.size());
  for (const auto& r : rows) s.push_back(r[c]);
  return s;
}

std::vector<std::string> timeseries_columns(const BuiltModel& model,
                                            const std::vector<std::string>& extra) {
  std::vector<std::string> c{"t"};
  if (model.record_fiber_tips)
    for (std::size_t i = 0; i < model.system->fibers().size(); ++i)
      for (const char* axis : {"x", "y", "z"}) c.push_back(fmt::format("fiber{}.tip.{}", i, axis));
  for (std::size_t i = 0; i < model.sphere_bodies.size(); ++i)
    for (const char* q : {"x", "y", "z", "vx", "vy", "vz", "wx", "wy", "wz"})
      c.push_back(fmt::format("sphere{}.{}", i, q));
  for (const auto& [name, target] : model.plane_targets)
    c.push_back(fmt::format("plane.{}.force", name));
  c.insert(c.end(), extra.begin(), extra.end());
  for (const char* e :
       {"kinetic", "bond", "contact", "dissipated", "dissipated_bond", "external_work", "balance"})
    c.push_back(fmt::format("energy.{}", e));
  return c;
}

namespace {

/// energy.balance = kinetic + bond + contact + dissipated - external_work - (its initial value):
/// zero up to integration error when the energy budget closes.
std::vector<double> sample(const BuiltModel& model, const Integrator& integ, double e0,
                           const RunOptions& options) {
  const DemSystem& sys = *model.system;
  const State& s = integ.state();
  const double t = integ.time();
  std::vector<double> row{t};
  if (model.record_fiber_tips)
    for (std::size_t i = 0; i < sys.fibers().size(); ++i) {
      const Vec3 tip = sys.fiber_tip(s, i);
      row.insert(row.end(), {tip.x(), tip.y(), tip.z()});
    }
  for (const int b : model.sphere_bodies)
    for (const Vec3* v : {&s.x[b], &s.v[b], &s.w[b]})
      row.insert(row.end(), {v->x(), v->y(), v->z()});
  if (!model.plane_targets.empty()) {
    const std::vector<double> f = model.contacts->target_normal_forces(t, s);
    for (const auto& [name, target] : model.plane_targets) row.push_back(f[target]);
  }
  if (options.extra_sample) {
    const std::vector<double> extra = options.extra_sample(s, t);
    if (extra.size() != options.extra_columns.size())
      throw std::logic_error("RunOptions::extra_sample: wrong number of values");
    row.insert(row.end(), extra.begin(), extra.end());
  }
  const double kinetic = kinetic_energy(s, sys.inertia());
  const PotentialEnergies pe = sys.potential_energies(t, s);
  const EnergyLedger ledger = integ.ledger();
  const double total = kinetic + pe.bond + pe.contact + ledger.dissipated - ledger.external_work;
  row.insert(row.end(), {kinetic, pe.bond, pe.contact, ledger.dissipated, ledger.bond_dissipated,
                         ledger.external_work, total - e0});
  return row;
}

double quaternion_drift(const State& s) {
  double d = 0.0;
  for (const Quat& q : s.q) d = std::max(d, std::abs(q.norm() - 1.0));
  return d;
}

/// Floor of the energy scale (simulation.hpp), J: the kinetic energy of the vibrations that
/// error control leaves unresolved, over the motions each body has (a plate only translates
/// along its axis, a fixed body not at all). A fiber element's stiffest bond mode (rate omega)
/// with the position error that the error test accepts, rtol |x| + atol_x, moves at
/// omega rtol |x| + atol_v per component (likewise omega rtol + atol_w for rotation,
/// |q_k| <= 1); spheres and plates have no bond mode and count with atol_v, atol_w only. rtol
/// counts for the error-controlled methods only.
double tolerance_energy(const State& s, const DemSystem& sys, const Tolerances& tol, double rtol) {
  const std::vector<BodyInertia>& inertia = sys.inertia();
  std::vector<double> rate(s.size(), 0.0);
  // rate_scale() is a Gershgorin bound over every bond: once per sample, not once per element.
  const double fiber_rate = rtol > 0.0 ? rtol * sys.rate_scale() : 0.0;
  for (const FiberRecord& f : sys.fibers())
    for (int e = 0; e < f.elements; ++e)
      rate[static_cast<std::size_t>(f.first_body + e)] = fiber_rate;
  double e = 0.0;
  for (std::size_t b = 0; b < s.size(); ++b) {
    const BodyInertia& in = inertia[b];
    if (in.motion == Motion::fixed) continue;
    for (int i = 0; i < 3; ++i) {
      const double ev = tol.velocity + rate[b] * std::abs(s.x[b][i]);
      e += 0.5 * in.mass * ev * ev / (in.motion == Motion::along_axis ? 3.0 : 1.0);
    }
    if (in.motion == Motion::along_axis) continue;
    const double ew = tol.angular_velocity + rate[b];
    e += 0.5 * in.moments.sum() * ew * ew / (in.motion == Motion::planar ? 3.0 : 1.0);
  }
  return std::max(e, 1e-300);
}

/// The energy scale of one sample (simulation.hpp), from the row's energy columns.
double sample_energy_scale(const std::vector<double>& row) {
  // ..., kinetic, bond, contact, dissipated, dissipated_bond, work, balance
  const std::size_t n = row.size();
  const double kinetic = row[n - 7], bond = row[n - 6], contact = row[n - 5];
  const double dissipated = row[n - 4], work = row[n - 2];
  return std::max({kinetic + bond + contact, dissipated, std::abs(work)});
}

/// Body with the largest kinetic energy, and that energy.
std::pair<std::size_t, double> most_kinetic_body(const State& s,
                                                 const std::vector<BodyInertia>& inertia) {
  std::pair<std::size_t, double> best{0, -1.0};
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Vec3 iw = world_inertia(s.q[i], inertia[i].moments) * s.w[i];
    const double e = 0.5 * inertia[i].mass * s.v[i].squaredNorm() + 0.5 * s.w[i].dot(iw);
    if (!(e <= best.second)) best = {i, e};  // a NaN wins: it is what went wrong
  }
  return best;
}

}  // namespace

std::string body_label(const BuiltModel& model, std::size_t body) {
  const DemSystem& sys = *model.system;
  for (std::size_t f = 0; f < sys.fibers().size(); ++f) {
    const FiberRecord& rec = sys.fibers()[f];
    const auto first = static_cast<std::size_t>(rec.first_body);
    if (body >= first && body < first + static_cast<std::size_t>(rec.elements))
      return fmt::format("fiber {} element {}", f, body - first);
  }
  for (std::size_t i = 0; i < model.sphere_bodies.size(); ++i)
    if (static_cast<std::size_t>(model.sphere_bodies[i]) == body)
      return fmt::format("sphere {}", i);
  for (const auto& [name, b] : model.plate_bodies)
    if (static_cast<std::size_t>(b) == body) return fmt::format("plane '{}'", name);
  return fmt::format("body {}", body);
}

namespace {

/// The contact model's saved history and list poses, for a checkpoint.
void save_contacts(const BuiltModel& model, RunCheckpoint& c) {
  c.contacts.clear();
  c.list_state.reset();
  if (!model.contacts) return;
  c.contacts = model.contacts->saved_history();
  c.list_state = model.contacts->list_state();
}

}  // namespace

std::string contact_wall_label(const BuiltModel& model, int wall) {
  return wall >= 0 && static_cast<std::size_t>(wall) < model.wall_labels.size()
             ? model.wall_labels[static_cast<std::size_t>(wall)]
             : fmt::format("wall {}", wall);
}

SimulationResult simulate(const CaseSpec& spec, BuiltModel& model, const RunOptions& options) {
  using clock = std::chrono::steady_clock;
  const auto wall0 = clock::now();
  DemSystem& sys = *model.system;
  SimulationResult result;
  result.columns = timeseries_columns(model, options.extra_columns);
  result.critical_steps = sys.critical_steps();
  result.tolerances = resolve_tolerances(model.integrator, sys);
  result.method = model.integrator.method;

  const RunCheckpoint* restart = options.restart;
  std::unique_ptr<Integrator> integrator;
  double wall_before = 0.0;  // wall seconds of the run before the restart
  SolverStats stats_before;
  if (restart) {
    const IntegratorSnapshot& snap = restart->integrator;
    if (restart->columns != result.columns)
      throw std::runtime_error(
          "checkpoint: its time-series columns are not this run's (another model or recorder)");
    if (snap.state.size() != sys.body_count())
      throw std::runtime_error(fmt::format("checkpoint: {} bodies, the model has {}",
                                           snap.state.size(), sys.body_count()));
    if (model.contacts)
      model.contacts->restore_history(restart->contacts, snap.state,
                                      restart->list_state ? &*restart->list_state : nullptr);
    else if (!restart->contacts.empty())
      throw std::runtime_error("checkpoint: contact records, but the model has no contacts");
    integrator = make_integrator(model.integrator, sys, snap.state, snap.t);
    integrator->restore(snap);
    result.rows = restart->rows;
    wall_before = restart->wall_time;
    stats_before = restart->stats;
  } else {
    integrator = make_integrator(model.integrator, sys, sys.initial_state(), 0.0);
  }
  if (auto* verlet = dynamic_cast<const VelocityVerletIntegrator*>(integrator.get()))
    result.explicit_step = verlet->step_size();

  const double duration = spec.run.duration;
  const double interval =
      spec.run.output_interval > 0.0 ? spec.run.output_interval : duration / 100.0;
  const auto frames = static_cast<int>(std::ceil(duration / interval * (1.0 - 1e-12)));
  const double controlled_rtol = result.method == "explicit" ? 0.0 : model.integrator.rtol;
  const auto floor = [&] {
    return tolerance_energy(integrator->state(), sys, result.tolerances, controlled_rtol);
  };
  double e0 = 0.0, energy_scale = 0.0;
  int first_frame = 1;
  if (restart) {
    if (restart->next_frame > frames)
      throw std::runtime_error(fmt::format(
          "checkpoint at t = {:.9g} s: nothing left to run (run.duration = {:.9g} s; a longer "
          "duration continues it)",
          restart->time, duration));
    e0 = restart->e0;
    energy_scale = restart->energy_scale;
    result.max_energy_imbalance = restart->max_energy_imbalance;
    result.max_quaternion_drift = restart->max_quaternion_drift;
    result.max_overlap_ratio = restart->max_overlap_ratio;
    result.critical_steps.contact =
        std::min(result.critical_steps.contact, restart->contact_critical_step);
    first_frame = restart->next_frame;
  } else {
    // The energies of the first sample set e0; extra_sample sees t0 once.
    std::vector<double> first = sample(model, *integrator, 0.0, options);
    e0 = first.back();
    first.back() = 0.0;
    result.rows.push_back(std::move(first));
    energy_scale = std::max(floor(), sample_energy_scale(result.rows.back()));
    if (options.on_output) options.on_output(integrator->state(), 0.0, 0);
  }

  const auto wall = [&] {
    return wall_before + std::chrono::duration<double>(clock::now() - wall0).count();
  };
  // A checkpoint of the run as it stands after `next_frame - 1` samples; its rows are filled
  // in when it is written (they only grow), from result.rows.
  const auto make_checkpoint = [&](const char* reason, int next_frame) {
    RunCheckpoint c = options.checkpoint_base;
    if (c.inputs.is_null()) c.inputs = case_json(spec);
    c.reason = reason;
    c.time = result.rows[static_cast<std::size_t>(next_frame - 1)][0];
    c.next_frame = next_frame;
    c.e0 = e0;
    c.energy_scale = energy_scale;
    c.max_energy_imbalance = result.max_energy_imbalance;
    c.max_quaternion_drift = result.max_quaternion_drift;
    c.max_overlap_ratio = result.max_overlap_ratio;
    c.contact_critical_step = result.critical_steps.contact;
    c.wall_time = wall();
    c.columns = result.columns;
    c.stats = combine_stats(stats_before, integrator->stats());
    c.integrator = integrator->snapshot();
    save_contacts(model, c);
    if (options.save_recorders) c.recorders = options.save_recorders();
    return c;
  };
  const auto with_rows = [&](RunCheckpoint c) {
    c.rows.assign(result.rows.begin(), result.rows.begin() + c.next_frame);
    return c;
  };
  RunCheckpoint last_good = make_checkpoint("periodic", first_frame);
  auto last_checkpoint = clock::now();

  auto last_report = clock::now();
  for (int frame = first_frame; frame <= frames; ++frame) {
    const double t_out = std::min(duration, frame * interval);
    try {
      integrator->advance_to(t_out);
    } catch (const IntegrationError& e) {
      result.failed = true;
      // Where: the body the method names, else the fastest one at the last good step.
      std::string where;
      if (e.body >= 0) {
        where = fmt::format("; on {}", body_label(model, static_cast<std::size_t>(e.body)));
      } else {
        const auto [body, kinetic] = most_kinetic_body(integrator->state(), sys.inertia());
        where = fmt::format("; largest kinetic energy at the last good step in {} ({:.4g} J)",
                            body_label(model, body), kinetic);
      }
      result.error = fmt::format("{} integrator failed at t = {:.9g} s: {}{}", integrator->name(),
                                 e.t, e.what(), where);
      // The integrator keeps its last accepted step, which the contact history matches.
      last_good = make_checkpoint("failed", frame);
      break;
    }
    result.rows.push_back(sample(model, *integrator, e0, options));
    // Energy check (simulation.hpp): energy created, not lost; a NaN balance fails it too.
    energy_scale = std::max({energy_scale, floor(), sample_energy_scale(result.rows.back())});
    const double balance = result.rows.back().back();
    const double imbalance = std::abs(balance) / energy_scale;
    result.max_energy_imbalance =
        std::isnan(imbalance) ? imbalance : std::max(result.max_energy_imbalance, imbalance);
    if (!(balance <= spec.run.energy_tolerance * energy_scale)) {
      const auto [body, kinetic] = most_kinetic_body(integrator->state(), sys.inertia());
      result.failed = true;
      result.error = fmt::format(
          "{}: energy balance {:.4g} J exceeds {:g} x energy scale {:.4g} J "
          "(run.energy_tolerance) at t = {:.9g} s: the energy budget no longer closes (an "
          "unstable step or an energy source); largest kinetic energy in {} ({:.4g} J)",
          integrator->name(), balance, spec.run.energy_tolerance, energy_scale, integrator->time(),
          body_label(model, body), kinetic);
      last_good.reason = "failed";
      break;
    }
    if (model.contacts) {
      const DeepestOverlap d = model.contacts->deepest_overlap(integrator->state());
      result.max_overlap_ratio = std::max(result.max_overlap_ratio, d.ratio);
      if (!(d.ratio <= spec.run.max_overlap)) {
        result.failed = true;
        result.error = fmt::format(
            "{}: interpenetration at t = {:.9g} s: the contact of {} with {} at ({:.6g}, {:.6g}, "
            "{:.6g}) m overlaps by {:.4g} m, {:.3g} of its curvature radius R* (run.max_overlap = "
            "{:g}): the step or the contact stiffness no longer keeps the bodies apart",
            integrator->name(), integrator->time(),
            body_label(model, static_cast<std::size_t>(d.body_a)),
            d.body_b < 0 ? contact_wall_label(model, -1 - d.body_b)
                         : body_label(model, static_cast<std::size_t>(d.body_b)),
            d.point.x(), d.point.y(), d.point.z(), d.overlap, d.ratio, spec.run.max_overlap);
        last_good.reason = "failed";
        break;
      }
      result.critical_steps.contact = std::min(
          result.critical_steps.contact, model.contacts->unclipped_step_limit(integrator->state()));
    }
    result.max_quaternion_drift =
        std::max(result.max_quaternion_drift, quaternion_drift(integrator->state()));
    if (options.on_output) options.on_output(integrator->state(), t_out, frame);
    const auto now = clock::now();
    if (options.stop_requested && options.stop_requested()) {
      result.interrupted = true;
      result.error = fmt::format("interrupted at t = {:.9g} s", t_out);
      last_good = make_checkpoint("interrupted", frame + 1);
      break;
    }
    if (!options.checkpoint_file.empty() && frame < frames &&
        std::chrono::duration<double>(now - last_checkpoint).count() >=
            options.checkpoint_interval) {
      last_good = make_checkpoint("periodic", frame + 1);
      write_checkpoint_file(options.checkpoint_file, with_rows(last_good));
      last_checkpoint = clock::now();
    }
    if (options.progress &&
        std::chrono::duration<double>(now - last_report).count() > options.progress_interval) {
      const double elapsed = std::chrono::duration<double>(now - wall0).count();
      const double t_start = result.rows[static_cast<std::size_t>(first_frame - 1)][0];
      const double eta = elapsed * (duration - t_out) / std::max(t_out - t_start, 1e-300);
      *options.progress << fmt::format(
          "[fiberdem] t = {:.4g} / {:.4g} s ({:.1f} %), wall {:.1f} s, ETA {:.1f} s, steps {}\n",
          t_out, duration, 100.0 * t_out / duration, wall(), eta,
          stats_before.steps + integrator->stats().steps);
      options.progress->flush();
      last_report = now;
    }
  }
  if (!result.failed && !result.interrupted)
    last_good = make_checkpoint("final", static_cast<int>(result.rows.size()));
  result.checkpoint = with_rows(std::move(last_good));
  result.checkpoint_time = result.checkpoint.time;
  result.stats = combine_stats(stats_before, integrator->stats());
  result.final_time = integrator->time();
  result.final_state = integrator->state();
  result.energy_scale = energy_scale;
  result.wall_time = wall();
  return result;
}

}  // namespace fiberdem
