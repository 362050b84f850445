#pragma once
/// `fiberdem bench`: performance benchmarks that compare methods in one run (ratios, not
/// absolute timings, are the figures to quote: this machine varies by about 30 % run to run).

#include <optional>
#include <string>

namespace fiberdem {

struct BenchOptions {
  std::string filter;
  /// colliding_bed: simulated duration, s (unset: $FIBERDEM_BENCH_DURATION, else 2e-3)
  std::optional<double> duration;
  /// colliding_bed: where its CSV and JSON go (unset: $FIBERDEM_BENCH_OUTPUT_DIR, else
  /// out/bench/colliding_bed)
  std::optional<std::string> output_dir;
};

int bench_command(const BenchOptions& options);

}  // namespace fiberdem
