#pragma once
/// Collects the outcome of the verification benchmarks (checks, runs, curves) and writes the
/// report folder: report.md, checks.csv, `<name>.curve.csv` files and, through plot_report.py,
/// their PNGs. Every add_* is thread safe (benchmark runs finish on worker threads).

#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

namespace fiberdem::verification {

/// Identifies one simulation of a benchmark.
struct RunKey {
  std::string benchmark;
  std::string label;  ///< the benchmark's own parameter, e.g. "alpha=10", "mode 2"
  double E_b = 0.0;   ///< bond modulus, Pa
  std::string method;
  int n = 0;  ///< elements
};

/// How a check is judged.
enum class Criterion {
  error_at_most,   ///< |error| <= tolerance
  value_at_least,  ///< value >= tolerance (convergence orders)
  report_only,     ///< not judged: shown for information, counted apart from passed and failed
};

struct Check {
  RunKey key;
  std::string quantity;
  double value = 0.0;
  double reference = 0.0;
  double error = 0.0;
  double tolerance = 0.0;
  Criterion criterion = Criterion::error_at_most;
  bool passed = false;  ///< the criterion held; always false for report_only
  std::string note;
  bool judged() const { return criterion != Criterion::report_only; }
  bool failed() const { return judged() && !passed; }
};

/// Builds a check and evaluates `passed` from the criterion (non-finite values fail; report_only
/// checks are not judged and never pass).
Check make_check(const RunKey& key, std::string quantity, double value, double reference,
                 double error, double tolerance, Criterion criterion = Criterion::error_at_most);

struct RunRecord {
  RunKey key;
  double wall_time = 0.0;  ///< s
  std::int64_t steps = 0, rhs_evaluations = 0, jacobian_evaluations = 0;
  double simulated_periods = 0.0;  ///< duration / T_1
  bool failed = false;
  std::string error;
};

/// Rows of the numerical-damping table.
struct DampingRow {
  double E_b = 0.0;
  std::string method;
  int n = 0;
  double frequency_error = 0.0;   ///< relative
  double decay_per_period = 0.0;  ///< 1 - (amplitude ratio per period)
  double energy_drift = 0.0;      ///< (E_end - E_0) / E_0 of kinetic + bond energy
  double wall_time = 0.0;
  std::int64_t steps = 0;
};

/// One plot: series of y against a shared x; NaN cells are left empty.
struct Curve {
  std::string name;  ///< file stem; contains ".loglog." for log axes
  std::string x_label;
  std::vector<std::string> series;
  std::vector<double> x;
  std::vector<std::vector<double>> y;  ///< y[series][point]
};

class Report {
 public:
  void add_check(Check check);
  void add_run(RunRecord run);
  void add_damping(DampingRow row);
  void add_curve(Curve curve);
  /// The paragraph under the title: what the suite runs and with which settings.
  void set_preamble(std::string text);
  /// A paragraph shown under the benchmark's heading (reference used, model corrections).
  void add_note(const std::string& benchmark, const std::string& text);

  /// Judged checks that passed and that failed, and the report_only ones.
  int passed() const;
  int failed() const;
  int reported() const;

  /// Writes everything into `dir` (created). Plotting failures are reported in report.md, not
  /// returned. `wall_time` is the whole suite's, `mode` names the matrix (quick or full).
  void write(const std::string& dir, const std::string& mode, double wall_time,
             unsigned threads) const;

 private:
  std::vector<Check> sorted_checks() const;
  std::vector<std::string> benchmark_order() const;

  mutable std::mutex mutex_;
  std::vector<Check> checks_;
  std::vector<RunRecord> runs_;
  std::vector<DampingRow> damping_;
  std::vector<Curve> curves_;
  std::vector<std::pair<std::string, std::string>> notes_;
  std::string preamble_;
};

/// "1e+10" -> "1e10", as used in labels and series names.
std::string format_modulus(double E_b);

}  // namespace fiberdem::verification
