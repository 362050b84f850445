#include "app/impact_run.hpp"

#include "app/json_files.hpp"

#include <fmt/format.h>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <limits>
#include <numbers>
#include <optional>
#include <set>
#include <span>

#include "analysis/chain_estimates.hpp"
#include "analysis/force_chain.hpp"
#include "analysis/wave_metrics.hpp"
#include "app/analysis_script.hpp"
#include "app/bed_case.hpp"
#include "app/case_file.hpp"
#include "app/impact_recorder.hpp"
#include "app/output_directory.hpp"
#include "app/packing.hpp"
#include "app/run_output.hpp"
#include "app/simulation.hpp"
#include "app/spec_json.hpp"
#include "integrators/rank_group.hpp"

namespace fiberdem {

using nlohmann::json;

namespace {

json chain_json(const ForceChain& c) {
  return {{"percolates", c.percolates},
          {"fibers", c.length()},
          {"ids", c.fibers},
          {"threshold_N", c.threshold},
          {"threshold_halvings", c.threshold_halvings}};
}

/// Packs (or reads [bed] file), with the messages of a failure.
std::optional<Packing> obtain_packing(const CaseSpec& spec, OutputDirectory& out, bool quiet,
                                      int& exit_code) {
  try {
    if (spec.bed) {
      Packing p = read_packing_file(spec.bed->file);
      check_packing_inputs(p, spec, spec.bed->file);
      return p;
    }
    return make_packing(spec, quiet ? nullptr : &std::cerr);
  } catch (const PackingError& e) {
    write_packing_file(out.staging() / "packing.json", e.packing);
    const auto failed = out.abandon();
    std::cerr << "fiberdem: error: " << e.what() << "\nfiberdem: the state reached is in "
              << failed.string() << "/packing.json; " << out.final_path().string()
              << "/ was left unchanged\n";
    exit_code = 2;
  } catch (const std::exception& e) {
    std::cerr << "fiberdem: error: " << e.what() << '\n';
    exit_code = 1;
  }
  return std::nullopt;
}

/// A JSON number, or NaN for null (an undefined metric).
double number(const json& v) {
  return v.is_number() ? v.get<double>() : std::numeric_limits<double>::quiet_NaN();
}

/// Where the impact energy went by the end of the record, each over the ball's kinetic energy
/// at the first sample: the kinetic energy left, and the changes since the first sample of the
/// bond and contact energy, of the energy dissipated in contacts (damping, friction) and in
/// bonds (bond damping), and the work of gravity. The first five sum to 1 + external_work up
/// to the energy balance (the bed starts at rest).
json energy_split(const SimulationResult& r, double ball_mass) {
  const auto change = [&](const char* column) {
    const std::vector<double> v = r.series(column);
    return v.back() - v.front();
  };
  const double vz = r.series("sphere0.vz").front();
  const double impact = 0.5 * ball_mass * vz * vz;
  const double dissipated = change("energy.dissipated"),
               in_bonds = change("energy.dissipated_bond");
  return {{"impact_energy_J", impact},
          {"t", r.series("t").back()},
          {"kinetic", r.series("energy.kinetic").back() / impact},
          {"bond_stored", change("energy.bond") / impact},
          {"contact_stored", change("energy.contact") / impact},
          {"contact_dissipated", (dissipated - in_bonds) / impact},
          {"bond_dissipated", in_bonds / impact},
          {"external_work", change("energy.external_work") / impact}};
}

/// Fiber end points at the pre-impact state and chain membership, for the chain plot.
void write_chain_csv(const std::filesystem::path& file, const DemSystem& sys, const State& s,
                     const ForceChain& before, const ForceChain& peak) {
  const std::set<int> in_before(before.fibers.begin(), before.fibers.end());
  const std::set<int> in_peak(peak.fibers.begin(), peak.fibers.end());
  TextFile out(file.string());
  out.print("fiber,x0,y0,z0,x1,y1,z1,radius,in_chain,in_chain_at_source_peak\n");
  for (std::size_t f = 0; f < sys.fibers().size(); ++f) {
    const FiberRecord& rec = sys.fibers()[f];
    const auto b0 = static_cast<std::size_t>(rec.start_body());
    const auto b1 = static_cast<std::size_t>(rec.tip_body());
    const Vec3 p0 = s.x[b0] + s.q[b0].normalized() * rec.start_anchor();
    const Vec3 p1 = s.x[b1] + s.q[b1].normalized() * rec.tip_anchor();
    const int id = static_cast<int>(f);
    out.print("{},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{},{}\n", f, p0.x(), p0.y(),
              p0.z(), p1.x(), p1.y(), p1.z(), rec.radius, in_before.contains(id) ? 1 : 0,
              in_peak.contains(id) ? 1 : 0);
  }
  out.close();
}

/// The plots (analysis/plot_impact.py, python3 with matplotlib); a warning when they fail.
/// H at the impact: the plate distance at the last sample before the ball touches the plate.
double impact_height(const SimulationResult& r, double floor_z) {
  const std::vector<double> ball = r.series("ball.force");
  const std::vector<double> z = r.series("plate.source.z");
  std::size_t k = 0;
  while (k + 1 < ball.size() && ball[k + 1] <= 0.0) ++k;
  return z[k] - floor_z;
}

/// Samples of the response to the ball's first hit: up to (not including) the sample where the
/// ball touches the plate a second time, or all of them. A ball heavier than e times the plate
/// follows the plate down and hits it again once the bed has slowed the plate: a new impact,
/// whose pulse would otherwise be taken for the source peak.
std::size_t first_hit_window(const SimulationResult& r) {
  const std::vector<double> ball = r.series("ball.force");
  std::size_t k = 0;
  while (k < ball.size() && ball[k] <= 0.0) ++k;  // before the first hit
  while (k < ball.size() && ball[k] > 0.0) ++k;   // the first hit
  while (k < ball.size() && ball[k] <= 0.0) ++k;  // apart
  return std::max<std::size_t>(k, 2);
}

}  // namespace

BuiltModel build_impact_model(const CaseSpec& spec, const Packing& packing, CaseSpec& run_case) {
  if (!packing.plate) throw std::runtime_error(spec.source + ": the packing has no source plate");
  run_case = bed_case(spec, packing, true);
  BuiltModel model = build_model(run_case);
  model.record_fiber_tips = false;
  model.plane_targets.clear();  // the plate forces come from the recorder (fibers only)
  apply_packing(packing, model);
  return model;
}

int impact_run(const CaseSpec& spec, const RunCommandOptions& options,
               const RestartSource* restart) {
  std::optional<OutputDirectory> out;
  try {
    out.emplace(spec.output.dir);
  } catch (const std::exception& e) {
    std::cerr << "fiberdem: error: output.dir = \"" << spec.output.dir << "\": " << e.what()
              << '\n';
    return 1;
  }
  int code = 0;
  std::optional<Packing> packing;
  if (restart) {
    try {
      packing =
          read_packing_document(restart->checkpoint.packing, restart->file.string() + ": packing");
    } catch (const std::exception& e) {
      std::cerr << "fiberdem: error: " << e.what() << '\n';
      return 1;
    }
  } else {
    packing = obtain_packing(spec, *out, options.quiet, code);
  }
  if (!packing) return code;

  CaseSpec run_case;
  BuiltModel model;
  try {
    model = build_impact_model(spec, *packing, run_case);
    model.integrator.ranks = process_ranks();
    make_integrator(model.integrator, *model.system, model.system->initial_state());
    write_packing_file(out->staging() / "packing.json", *packing);
  } catch (const std::exception& e) {
    std::cerr << "fiberdem: error: " << e.what() << '\n';
    return 1;
  }

  ImpactRecorder recorder(model, packing->floor_z, spec.impact->layers);
  std::optional<VtkWriter> vtk;
  RunOptions run;
  try {
    if (spec.output.vtk) vtk.emplace(out->staging() / "vtk", model, run_case);
    if (restart) {
      const nlohmann::json& saved = restart->checkpoint.recorders;
      if (!saved.is_object() || !saved.contains("impact"))
        throw std::runtime_error(restart->file.string() + ": recorders.impact: missing");
      recorder.restore(saved["impact"], restart->file.string());
      if (vtk) carry_vtk_frames(*restart, *vtk, options.quiet);
    }
  } catch (const std::exception& e) {
    std::cerr << "fiberdem: error: " << e.what() << '\n';
    return 1;
  }
  run.progress = options.quiet ? nullptr : &std::cerr;
  run.extra_columns = recorder.columns();
  run.extra_sample = [&](const State& s, double t) { return recorder.sample(s, t); };
  if (vtk)
    run.on_output = [&](const State& s, double t, int frame) { vtk->write_frame(s, t, frame); };
  set_checkpoint_options(run, spec, *out, restart);
  run.checkpoint_base.inputs = case_json(spec);
  run.checkpoint_base.packing = packing_document(*packing);
  run.save_recorders = [&] { return json{{"impact", recorder.save()}}; };
  if (!options.quiet)
    std::cerr << fmt::format(
        "[fiberdem] {}: impact on a bed of {} fibers (H = {:.4g} m), {} bodies, method {}, "
        "duration {:.4g} s{}\n",
        spec.source, model.system->fibers().size(), recorder.height(), model.system->body_count(),
        model.integrator.method, spec.run.duration,
        restart ? fmt::format(", from the checkpoint at t = {:.6g} s", restart->checkpoint.time)
                : std::string());
  const std::optional<SimulationResult> simulated =
      simulate_guarded(run_case, model, run, restart != nullptr, code);
  if (!simulated) return code;
  const SimulationResult& result = *simulated;
  // Analysis.
  json extra;
  const double pi = std::numbers::pi;
  const PackingSpec& ps = *spec.packing;
  json report = packing->report;
  extra["packing"] = report;
  try {
    const std::vector<double> t = result.series("t");
    const std::size_t window = first_hit_window(result);
    const auto first = [&](const std::vector<double>& v) {
      return std::span<const double>(v.data(), window);
    };
    const std::vector<double> source = result.series("plane.source.force");
    const std::vector<double> receiver = result.series("plane.receiver.force");
    const WaveMetrics w = wave_metrics(first(t), first(source), first(receiver),
                                       impact_height(result, packing->floor_z));
    extra["waves"] = to_json(w);
    for (const std::string& why : w.undefined)
      std::cerr << "fiberdem: warning: wave metrics: " << why << '\n';
    extra["waves"]["window_end"] = t[window - 1];
  } catch (const std::exception& e) {
    extra["waves"] = {{"error", e.what()}};
    std::cerr << "fiberdem: warning: no wave metrics: " << e.what() << '\n';
  }
  const ForceChain before = shortest_force_chain(recorder.pre_impact().network);
  const ForceChain peak = shortest_force_chain(recorder.at_source_peak().network);
  json chain = chain_json(before);
  chain["at_source_peak"] = chain_json(peak);
  chain["at_source_peak"]["t"] = recorder.at_source_peak().t;
  const double theta = report.value("theta_mean_deg", 0.0) * pi / 180.0;
  const double phi = report.value("phi", 0.0);
  try {
    chain["eq5"] = chain_fiber_count(report.value("fiber_volume", 0.0),
                                     pi * packing->container_radius * packing->container_radius,
                                     ps.fiber_diameter, ps.aspect_ratio, phi, theta);
    chain["dispersive_distance"] = dispersive_distance_ratio(
        ps.aspect_ratio, ps.fiber_diameter, theta, 2.0 * packing->container_radius);
  } catch (const std::exception& e) {
    chain["eq5_error"] = e.what();
  }
  extra["chain"] = chain;
  extra["layers"] = {{"count", spec.impact->layers},
                     {"height_m", recorder.height()},
                     {"sum_mismatch", recorder.layer_sum_mismatch()}};
  const auto ball = static_cast<std::size_t>(model.sphere_bodies.at(0));
  extra["energy_split"] = energy_split(result, model.system->inertia()[ball].mass);

  const bool completed = !result.failed && !result.interrupted;
  code = finish_run(*out, result, options, [&](const std::filesystem::path& staging) {
    write_timeseries_csv(staging / "timeseries.csv", result);
    write_summary_json(staging / "summary.json", spec, *model.system, result, extra);
    recorder.write_layers_csv(staging / "layers.csv");
    write_chain_csv(staging / "chain.csv", *model.system, recorder.pre_impact().state, before,
                    peak);
    if (vtk) vtk->finish();
    if (completed && options.plots)
      run_analysis_script("plot_impact.py", {staging.string()}, options.quiet);
  });
  if (code == 0 && !options.quiet) {
    const json& w = extra["waves"];
    if (!w.contains("error"))
      std::cerr << fmt::format(
          "[fiberdem] F_S^p = {:.4g} N, F_R^p = {:.4g} N, v_w = {:.4g} m/s, v_pk = {:.4g} m/s, "
          "alpha = {:.3f}; chain {} fibers (Eq. 5: {:.3g}); phi = {:.3f}\n",
          number(w["F_S_peak"]), number(w["F_R_peak"]), number(w["v_w"]), number(w["v_pk"]),
          number(w["alpha"]), before.length(), chain.value("eq5", 0.0), phi);
    std::cerr << fmt::format("[fiberdem] done in {:.2f} s wall, {} steps; results in {}/\n",
                             result.wall_time, result.stats.steps, out->final_path().string());
  }
  return code;
}

int pack_command(const PackCommandOptions& options) {
  CaseSpec spec;
  try {
    spec = read_case_file(options.case_path, options.overrides);
    if (!spec.packing)
      throw CaseError(options.case_path + ": packing: missing [packing] table (what to pack)");
  } catch (const std::exception& e) {
    std::cerr << "fiberdem: error: " << e.what() << '\n';
    return 1;
  }
  OutputDirectory out(spec.output.dir);
  int code = 0;
  CaseSpec pack_spec = spec;
  pack_spec.bed.reset();  // `pack` always packs
  std::optional<Packing> packing = obtain_packing(pack_spec, out, options.quiet, code);
  if (!packing) return code;
  write_packing_file(out.staging() / "packing.json", *packing);
  if (spec.output.vtk) {
    BuiltModel model = build_model(bed_case(spec, *packing, false));
    apply_packing(*packing, model);
    VtkWriter vtk(out.staging() / "vtk", *model.system, model.contacts);
    vtk.write_frame(model.system->initial_state(), 0.0, 0);
    vtk.finish();
  }
  out.commit();
  std::cout << packing->report.dump(2) << '\n';
  if (!options.quiet)
    std::cerr << fmt::format(
        "[fiberdem pack] done: phi = {:.4f} (core), H0 = {:.4g} m; {}/packing.json\n",
        packing->report.value("phi", 0.0), packing->report.value("H0", 0.0),
        out.final_path().string());
  return 0;
}

}  // namespace fiberdem
