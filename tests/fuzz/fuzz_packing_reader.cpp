// Fuzz target: the packing-file reader (app/packing_file.hpp), a JSON document to a Packing.
// A parse error or a std::runtime_error naming the entry is the expected answer to bad input; a
// crash, a sanitizer report, a hang or a huge allocation is a bug.
#include <cstddef>
#include <cstdint>
#include <exception>

#include <nlohmann/json.hpp>

#include "app/packing_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const nlohmann::json document = nlohmann::json::parse(data, data + size);
    (void)fiberdem::read_packing_document(document, "fuzz.json");
  } catch (const std::exception&) {
  }
  return 0;
}
