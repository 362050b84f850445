#pragma once
/// Child processes for a sweep's points: each job is a separate `fiberdem` process with its
/// stdout and stderr in a log file, at most `slots` at a time. Not a scheduler: it only starts
/// and reaps the processes of one sweep rank.

#include <chrono>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <sys/types.h>

namespace fiberdem {

struct ChildCommand {
  std::vector<std::string> argv;         ///< argv[0] is the executable path
  std::vector<std::string> environment;  ///< NAME=value entries added to ours
  std::filesystem::path log;             ///< stdout and stderr, truncated
};

struct ChildExit {
  int job = 0;        ///< the id given to start()
  int exit_code = 0;  ///< exit status, or 128 + signal for a killed child
  double wall_s = 0.0;
};

class ProcessPool {
 public:
  /// Starts cmd as job id; throws std::runtime_error when the process cannot be created.
  void start(int job, const ChildCommand& cmd);
  /// Waits up to `timeout` for a child to end; nothing when none ended in time.
  std::optional<ChildExit> wait_any(std::chrono::milliseconds timeout);
  /// Sends sig to every running child.
  void signal_all(int sig) const;
  std::size_t running() const { return children_.size(); }

 private:
  struct Child {
    int job;
    std::chrono::steady_clock::time_point started;
  };
  std::map<pid_t, Child> children_;
};

/// The path of the running executable (/proc/self/exe), so points run the same fiberdem.
std::filesystem::path current_executable();

}  // namespace fiberdem
