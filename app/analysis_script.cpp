#include "app/analysis_script.hpp"

#include <fmt/format.h>

#include <cstdlib>
#include <iostream>

#ifndef FIBERDEM_SOURCE_DIR
#define FIBERDEM_SOURCE_DIR "."
#endif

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

bool run_analysis_script(const std::string& script, const std::vector<std::string>& args,
                         bool quiet) {
  std::string cmd =
      fmt::format("/usr/bin/python3 {}",
                  shell_quoted(fmt::format("{}/analysis/{}", FIBERDEM_SOURCE_DIR, script)));
  for (const std::string& a : args) cmd.append(fmt::format(" {}", shell_quoted(a)));
  cmd.append(quiet ? " > /dev/null 2>&1" : " >&2");
  if (std::system(cmd.c_str()) == 0) return true;
  std::cerr << "fiberdem: warning: the plots were not made (" << cmd
            << " failed; python3 with matplotlib is needed)\n";
  return false;
}

}  // namespace fiberdem
