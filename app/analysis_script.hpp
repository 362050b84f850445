#pragma once
/// The Python plot scripts (analysis/*.py, verification/plot_report.py; python3 with
/// matplotlib), run on finished results. They are found beside the executable, not at a path
/// compiled into it: `<prefix>/share/fiberdem/` of an installed fiberdem (`cmake --install`), or
/// `<build>/share/fiberdem/`, where the build copies them; FIBERDEM_SCRIPTS_DIR overrides both.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace fiberdem {

/// The script at `relative` ("analysis/plot_impact.py") in the first of: $FIBERDEM_SCRIPTS_DIR,
/// <exe>/../share/fiberdem, <exe>/../../share/fiberdem (the build tree: build/app/main/); none
/// when it is in none of them.
std::optional<std::filesystem::path> locate_script(const std::string& relative);

/// Runs `/usr/bin/python3 analysis/<script> <args>...`; its output goes to stderr, or nowhere
/// when quiet. A missing script, python3 or matplotlib, or a failing script, gives a warning on
/// stderr and false: plots are a convenience, the CSV and JSON results stand without them.
bool run_analysis_script(const std::string& script, const std::vector<std::string>& args,
                         bool quiet);

}  // namespace fiberdem
