#include "app/analysis_script.hpp"

#include <fmt/format.h>

#include <cstdlib>
#include <iostream>

namespace fiberdem {

namespace {

std::string shell_quoted(const std::string& s) {
  std::string q = "'";
  for (const char c : s) {
    if (c == '\'')
      q.append("'\\''");
    else
      q.push_back(c);
  }
  q.push_back('\'');
  return q;
}

}  // namespace

std::optional<std::filesystem::path> locate_script(const std::string& relative) {
  namespace fs = std::filesystem;
  std::vector<fs::path> roots;
  if (const char* dir = std::getenv("FIBERDEM_SCRIPTS_DIR")) roots.emplace_back(dir);
  std::error_code ec;
  const fs::path exe_dir = fs::read_symlink("/proc/self/exe", ec).parent_path();
  if (!ec) {
    roots.push_back(exe_dir / ".." / "share" / "fiberdem");
    roots.push_back(exe_dir / ".." / ".." / "share" / "fiberdem");
  }
  for (const fs::path& root : roots)
    if (fs::exists(root / relative, ec)) return fs::weakly_canonical(root / relative, ec);
  return std::nullopt;
}

bool run_analysis_script(const std::string& script, const std::vector<std::string>& args,
                         bool quiet) {
  const auto path = locate_script("analysis/" + script);
  if (!path) {
    std::cerr << "fiberdem: warning: the plots were not made: analysis/" << script
              << " is not beside the executable (share/fiberdem/; set FIBERDEM_SCRIPTS_DIR)\n";
    return false;
  }
  std::string cmd = fmt::format("/usr/bin/python3 {}", shell_quoted(path->string()));
  for (const std::string& a : args) cmd.append(fmt::format(" {}", shell_quoted(a)));
  cmd.append(quiet ? " > /dev/null 2>&1" : " >&2");
  if (std::system(cmd.c_str()) == 0) return true;
  std::cerr << "fiberdem: warning: the plots were not made (" << cmd
            << " failed; python3 with matplotlib is needed)\n";
  return false;
}

}  // namespace fiberdem
