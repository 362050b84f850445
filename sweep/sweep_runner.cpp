#include "sweep/sweep_runner.hpp"

#include <fmt/format.h>

#include <toml++/toml.h>
#include <algorithm>
#include <csignal>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <ostream>
#include <set>
#include <sstream>
#include <thread>

#include "app/case_file.hpp"
#include "app/json_files.hpp"
#include "app/packing.hpp"
#include "app/packing_file.hpp"
#include "sweep/process_pool.hpp"

namespace fiberdem {

using nlohmann::json;
namespace fs = std::filesystem;

namespace {

volatile std::sig_atomic_t g_signal = 0;
extern "C" void on_signal(int sig) {
  g_signal = sig;
}

/// The checkpoint a point's last run left when it was stopped by a signal (`<dir>.failed/`,
/// reason "interrupted") or killed (`<dir>.partial/`, a periodic one), to continue from; empty
/// if none. A failed run's checkpoint is not used: the same settings would fail again.
std::string resumable_checkpoint(const fs::path& point_dir) {
  for (const auto& [suffix, reason] :
       {std::pair{".failed", "interrupted"}, std::pair{".partial", "periodic"}}) {
    const fs::path file = fs::path(point_dir.string() + suffix) / "checkpoint.json";
    std::error_code ec;
    if (!fs::exists(file, ec)) continue;
    const json c = read_json_or_null(file);
    if (c.is_object() && c.value("reason", std::string()) == reason) return file.string();
  }
  return "";
}

/// A path as a TOML string, for a --set value.
std::string toml_string(const fs::path& p) {
  std::ostringstream os;
  os << toml::value<std::string>(p.string());
  return os.str();
}

/// FNV-1a, 64 bit, as 12 hex digits: a name that stays the same across builds and machines.
std::string stable_hash(const std::string& text) {
  std::uint64_t h = 1469598103934665603ull;
  for (const unsigned char c : text) h = (h ^ c) * 1099511628211ull;
  return fmt::format("{:012x}", h >> 16);
}

/// The message of a failed child: its last line with "error", else its last line.
std::string failure_message(const fs::path& log) {
  std::ifstream in(log);
  std::string line, last, error;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    last = line;
    if (line.find("error") != std::string::npos) error = line;
  }
  return error.empty() ? last : error;
}

std::string duration_text(double s) {
  if (s < 120.0) return fmt::format("{:.0f} s", s);
  if (s < 7200.0) return fmt::format("{:.0f} min", s / 60.0);
  return fmt::format("{:.1f} h", s / 3600.0);
}

}  // namespace

bool sweep_interrupted() {
  return g_signal != 0;
}

fs::path record_path(const SweepPlan& plan, const SweepPoint& point) {
  return plan.dir / "records" / (point.name + ".json");
}

PointState point_state(const SweepPlan& plan, const SweepPoint& point, const PointTask& task) {
  const fs::path out = plan.dir / "points" / point.name;
  if (!fs::exists(out)) return PointState::pending;
  const json record = read_json_or_null(record_path(plan, point));
  if (!record.is_object() || record.value("overrides", json()) != json(task.overrides))
    return PointState::conflict;
  return fs::exists(out / "summary.json") ? PointState::finished : PointState::pending;
}

