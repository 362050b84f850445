// Fuzz target: the CSV reader of `fiberdem waves` (analysis/csv_table.hpp) and the wave metrics
// (analysis/wave_metrics.hpp) on the first three columns of what it read (time, source,
// receiver; H = 0.01 m). A std::runtime_error or std::invalid_argument naming the problem is the
// expected answer to bad input; a crash, a sanitizer report, a hang or a huge allocation is a bug.
#include <cstddef>
#include <cstdint>
#include <exception>
#include <sstream>
#include <string>

#include "analysis/csv_table.hpp"
#include "analysis/wave_metrics.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
    const fiberdem::CsvTable table = fiberdem::CsvTable::parse(in, "fuzz.csv");
    if (table.names().size() < 3) return 0;
    const auto& names = table.names();
    const fiberdem::WaveMetrics m = fiberdem::wave_metrics(
        table.column(names[0]), table.column(names[1]), table.column(names[2]), 0.01);
    (void)fiberdem::to_json(m).dump();
  } catch (const std::exception&) {
  }
  return 0;
}
