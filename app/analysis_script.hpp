#pragma once
/// The Python plot scripts of analysis/ (python3 with matplotlib), run on finished results.

#include <filesystem>
#include <string>
#include <vector>

namespace fiberdem {

/// Runs `/usr/bin/python3 analysis/<script> <args>...`; its output goes to stderr, or nowhere
/// when quiet. A missing python3 or matplotlib, or a failing script, gives a warning on stderr
/// and false: plots are a convenience, the CSV and JSON results stand without them.
bool run_analysis_script(const std::string& script, const std::vector<std::string>& args,
                         bool quiet);

}  // namespace fiberdem