std::vector<PointTask> prepare_points(const SweepPlan& plan) {
  std::vector<PointTask> tasks;
  std::map<std::string, json> bed_inputs;  // packing file -> its inputs, read once
  for (const SweepPoint& point : plan.points) {
    PointTask task;
    task.overrides = point.overrides();
    task.overrides.push_back("output.dir=" + toml_string(plan.dir / "points" / point.name));
    CaseSpec spec;
    try {
      spec = read_case_file(plan.base.string(), task.overrides);
    } catch (const std::exception& e) {
      throw SweepError(fmt::format("{}: point {}: {}", plan.file.string(), point.name, e.what()));
    }
    if (spec.impact && spec.packing) {
      bool bed_matches = false;
      if (spec.bed) {
        auto it = bed_inputs.find(spec.bed->file);
        if (it == bed_inputs.end()) {
          json inputs;
          try {
            inputs = read_packing_file(spec.bed->file).inputs;
          } catch (const std::exception&) {
          }  // unreadable: the sweep packs instead
          it = bed_inputs.emplace(spec.bed->file, inputs).first;
        }
        Packing stored;
        stored.inputs = it->second;
        try {
          check_packing_inputs(stored, spec, spec.bed->file);
          bed_matches = true;
        } catch (const std::exception&) {
        }
      }
      if (!bed_matches) {
        task.packing_id = stable_hash(checked_packing_inputs(spec).dump());
        const fs::path dir = plan.packings / task.packing_id;
        task.packing_overrides = point.overrides();
        task.packing_overrides.push_back("output.dir=" + toml_string(dir));
        task.overrides.push_back("bed.file=" + toml_string(dir / "packing.json"));
      }
    }
    tasks.push_back(std::move(task));
  }
  return tasks;
}

std::vector<std::size_t> assign_ranks(const std::vector<PointTask>& tasks, LauncherRank rank) {
  // Groups: the points of one packing together; points on the base bed one by one.
  std::vector<std::vector<std::size_t>> groups;
  std::map<std::string, std::size_t> group_of;
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    const std::string& id = tasks[i].packing_id;
    if (id.empty()) {
      groups.push_back({i});
      continue;
    }
    auto [it, fresh] = group_of.emplace(id, groups.size());
    if (fresh) groups.emplace_back();
    groups[it->second].push_back(i);
  }
  std::vector<std::size_t> order(groups.size());
  for (std::size_t g = 0; g < order.size(); ++g) order[g] = g;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return groups[a].size() > groups[b].size();
  });
  std::vector<std::size_t> load(static_cast<std::size_t>(rank.size), 0), mine;
  for (const std::size_t g : order) {
    const auto r =
        static_cast<std::size_t>(std::min_element(load.begin(), load.end()) - load.begin());
    load[r] += groups[g].size();
    if (static_cast<int>(r) == rank.rank)
      mine.insert(mine.end(), groups[g].begin(), groups[g].end());
  }
  std::sort(mine.begin(), mine.end());
  return mine;
}

