#include "app/restart.hpp"

#include <fmt/format.h>
#include <array>
#include <iostream>
#include <system_error>

#include "app/interrupt.hpp"
#include "app/spec_json.hpp"
#include "integrators/rank_group.hpp"

namespace fiberdem {

namespace fs = std::filesystem;

namespace {

/// `<dir><suffix>`, as OutputDirectory names its siblings.
fs::path sibling(fs::path dir, const std::string& suffix) {
  if (!dir.has_filename()) dir = dir.parent_path();
  return dir.parent_path() / (dir.filename().string() + suffix);
}

bool same_folder(const fs::path& a, const fs::path& b) {
  std::error_code ec;
  return fs::equivalent(a, b, ec) && !ec;
}

}  // namespace

RestartSource load_restart(const std::string& file, const CaseSpec& spec) {
  RestartSource r;
  r.file = file;
  r.folder = fs::path(file).parent_path();
  if (r.folder.empty()) r.folder = ".";
  const fs::path staging = sibling(spec.output.dir, ".partial");
  if (same_folder(r.folder, staging)) {
    const fs::path moved = sibling(spec.output.dir, ".restart");
    std::error_code ec;
    fs::remove_all(moved, ec);
    fs::rename(staging, moved, ec);
    if (ec)
      throw std::runtime_error(
          fmt::format("{}: cannot move its folder to {}: {}", file, moved.string(), ec.message()));
    r.folder = moved;
    r.file = moved / r.file.filename();
  }
  r.checkpoint = read_checkpoint_file(r.file);
  check_restart_inputs(r.checkpoint, case_json(spec), r.file.string());
  return r;
}

void carry_vtk_frames(const RestartSource& from, VtkWriter& vtk, bool quiet) {
  std::vector<double> times;
  for (const std::vector<double>& row : from.checkpoint.rows) times.push_back(row.front());
  const int missing = vtk.adopt_frames(from.folder / "vtk", times);
  if (missing > 0 && !quiet)
    std::cerr << fmt::format(
        "fiberdem: warning: {} of the {} VTK frames before the checkpoint are not in {}/vtk/; "
        "the series starts without them\n",
        missing, times.size(), from.folder.string());
}

void set_checkpoint_options(RunOptions& run, const CaseSpec& spec, const OutputDirectory& out,
                            const RestartSource* restart) {
  run.checkpoint_file = out.staging() / "checkpoint.json";
  run.checkpoint_interval = spec.run.checkpoint_interval;
  run.stop_requested = [ranks = process_ranks()] {
    if (!ranks || ranks->size() < 2) return InterruptGuard::requested();
    // A distributed run stops when any rank got the signal, all at the same output sample (a
    // rank that stopped alone would leave the others waiting in the next exchange).
    std::array<double, 1> any{InterruptGuard::requested() ? 1.0 : 0.0};
    ranks->max(any);
    return any[0] > 0.0;
  };
  if (restart) run.restart = &restart->checkpoint;
}

std::optional<SimulationResult> simulate_guarded(const CaseSpec& spec, BuiltModel& model,
                                                 const RunOptions& run, bool restart, int& code) {
  try {
    const InterruptGuard guard;
    return simulate(spec, model, run);
  } catch (const std::exception& e) {
    std::cerr << "fiberdem: error: " << e.what() << '\n';
    code = restart ? 1 : 2;
    return std::nullopt;
  }
}

int finish_run(OutputDirectory& out, const SimulationResult& result,
               const RunCommandOptions& command,
               const std::function<void(const fs::path& staging)>& write_results) {
  const fs::path checkpoint = out.staging() / "checkpoint.json";
  try {
    write_results(out.staging());
    write_checkpoint_file(checkpoint, result.checkpoint);
    if (!result.failed && !result.interrupted) {
      out.commit();
      return 0;
    }
  } catch (const std::exception& e) {
    std::cerr << "fiberdem: error: cannot write the results: " << e.what()
              << "\nfiberdem: " << out.final_path().string() << "/ was left unchanged";
    std::error_code ec;
    if (fs::exists(checkpoint, ec))
      std::cerr << "; the last checkpoint written is " << checkpoint.string();
    std::cerr << '\n';
    return 2;
  }
  const fs::path failed = out.abandon();
  const fs::path kept = failed / "checkpoint.json";
  std::string sets;
  for (const std::string& o : command.overrides) sets += fmt::format(" --set '{}'", o);
  std::cerr << "fiberdem: " << (result.interrupted ? "stopped: " : "error: ") << result.error
            << fmt::format(
                   "\nfiberdem: results up to t = {:.9g} s and a checkpoint (t = {:.9g} s) are in "
                   "{}/; {}/ was left unchanged\nfiberdem: to continue: fiberdem run {}{} "
                   "--restart {}\n",
                   result.rows.empty() ? 0.0 : result.rows.back().front(), result.checkpoint.time,
                   failed.string(), out.final_path().string(), command.case_path, sets,
                   kept.string());
  return result.interrupted ? 130 : 2;
}

}  // namespace fiberdem
