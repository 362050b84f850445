#include "analysis/waves_command.hpp"

#include <exception>
#include <iostream>
#include <stdexcept>

#include "analysis/csv_table.hpp"
#include "analysis/wave_metrics.hpp"

namespace fiberdem {

int waves_command(const WavesOptions& options) {
  try {
    const CsvTable table = CsvTable::read(options.file);
    const auto& t = table.column(options.time);
    const auto& source = table.column(options.source);
    const auto& receiver = table.column(options.receiver);
    WaveMetrics m;
    try {
      m = wave_metrics(t, source, receiver, options.height);
    } catch (const std::invalid_argument& e) {
      // Name the file: the metrics themselves only see numbers.
      throw std::invalid_argument(options.file + ": " + e.what());
    }
    for (const std::string& why : m.undefined)
      std::cerr << "fiberdem: warning: " << options.file << ": " << why << '\n';
    std::cout << to_json(m).dump(2) << '\n';
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "fiberdem: error: " << e.what() << '\n';
    return 1;
  }
}

}  // namespace fiberdem