SweepCounts run_points(const SweepPlan& plan, const std::vector<PointTask>& tasks,
                       const std::vector<std::size_t>& mine, int jobs, std::ostream& progress) {
  const LauncherRank rank = launcher_rank();
  const fs::path exe = current_executable();
  const std::vector<std::string> env{fmt::format("OMP_NUM_THREADS={}", plan.threads)};
  fs::create_directories(plan.dir / "logs");
  fs::create_directories(plan.dir / "records");
  fs::create_directories(plan.dir / "points");
  g_signal = 0;
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  SweepCounts counts;
  std::vector<std::size_t> pending;  // points to run
  for (const std::size_t i : mine) {
    const SweepPoint& p = plan.points[i];
    switch (point_state(plan, p, tasks[i])) {
      case PointState::finished:
        ++counts.skipped;
        break;
      case PointState::conflict:
        ++counts.failed;
        progress << fmt::format(
            "[fiberdem sweep] point {} failed: {} holds results made with other settings (no "
            "matching {}); it is left alone: delete it or use another sweep.dir\n",
            p.name, (plan.dir / "points" / p.name).string(), record_path(plan, p).string());
        break;
      case PointState::pending:
        pending.push_back(i);
    }
  }
  // Packings: made once per id, before the points that need them.
  enum class Pack { ready, todo, running, failed };
  std::map<std::string, Pack> packs;
  std::map<std::string, double> pack_wall;
  std::map<std::string, std::string> pack_error;
  std::vector<std::string> pack_order;
  for (const std::size_t i : pending) {
    const std::string& id = tasks[i].packing_id;
    if (id.empty() || packs.contains(id)) continue;
    packs[id] = fs::exists(plan.packings / id / "packing.json") ? Pack::ready : Pack::todo;
    pack_order.push_back(id);
  }
  std::map<std::string, std::size_t> pack_point;  // a point whose overrides make the packing
  for (const std::size_t i : pending)
    if (!tasks[i].packing_id.empty()) pack_point.try_emplace(tasks[i].packing_id, i);

  ProcessPool pool;
  std::vector<std::string> job_pack;  // job id -> packing id ("" for a point)
  std::vector<std::size_t> job_point;
  const auto start = std::chrono::steady_clock::now();
  double finished_wall = 0.0;
  int finished_here = 0;
  const std::size_t total = mine.size();
  std::size_t next = 0;  // next entry of `pending` to consider
  std::vector<bool> started(pending.size(), false);
  auto record = [&](std::size_t i, const std::string& status, int code, double wall,
                    const std::string& error) {
    const SweepPoint& p = plan.points[i];
    json r{{"point", p.name},
           {"overrides", tasks[i].overrides},
           {"status", status},
           {"log", "logs/" + p.name + ".log"}};
    if (code >= 0) r["exit_code"] = code;
    if (wall > 0.0) r["wall_s"] = wall;
    if (!tasks[i].packing_id.empty()) {
      r["packing"] = tasks[i].packing_id;
      if (pack_wall.contains(tasks[i].packing_id))
        r["pack_wall_s"] = pack_wall[tasks[i].packing_id];
    }
    if (!error.empty()) r["error"] = error;
    write_file_atomically(record_path(plan, p), r.dump(2) + "\n");
  };
  auto last_report = std::chrono::steady_clock::time_point{};
  bool passed_on = false;  // the signal, to the children
  auto report = [&](bool force) {
    auto& last = last_report;
    const auto now = std::chrono::steady_clock::now();
    if (!force && now - last < std::chrono::seconds(60)) return;
    last = now;
    const double wall = std::chrono::duration<double>(now - start).count();
    const int left = static_cast<int>(total) - counts.done - counts.failed - counts.skipped;
    // Work units left: points and packings not yet finished, at the mean time of a finished one.
    int units = left;
    for (const auto& [id, state] : packs) units += state == Pack::todo || state == Pack::running;
    const std::string eta = finished_here > 0
                                ? "ETA ~" + duration_text(finished_wall / finished_here * units /
                                                          std::max(1, std::min(jobs, units)))
                                : "ETA after the first packing or point";
    progress << fmt::format(
        "[fiberdem sweep] {}{} of {} points done ({} earlier), {} running, {} failed; wall {}, "
        "{}\n",
        rank.size > 1 ? fmt::format("rank {} of {}: ", rank.rank, rank.size) : "",
        counts.done + counts.skipped, total, counts.skipped, pool.running(), counts.failed,
        duration_text(wall), left > 0 ? eta : "finished");
  };
  report(true);

  while (true) {
    // Start what can start: points whose packing is ready, in order (results come early),
    // else the next packing.
    while (!sweep_interrupted() && static_cast<int>(pool.running()) < jobs) {
      bool launched = false;
      for (std::size_t k = next; k < pending.size(); ++k) {
        if (started[k]) continue;
        const std::size_t i = pending[k];
        const std::string& id = tasks[i].packing_id;
        if (!id.empty() && packs[id] != Pack::ready) {
          if (packs[id] == Pack::failed) {
            started[k] = true;
            ++counts.failed;
            record(i, "failed", -1, 0.0, "its packing failed: " + pack_error[id]);
            progress << fmt::format("[fiberdem sweep] point {} failed: its packing failed ({})\n",
                                    plan.points[i].name, pack_error[id]);
          }
          continue;
        }
        std::vector<std::string> argv{exe.string(), "run", plan.base.string()};
        const std::string resume = resumable_checkpoint(plan.dir / "points" / plan.points[i].name);
        if (!resume.empty()) {
          argv.insert(argv.end(), {"--restart", resume});
          progress << fmt::format("[fiberdem sweep] point {} continues from {}\n",
                                  plan.points[i].name, resume);
        }
        argv.emplace_back("--set");
        argv.insert(argv.end(), tasks[i].overrides.begin(), tasks[i].overrides.end());
        record(i, "running", -1, 0.0, "");
        job_pack.emplace_back();
        job_point.push_back(i);
        pool.start(static_cast<int>(job_pack.size() - 1),
                   {argv, env, plan.dir / "logs" / (plan.points[i].name + ".log")});
        started[k] = true;
        launched = true;
        break;
      }
      while (next < pending.size() && started[next]) ++next;
      if (launched) continue;
      for (const std::string& id : pack_order) {
        if (packs[id] != Pack::todo) continue;
        const std::size_t i = pack_point.at(id);
        std::vector<std::string> argv{exe.string(), "pack", plan.base.string(), "--set"};
        argv.insert(argv.end(), tasks[i].packing_overrides.begin(),
                    tasks[i].packing_overrides.end());
        job_pack.push_back(id);
        job_point.push_back(i);
        pool.start(static_cast<int>(job_pack.size() - 1),
                   {argv, env, plan.dir / "logs" / ("pack-" + id + ".log")});
        packs[id] = Pack::running;
        launched = true;
        break;
      }
      if (!launched) break;
    }
    if (pool.running() == 0) break;  // all started and ended (or interrupted, or blocked)
    if (sweep_interrupted()) {
      if (!passed_on) pool.signal_all(g_signal);
      passed_on = true;
    }
    const auto ended = pool.wait_any(std::chrono::seconds(1));
    if (!ended) {
      report(false);
      continue;
    }
    const auto job = static_cast<std::size_t>(ended->job);
    if (!job_pack[job].empty()) {
      const std::string& id = job_pack[job];
      const fs::path log = plan.dir / "logs" / ("pack-" + id + ".log");
      if (ended->exit_code == 0) {
        packs[id] = Pack::ready;
        pack_wall[id] = ended->wall_s;
        finished_wall += ended->wall_s;
        ++finished_here;
      } else {
        packs[id] = Pack::failed;
        pack_error[id] = failure_message(log) + " (" + log.string() + ")";
      }
      report(true);
      continue;
    }
    const std::size_t i = job_point[job];
    const SweepPoint& p = plan.points[i];
    const fs::path log = plan.dir / "logs" / (p.name + ".log");
    if (ended->exit_code == 0 && fs::exists(plan.dir / "points" / p.name / "summary.json")) {
      ++counts.done;
      record(i, "done", 0, ended->wall_s, "");
      progress << fmt::format("[fiberdem sweep] {}point {} finished in {}\n",
                              rank.size > 1 ? fmt::format("rank {}: ", rank.rank) : "", p.name,
                              duration_text(ended->wall_s));
    } else if (sweep_interrupted()) {
      record(i, "interrupted", ended->exit_code, ended->wall_s, "");
    } else {
      ++counts.failed;
      const std::string error = failure_message(log);
      record(i, "failed", ended->exit_code, ended->wall_s, error);
      progress << fmt::format("[fiberdem sweep] point {} failed (exit {}): {}; log {}\n", p.name,
                              ended->exit_code, error, log.string());
    }
    ++finished_here;
    finished_wall += ended->wall_s;
    report(true);
  }
  // Points whose packing failed after the last start round.
  for (std::size_t k = 0; k < pending.size(); ++k)
    if (!started[k] && !sweep_interrupted()) {
      const std::size_t i = pending[k];
      ++counts.failed;
      record(i, "failed", -1, 0.0, "its packing failed: " + pack_error[tasks[i].packing_id]);
    }
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  return counts;
}

}  // namespace fiberdem
