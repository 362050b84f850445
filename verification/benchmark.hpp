#pragma once
/// The framework the verification suites are written in: a benchmark is a name, a function that
/// runs one grid of cases, and its full and quick grids; a Runner spreads a benchmark's runs over
/// worker threads and collects their outcome in a Report (report.hpp).

#include <functional>
#include <iosfwd>
#include <mutex>
#include <string>
#include <vector>

#include "app/simulation.hpp"
#include "verification/report.hpp"

namespace fiberdem::verification {

/// The combinations one benchmark runs; what each axis means is the suite's to say (bond moduli,
/// impact speeds, element counts, load factors, case indices). An empty grid: not run.
struct Grid {
  std::vector<double> moduli;  ///< E_b, Pa, unless the suite says otherwise
  std::vector<std::string> methods;
  std::vector<int> elements;
  std::vector<double> params;
  bool empty() const { return moduli.empty() || methods.empty() || elements.empty(); }
};

/// Runs the simulations of a benchmark on a fixed set of worker threads and prints one
/// progress line per finished run.
class Runner {
 public:
  Runner(Report& report, std::ostream& progress, unsigned threads);
  /// Calls job(i) for i in [0, count) on the worker threads; returns when all are done. The
  /// first exception a job throws is rethrown here once every job has finished.
  void for_each(std::size_t count, const std::function<void(std::size_t)>& job);
  /// Prints one line; thread safe.
  void progress(const std::string& line);
  Report& report() { return report_; }
  unsigned threads() const { return threads_; }

 private:
  Report& report_;
  std::ostream& progress_;
  std::mutex progress_mutex_;
  unsigned threads_;
};

struct Benchmark {
  std::string name;
  /// Adds the benchmark's notes, checks, runs and curves to runner.report().
  std::function<void(const Grid&, Runner&)> run;
  Grid full;
  Grid quick;  ///< empty: not part of the quick matrix
};

/// Adds the run's record (statistics, simulated time in units of `time_unit`) to the report and,
/// when the run failed, puts a failed "run completed" check in front of `checks` (which it does
/// not add to the report). Returns whether no check failed (report-only checks do not fail).
bool record_run(Runner& runner, const RunKey& key, const SimulationResult& r, double time_unit,
                std::vector<Check>& checks);

/// Check of the relative error (value - reference) / reference against `tolerance`.
Check relative_check(const RunKey& key, const std::string& quantity, double value, double reference,
                     double tolerance);

/// v in the shortest form ("{:g}"), as used in labels and notes.
std::string trimmed(double v);

/// Times (after the first sample) where y changes sign, by linear interpolation.
std::vector<double> zero_crossings(const std::vector<double>& t, const std::vector<double>& y);

/// Frequency, Hz, from successive zero crossings (half periods apart); NaN for fewer than 3.
double crossing_frequency(const std::vector<double>& crossings);

}  // namespace fiberdem::verification
