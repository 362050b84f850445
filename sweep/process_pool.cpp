#include "sweep/process_pool.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fmt/format.h>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <stdexcept>
#include <thread>

extern char** environ;

namespace fiberdem {

namespace {

/// Our environment without the MPI launcher's variables (a point is a serial run, not a rank)
/// and with the additions, which replace variables of the same name.
std::vector<std::string> child_environment(const std::vector<std::string>& additions) {
  std::vector<std::string> env;
  for (char** e = environ; *e; ++e) {
    const std::string_view v(*e);
    const std::string_view name = v.substr(0, v.find('='));
    if (name.starts_with("OMPI_") || name.starts_with("PMIX_") || name.starts_with("PMI_"))
      continue;
    bool replaced = false;
    for (const std::string& a : additions)
      replaced = replaced || std::string_view(a).substr(0, a.find('=')) == name;
    if (!replaced) env.emplace_back(v);
  }
  env.insert(env.end(), additions.begin(), additions.end());
  return env;
}

std::vector<char*> pointers(std::vector<std::string>& strings) {
  std::vector<char*> p;
  for (std::string& s : strings) p.push_back(s.data());
  p.push_back(nullptr);
  return p;
}

}  // namespace

void ProcessPool::start(int job, const ChildCommand& cmd) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  const std::string log = cmd.log.string();
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  std::vector<std::string> argv = cmd.argv, env = child_environment(cmd.environment);
  std::vector<char*> argv_p = pointers(argv), env_p = pointers(env);
  pid_t pid = 0;
  const int err = posix_spawn(&pid, argv_p[0], &actions, nullptr, argv_p.data(), env_p.data());
  posix_spawn_file_actions_destroy(&actions);
  if (err != 0)
    throw std::runtime_error(fmt::format("cannot start {}: {}", cmd.argv[0], std::strerror(err)));
  children_[pid] = {job, std::chrono::steady_clock::now()};
}

std::optional<ChildExit> ProcessPool::wait_any(std::chrono::milliseconds timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (!children_.empty()) {
    int status = 0;
    const pid_t pid = waitpid(-1, &status, WNOHANG);
    if (pid > 0 && children_.contains(pid)) {
      const Child c = children_.at(pid);
      children_.erase(pid);
      const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      return ChildExit{
          c.job, code,
          std::chrono::duration<double>(std::chrono::steady_clock::now() - c.started).count()};
    }
    if (pid < 0 && errno != EINTR) break;
    if (std::chrono::steady_clock::now() >= until) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return std::nullopt;
}

void ProcessPool::signal_all(int sig) const {
  for (const auto& [pid, _] : children_) kill(pid, sig);
}

std::filesystem::path current_executable() {
  return std::filesystem::read_symlink("/proc/self/exe");
}

}  // namespace fiberdem
