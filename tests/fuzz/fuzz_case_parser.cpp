// Fuzz target: the case-file reader (app/case_file.hpp), TOML text to a validated CaseSpec.
// An input whose first line is `#set key=value` (a TOML comment) is parsed a second time with
// that `--set` override. A CaseError (or another std::exception) is the expected answer to bad
// input; a crash, a sanitizer report, a hang or a huge allocation is a bug.
#include <cstddef>
#include <cstdint>
#include <exception>
#include <string>
#include <string_view>
#include <vector>

#include "app/case_file.hpp"

namespace {

void parse(std::string_view text, const std::vector<std::string>& overrides) {
  try {
    (void)fiberdem::parse_case(text, "fuzz.toml", overrides);
  } catch (const std::exception&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  parse(text, {});
  constexpr std::string_view kSet = "#set ";
  if (text.starts_with(kSet)) {
    const std::string_view first_line = text.substr(0, text.find('\n'));
    parse(text, {std::string(first_line.substr(kSet.size()))});
  }
  return 0;
}
