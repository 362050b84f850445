#pragma once
/// `fiberdem run` of an impact case (a case with [impact]) and `fiberdem pack` (README, Impact
/// study): the bed comes from [bed] file or is packed first ([packing]); the ball is dropped on
/// the source plate; the run writes, besides timeseries.csv and summary.json, packing.json,
/// layers.csv, chain.csv and the PNG plots, and summary.json gains waves.*, chain.* and
/// packing.*.
///
/// summary.json keys of an impact run:
///   waves.{t_S, t_R, t_S_peak, t_R_peak, F_S_peak, F_R_peak, H, v_w, v_pk, alpha}
///     (analysis/wave_metrics.hpp, from plane.source.force and plane.receiver.force; H the
///     distance of the plates at the last sample before the ball touches the plate), over the
///     response to the first hit: the samples before the ball touches the plate a second time
///     (waves.window_end, the last sample used); when the record does not allow them (too
///     short, no receiver signal) waves.error says why
///   chain.fibers, chain.ids, chain.threshold_N, chain.threshold_halvings: the shortest
///     percolating force chain (analysis/force_chain.hpp) before the impact (t = 0, the bed
///     as packed, as the paper's chains from CT scans); chain.at_source_peak.{...} the same at
///     t_S^p; chain.eq5, the paper's Eq. (5) with packing.phi and packing.theta_mean_deg;
///     chain.dispersive_distance, L_s/D_c of Eq. (7)
///   packing.{phi, phi_bulk, H0, theta_mean_deg, ...} (app/packing_metrics.hpp)
///   layers.sum_mismatch: the layer bookkeeping's largest relative error (round-off)

#include "app/case_spec.hpp"
#include "app/model_builder.hpp"
#include "app/packing_file.hpp"
#include "app/restart.hpp"
#include "app/run_command.hpp"

namespace fiberdem {

/// The model of the impact on `packing` (ball, plate, bed with its contact history), and in
/// run_case the case it was built from (bed_case). Throws on a packing without a plate.
BuiltModel build_impact_model(const CaseSpec& spec, const Packing& packing, CaseSpec& run_case);

/// Returns the exit code: 0 success, 1 bad input, 2 solver failure or a packing not at rest.
int impact_run(const CaseSpec& spec, const RunCommandOptions& options,
               const RestartSource* restart = nullptr);

struct PackCommandOptions {
  std::string case_path;
  std::vector<std::string> overrides;
  bool quiet = false;
};

/// `fiberdem pack CASE`: writes <output.dir>/packing.json (and packing.vtk); prints the
/// packing report as JSON on stdout.
int pack_command(const PackCommandOptions& options);

}  // namespace fiberdem
