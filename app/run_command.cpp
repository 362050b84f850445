#include "run_command.hpp"

#include <fmt/format.h>
#include <iostream>
#include <optional>

#include "app/case_file.hpp"
#include "app/impact_run.hpp"
#include "app/model_builder.hpp"
#include "app/output_directory.hpp"
#include "app/run_output.hpp"
#include "app/simulation.hpp"

namespace fiberdem {

int run_command(const RunCommandOptions& options) {
  CaseSpec spec;
  BuiltModel model;
  try {
    spec = read_case_file(options.case_path, options.overrides);
  } catch (const std::exception& e) {
    std::cerr << "fiberdem: error: " << e.what() << '\n';
    return 1;
  }
  if (spec.impact) return impact_run(spec, options);
  try {
    model = build_model(spec);
    // Constructing the integrator once validates method and solver before any file is touched.
    make_integrator(model.integrator, *model.system, model.system->initial_state());
  } catch (const std::exception& e) {
    std::cerr << "fiberdem: error: " << e.what() << '\n';
    return 1;
  }

  OutputDirectory out(spec.output.dir);
  std::optional<VtkWriter> vtk;
  if (spec.output.vtk) vtk.emplace(out.staging() / "vtk", model, spec);
  RunOptions run;
  run.progress = options.quiet ? nullptr : &std::cerr;
  if (vtk)
    run.on_output = [&](const State& s, double t, int frame) { vtk->write_frame(s, t, frame); };

  if (!options.quiet)
    std::cerr << fmt::format("[fiberdem] {}: {} bodies, {} bonds, method {}, duration {:.4g} s\n",
                             spec.source, model.system->body_count(), model.system->bonds().size(),
                             model.integrator.method, spec.run.duration);
  const SimulationResult result = simulate(spec, model, run);
  write_timeseries_csv(out.staging() / "timeseries.csv", result);
  write_summary_json(out.staging() / "summary.json", spec, *model.system, result);
  if (vtk) vtk->finish();
  if (result.failed) {
    write_checkpoint_json(out.staging() / "checkpoint.json", result);
    const auto failed = out.abandon();
    std::cerr << "fiberdem: error: " << result.error << "\n"
              << "fiberdem: results up to t = " << result.final_time
              << " s and a checkpoint of the last good state (t = " << result.checkpoint_time
              << " s) are in " << failed.string() << "/; " << out.final_path().string()
              << "/ was left unchanged\n";
    return 2;
  }
  write_checkpoint_json(out.staging() / "checkpoint.json", result);
  out.commit();
  if (!options.quiet)
    std::cerr << fmt::format("[fiberdem] done in {:.2f} s wall, {} steps; results in {}/\n",
                             result.wall_time, result.stats.steps, out.final_path().string());
  return 0;
}

}  // namespace fiberdem
