#pragma once
/// Checkpoints: everything a run needs to continue where it stopped (README, Checkpoints and
/// restart). `fiberdem run CASE --restart FILE` continues from one; the outputs then equal those
/// of an uninterrupted run: bit for bit for `explicit` (same thread count or not: every kernel
/// is thread-count independent), to the integrator's tolerance for the others (imex rebuilds
/// its Newton matrix, the SUNDIALS methods restart at order 1).
///
/// When a run writes one (always atomically: write, then rename, so a crash leaves the previous
/// one whole), into its staging folder `<output.dir>.partial/checkpoint.json`:
/// - every run.checkpoint_interval wall seconds, at the next output sample (0: at every sample);
/// - on SIGINT or SIGTERM, at the next output sample; the folder becomes `<dir>.failed/`, exit 130;
/// - on a failure: a solver failure keeps the integrator's last accepted step (reason "failed");
///   an energy-check failure, whose last step is already bad, the last periodic checkpoint (or
///   the start): `<dir>.failed/checkpoint.json`, exit 2.
/// A completed run leaves its final state as `<dir>/checkpoint.json` (a longer run.duration
/// continues from it).
///
/// File (JSON, "format": "fiberdem-checkpoint", "version": 1):
///   reason       periodic | interrupted | failed | final
///   inputs       the resolved case (summary.json's "inputs"): a restart checks everything but
///                [integrator] (the method excepted), [output], run.duration,
///                run.energy_tolerance and run.checkpoint_interval against it
///   time         s, simulated time of the last output sample (frame next_frame - 1)
///   next_frame   the output frame the run continues with
///   run          {e0, energy_scale, max_energy_imbalance, max_quaternion_drift,
///                max_overlap_ratio, contact_critical_step, wall_time}: the run loop's running
///                values
///   columns, rows  the time series so far (rows of numbers, null for NaN)
///   stats        solver statistics so far (summary.json's solver_statistics)
///   integrator   {method, t, state, ledger, output_t, output_state, output_ledger, forces}:
///                integrators/integrator.hpp IntegratorSnapshot (states: app/state_json.hpp)
///   contacts     {history: [...], list_state: [...] or null}: ContactModel's committed
///                records and the poses its Verlet list was built at
///   recorders    the state of the run's recorders (impact: ImpactRecorder::save())
///   packing      impact runs: the packing the bed was built from (packing-file JSON), so that a
///                restart needs neither the packing file nor a new packing
/// A restart keeps the method: its integrator state is that method's. Its other settings (rtol,
/// dt, max_step, order, safety) may change, which is how a run that failed continues with a
/// smaller step or a tighter tolerance.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "contact/contact_model.hpp"
#include "integrators/integrator.hpp"

namespace fiberdem {

struct RunCheckpoint {
  std::string reason = "periodic";
  nlohmann::json inputs;
  double time = 0.0;
  int next_frame = 1;
  double e0 = 0.0;
  double energy_scale = 0.0;
  double max_energy_imbalance = 0.0;
  double max_quaternion_drift = 0.0;
  double max_overlap_ratio = 0.0;
  double contact_critical_step = 0.0;
  double wall_time = 0.0;
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
  SolverStats stats;
  IntegratorSnapshot integrator;
  std::vector<SavedContact> contacts;
  std::optional<State> list_state;
  nlohmann::json recorders = nlohmann::json::object();
  nlohmann::json packing;
};

/// Writes atomically; throws std::runtime_error naming the file and the reason.
void write_checkpoint_file(const std::filesystem::path& file, const RunCheckpoint& c);
/// Throws std::runtime_error naming the file and the entry (a missing, foreign, truncated or
/// inconsistent file).
RunCheckpoint read_checkpoint_file(const std::filesystem::path& file);

/// Throws std::runtime_error naming `file` and the first key of `inputs` (a case echo) that
/// differs from the checkpoint's, where a restart needs them equal (see above).
void check_restart_inputs(const RunCheckpoint& c, const nlohmann::json& inputs,
                          const std::string& file);

}  // namespace fiberdem
