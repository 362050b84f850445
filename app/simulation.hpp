#pragma once
/// The run loop shared by `fiberdem run`, the verification suite and the benchmarks: advances
/// the integrator from output time to output time, samples the time series, reports progress.
///
/// Blow-up stop. A run fails (SimulationResult::failed, exit 2 from `fiberdem run`) on a solver
/// failure, which includes non-finite forces, and also when the run creates energy: at every
/// output sample k,
///   energy.balance_k > run.energy_tolerance * E_s,k   (default tolerance 0.5)
/// with the run's energy scale
///   E_s,k = max over the samples j <= k (t0 included) of
///           max(kinetic_j + bond_j + contact_j, dissipated_j, |external_work_j|),
/// and never below the kinetic energy of the vibrations that error control leaves unresolved,
///   E_tol = 1/2 sum_b [m_b sum_i (atol_v + r_b |x_b,i|)^2 + tr(I_b) (atol_w + r_b)^2]
/// over the motions body b has, with r_b = rtol omega for fiber elements (omega: the highest
/// bond rate), 0 for other bodies and for explicit: the error test accepts a position error
/// rtol |x| + atol_x, which in the stiffest bond mode holds 1/2 m omega^2 (rtol |x| + atol_x)^2
/// (arkode leaves that much noise in small-load quasi-static runs). It also covers round-off
/// for a system at rest. An accurate run keeps |balance| / E_s at the level
/// of the integration error (at most 0.023 for the shipped cases, every method). Energy created
/// by an instability shows up in both the balance and the kinetic energy (and any damping adds
/// to `dissipated`, also positive), so the ratio climbs to 1 or beyond and the run stops within
/// an e-fold or two of the growth becoming visible. The default 0.5 sits well above the worst
/// accurate run seen, arkode in `fiberdem verify` (end_moment_circle m = 2 pi, n = 40: 0.14 of
/// E_s created at start-up, where a Newton matrix refreshed every step brings it to 0.003). Only a
/// positive balance stops a run: BDF's numerical damping of undamped modes removes energy that no
/// ledger records (cvode, the undamped mode-1 vibration of `fiberdem verify`, E_b = 1e7: -10.6 % of
/// E_s in 4.7 periods), which is an accuracy matter, not a blow-up; max_energy_imbalance reports
/// both signs. The message names the balance, the bound, the simulated time and the body with the
/// largest kinetic energy (fiber f element e, sphere i or plane 'name'); the checkpoint is the
/// last periodic one (app/checkpoint.hpp).
///
/// Interpenetration stop. At every sample the deepest touching point's overlap over its pair's
/// curvature radius R* must stay at most run.max_overlap (default 1): Hertz contact assumes
/// delta << R*, and an overlap as large as R* (a quarter of the diameter between two crossing
/// fibers) means that the step or the contact stiffness no longer keeps the bodies apart. The
/// message names the two bodies, the point and the time; the checkpoint is the last periodic one.
/// Measured deepest overlaps (summary.json max_overlap_over_curvature_radius): the default
/// impact case 0.37, impact_demo 0.20, the 200-fiber sweep beds 0.28 (E_b = 1e2) and 0.33
/// (E_b = 1e10), sphere_impact 0.001: the beds' contact modulus is reduced (README, Impact
/// study), so their contacts are deep, but well within the bound.
///
/// Solver failures name the body where the integrator knows it (a non-finite force), else the
/// body with the largest kinetic energy at the last good step.

#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "app/case_spec.hpp"
#include "app/checkpoint.hpp"
#include "app/model_builder.hpp"
#include "integrators/velocity_verlet.hpp"

namespace fiberdem {

struct RunOptions {
  std::ostream* progress = nullptr;  ///< progress lines go here (stderr for the CLI); null: quiet
  double progress_interval = 2.0;    ///< wall seconds between progress lines
  /// Called at t0 and at every output time with the frame number (0, 1, ...).
  std::function<void(const State&, double t, int frame)> on_output;
  /// More time-series columns, after the built-in ones and before the energies; extra_sample
  /// returns their values at each sample (t0 and every output time), before on_output.
  std::vector<std::string> extra_columns;
  std::function<std::vector<double>(const State&, double t)> extra_sample;

  /// Checkpoints (app/checkpoint.hpp). `checkpoint_file`: where the periodic ones go (empty:
  /// none), every `checkpoint_interval` wall seconds (0: at every sample). `checkpoint_base`
  /// gives what the caller records in every checkpoint (packing; inputs, by default
  /// case_json of the case simulated); `save_recorders`, if
  /// set, the state of its recorders at the time.
  std::filesystem::path checkpoint_file;
  double checkpoint_interval = 600.0;
  RunCheckpoint checkpoint_base;
  std::function<nlohmann::json()> save_recorders;
  /// Continue from this checkpoint instead of starting at t0: simulate() restores the contact
  /// history and the integrator; the caller has restored its recorders and checked the inputs.
  const RunCheckpoint* restart = nullptr;
  /// Polled after every output sample: true stops the run there (interrupted) with a checkpoint.
  std::function<bool()> stop_requested;
};

struct SimulationResult {
  std::vector<std::string> columns;  ///< first column "t"
  std::vector<std::vector<double>> rows;
  SolverStats stats;
  CriticalSteps critical_steps;
  Tolerances tolerances;
  std::string method;
  double explicit_step = 0.0;  ///< explicit method's step, s (0 for the implicit ones)
  double wall_time = 0.0;      ///< s
  bool failed = false;
  bool interrupted = false;  ///< stop_requested() stopped it (not failed)
  std::string error;         ///< what failed (when failed)
  double final_time = 0.0;   ///< last time reached, s (the last row of `rows`)
  State final_state;
  /// The checkpoint to leave (app/checkpoint.hpp): the final state ("final"), the stop of an
  /// interrupted run, the last accepted step of a solver failure, or, when the energy check
  /// failed, the last periodic checkpoint before it (or the start). Its time is that of the
  /// last output sample it holds.
  RunCheckpoint checkpoint;
  double checkpoint_time = 0.0;
  double max_quaternion_drift = 0.0;  ///< max | |q| - 1 | over the samples
  double energy_scale = 0.0;          ///< E_s at the last sample, J (see above)
  double max_energy_imbalance = 0.0;  ///< max over the samples of |energy.balance| / E_s
  double max_overlap_ratio = 0.0;     ///< max over the samples of overlap / R* (0: no contacts)

  /// Column index by name; throws std::out_of_range.
  std::size_t column(const std::string& name) const;
  std::vector<double> series(const std::string& name) const;
};

/// Runs the case to run.duration. Solver failures and the energy check do not throw: the
/// result says `failed`, keeps the samples so far and the checkpoint to leave. Throws
/// std::runtime_error for a restart checkpoint that does not fit the model or the case, and
/// when a periodic checkpoint cannot be written.
SimulationResult simulate(const CaseSpec& spec, BuiltModel& model,
                          const RunOptions& options = RunOptions());

/// Column names of the time series of a system (README, Outputs), with `extra` before the
/// energies.
std::vector<std::string> timeseries_columns(const BuiltModel& model,
                                            const std::vector<std::string>& extra = {});

/// What a body is, for messages: "fiber 0 element 3", "sphere 1", "plane 'top'" (a plate) or
/// "body 7".
std::string body_label(const BuiltModel& model, std::size_t body);
/// What static contact wall `wall` is: "plane 'floor'", "cylinder 'container'" or "wall 2".
std::string contact_wall_label(const BuiltModel& model, int wall);

}  // namespace fiberdem
