#include "sweep/sweep_command.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <iostream>
#include <thread>

#include "app/analysis_script.hpp"
#include "sweep/launcher_rank.hpp"
#include "sweep/sweep_plan.hpp"
#include "sweep/sweep_runner.hpp"
#include "sweep/sweep_table.hpp"

namespace fiberdem {

int run_sweep(const SweepPlan& plan, const SweepOptions& options) {
  std::vector<PointTask> tasks;
  LauncherRank rank;
  try {
    tasks = prepare_points(plan);
    rank = launcher_rank();
  } catch (const std::exception& e) {
    std::cerr << "fiberdem: error: " << e.what() << '\n';
    return 1;
  }
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  int jobs = options.jobs >= 0 ? options.jobs : plan.jobs;
  if (jobs == 0) jobs = std::max(1, cores / rank.local_size / plan.threads);
  const std::vector<std::size_t> mine = assign_ranks(tasks, rank);

  if (options.dry_run) {
    for (const std::size_t i : mine) {
      const SweepPoint& p = plan.points[i];
      const char* state[] = {"to run", "finished", "conflict"};
      std::cout << fmt::format("{}  [{}{}]\n", p.name,
                               state[static_cast<int>(point_state(plan, p, tasks[i]))],
                               tasks[i].packing_id.empty() ? "" : ", packs " + tasks[i].packing_id);
    }
    std::cout << fmt::format("{} of {} points on rank {} of {}; {} at a time, {} thread(s) each\n",
                             mine.size(), plan.points.size(), rank.rank, rank.size, jobs,
                             plan.threads);
    return 0;
  }
  SweepCounts counts;
  if (!options.collect) {
    std::cerr << fmt::format(
        "[fiberdem sweep] {}: {} points ({} on this rank), {} at a time, {} thread(s) each; "
        "results in {}/\n",
        plan.file.string(), plan.points.size(), mine.size(), jobs, plan.threads, plan.dir.string());
    try {
      counts = run_points(plan, tasks, mine, jobs, std::cerr);
    } catch (const std::exception& e) {
      std::cerr << "fiberdem: error: " << e.what() << '\n';
      return 2;
    }
  }
  SweepTableCounts table;
  try {
    table = write_sweep_table(plan, tasks);
  } catch (const std::exception& e) {
    std::cerr << "fiberdem: error: " << e.what() << '\n';
    return 2;
  }
  if (table.finished > 0) run_analysis_script("plot_sweep.py", {plan.dir.string()}, false);
  std::cerr << fmt::format(
      "[fiberdem sweep] {} finished, {} failed, {} pending of {} points; {}/sweep.csv\n",
      table.finished, table.failed, table.pending, plan.points.size(), plan.dir.string());
  if (sweep_interrupted()) return 130;
  return counts.failed > 0 ? 2 : 0;
}

int sweep_command(const SweepOptions& options) {
  SweepPlan plan;
  try {
    plan = read_sweep_file(options.file);
  } catch (const std::exception& e) {
    std::cerr << "fiberdem: error: " << e.what() << '\n';
    return 1;
  }
  return run_sweep(plan, options);
}

}  // namespace fiberdem
