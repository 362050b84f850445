#pragma once
/// Reader for TOML case files (README, Case files): parses, applies `--set` overrides and
/// validates into a CaseSpec.

#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "app/case_spec.hpp"

namespace fiberdem {

/// Error in a case file or an override. The message has the form
/// `<file>:<line>: <dotted key>: <problem>`; for a value that came from an override the line is
/// replaced by `--set <key>`.
struct CaseError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Reads and validates a case. overrides are "key=value" strings from
/// `fiberdem run CASE --set key=value`; see parse_case. A path ending in .json is a run's
/// summary.json or checkpoint.json: its "inputs", the resolved case, are read as the case (null
/// values, derived at run time, as absent), so that a run can be repeated from its summary.
CaseSpec read_case_file(const std::string& path, const std::vector<std::string>& overrides = {});

/// Same, from TOML text; source_name stands for the file in messages and in CaseSpec::source.
/// An override's key is a dotted path (array elements by index from 0, e.g. `fibers.0.elements`);
/// its value is read as a TOML value, or taken as a string when it is not one. Overrides are
/// applied in order to the parsed document before validation; missing intermediate tables are
/// created, but an array index must name an existing element. keys_read, when given, receives
/// every dotted key the reader looked up (present or not): the case's vocabulary, which the
/// tests hold the summary echo and the README to.
CaseSpec parse_case(std::string_view toml_text, const std::string& source_name,
                    const std::vector<std::string>& overrides = {},
                    std::vector<std::string>* keys_read = nullptr);

}  // namespace fiberdem
