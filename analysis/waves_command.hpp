#pragma once
/// `fiberdem waves FILE.csv --height H [--time COL] [--source COL] [--receiver COL]`: the wave
/// metrics (analysis/wave_metrics.hpp) of one recorded impact, as one JSON object on stdout.

#include <string>

namespace fiberdem {

struct WavesOptions {
  std::string file;                           ///< CSV with a header line (analysis/csv_table.hpp)
  double height = 0;                          ///< plate distance H at impact, m
  std::string time = "t";                     ///< time column, s
  std::string source = "plane.source.force";  ///< source load-cell force column, N
  std::string receiver = "plane.receiver.force";  ///< receiver load-cell force column, N
};

/// Prints the metrics as one JSON object (keys as in to_json(WaveMetrics)) to stdout and
/// returns 0; on any error prints "fiberdem: error: <message>" to stderr and returns 1.
int waves_command(const WavesOptions& options);

}  // namespace fiberdem
