#include "verification/report.hpp"

#include "app/analysis_script.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>
#include <tuple>

namespace fiberdem::verification {

namespace {

int method_rank(const std::string& m) {
  static const char* const order[] = {"explicit", "cvode", "ida", "arkode"};
  for (int i = 0; i < 4; ++i)
    if (m == order[i]) return i;
  return 4;
}

/// Orders labels so that embedded numbers compare by value ("alpha=3" < "alpha=10").
bool natural_less(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    const bool da = std::isdigit(static_cast<unsigned char>(a[i])) != 0;
    const bool db = std::isdigit(static_cast<unsigned char>(b[j])) != 0;
    if (da && db) {
      char* ea = nullptr;
      char* eb = nullptr;
      const double x = std::strtod(a.c_str() + i, &ea);
      const double y = std::strtod(b.c_str() + j, &eb);
      if (x != y) return x < y;
      i = static_cast<std::size_t>(ea - a.c_str());
      j = static_cast<std::size_t>(eb - b.c_str());
      continue;
    }
    if (a[i] != b[j]) return a[i] < b[j];
    ++i;
    ++j;
  }
  return a.size() - i < b.size() - j;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string md_cell(const std::string& s) {
  std::string r;
  for (char c : s)
    r += c == '|' ? std::string("\\|") : c == '\n' ? std::string(" ") : std::string(1, c);
  return r;
}

std::string num(double v, const char* spec = "{:.6g}") {
  return std::isfinite(v) ? fmt::format(fmt::runtime(spec), v) : std::string("n/a");
}

/// The tolerance column of a judged check.
std::string tolerance_text(const Check& c) {
  return fmt::format("{} {:.3g}",
                     c.criterion == Criterion::value_at_least ? ">=" : "<=", c.tolerance);
}

/// passed, failed or reported (report_only: not judged).
const char* status_text(const Check& c) {
  return !c.judged() ? "reported" : c.passed ? "passed" : "failed";
}

/// Checks of `benchmark` (all: "") with `status` (any: "").
int count_checks(const std::vector<Check>& checks, const std::string& benchmark,
                 const std::string& status) {
  return static_cast<int>(std::count_if(checks.begin(), checks.end(), [&](const Check& c) {
    return (benchmark.empty() || c.key.benchmark == benchmark) &&
           (status.empty() || status == status_text(c));
  }));
}

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[64];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M UTC", &tm);
  return buf;
}

void write_curve(const std::filesystem::path& dir, const Curve& c) {
  std::ofstream f(dir / (c.name + ".curve.csv"));
  f << csv_field(c.x_label);
  for (const auto& s : c.series) f << ',' << csv_field(s);
  f << '\n';
  for (std::size_t i = 0; i < c.x.size(); ++i) {
    f << fmt::format("{:.10g}", c.x[i]);
    for (const auto& y : c.y) {
      f << ',';
      if (i < y.size() && std::isfinite(y[i])) f << fmt::format("{:.10g}", y[i]);
    }
    f << '\n';
  }
}

/// Runs plot_report.py on the folder; returns a one-line status for the report.
std::string plot_curves(const std::filesystem::path& dir) {
  const std::string python = "/usr/bin/python3";
  const auto located = locate_script("verification/plot_report.py");
  if (!std::filesystem::exists(python)) return "plots not made: " + python + " not found";
  if (!located)
    return "plots not made: verification/plot_report.py is not beside the executable "
           "(share/fiberdem/; set FIBERDEM_SCRIPTS_DIR)";
  const std::filesystem::path script = *located;
  const std::string cmd = fmt::format("'{}' '{}' '{}' > '{}' 2>&1", python, script.string(),
                                      dir.string(), (dir / "plot.log").string());
  const int rc = std::system(cmd.c_str());
  if (rc != 0)
    return fmt::format(
        "plot_report.py failed (status {}); see plot.log (verification does not "
        "depend on it)",
        rc);
  return "plots made by plot_report.py";
}

}  // namespace

std::string format_modulus(double E_b) {
  const int e = static_cast<int>(std::lround(std::log10(E_b)));
  if (std::abs(E_b - std::pow(10.0, e)) <= 1e-9 * E_b) return fmt::format("1e{}", e);
  return fmt::format("{:.3g}", E_b);
}

Check make_check(const RunKey& key, std::string quantity, double value, double reference,
                 double error, double tolerance, Criterion criterion) {
  Check c;
  c.key = key;
  c.quantity = std::move(quantity);
  c.value = value;
  c.reference = reference;
  c.error = error;
  c.tolerance = tolerance;
  c.criterion = criterion;
  switch (criterion) {
    case Criterion::error_at_most:
      c.passed = std::isfinite(error) && std::abs(error) <= tolerance;
      break;
    case Criterion::value_at_least:
      c.passed = std::isfinite(value) && value >= tolerance;
      break;
    case Criterion::report_only:
      c.passed = false;
      break;
  }
  return c;
}

void Report::add_check(Check check) {
  std::lock_guard lock(mutex_);
  checks_.push_back(std::move(check));
}

void Report::add_run(RunRecord run) {
  std::lock_guard lock(mutex_);
  runs_.push_back(std::move(run));
}

void Report::add_damping(DampingRow row) {
  std::lock_guard lock(mutex_);
  damping_.push_back(std::move(row));
}

void Report::add_curve(Curve curve) {
  std::lock_guard lock(mutex_);
  curves_.push_back(std::move(curve));
}

void Report::set_preamble(std::string text) {
  std::lock_guard lock(mutex_);
  preamble_ = std::move(text);
}

void Report::add_note(const std::string& benchmark, const std::string& text) {
  std::lock_guard lock(mutex_);
  notes_.emplace_back(benchmark, text);
}

int Report::passed() const {
  std::lock_guard lock(mutex_);
  return count_checks(checks_, "", "passed");
}

int Report::failed() const {
  std::lock_guard lock(mutex_);
  return count_checks(checks_, "", "failed");
}

int Report::reported() const {
  std::lock_guard lock(mutex_);
  return count_checks(checks_, "", "reported");
}

std::vector<std::string> Report::benchmark_order() const {
  std::vector<std::string> order;
  auto add = [&](const std::string& b) {
    if (std::find(order.begin(), order.end(), b) == order.end()) order.push_back(b);
  };
  for (const auto& [b, text] : notes_) add(b);
  for (const Check& c : checks_) add(c.key.benchmark);
  return order;
}

namespace {

/// Sort key: benchmark (as registered), label, E_b, method, orders after runs, n.
template <class T>
void sort_by_key(std::vector<T>& items, const std::vector<std::string>& benchmarks,
                 const RunKey& (*key)(const T&), int (*group)(const T&)) {
  auto bench_rank = [&](const std::string& b) {
    return std::find(benchmarks.begin(), benchmarks.end(), b) - benchmarks.begin();
  };
  std::stable_sort(items.begin(), items.end(), [&](const T& x, const T& y) {
    const RunKey& a = key(x);
    const RunKey& b = key(y);
    if (bench_rank(a.benchmark) != bench_rank(b.benchmark))
      return bench_rank(a.benchmark) < bench_rank(b.benchmark);
    if (a.label != b.label) return natural_less(a.label, b.label);
    if (a.E_b != b.E_b) return a.E_b < b.E_b;
    if (method_rank(a.method) != method_rank(b.method))
      return method_rank(a.method) < method_rank(b.method);
    if (a.method != b.method) return a.method < b.method;
    if (group(x) != group(y)) return group(x) < group(y);
    return a.n < b.n;
  });
}

const RunKey& check_key(const Check& c) {
  return c.key;
}
int check_group(const Check& c) {
  return c.quantity.rfind("order ", 0) == 0 ? 1 : 0;
}
const RunKey& run_key(const RunRecord& r) {
  return r.key;
}
int run_group(const RunRecord&) {
  return 0;
}

}  // namespace

std::vector<Check> Report::sorted_checks() const {
  std::vector<Check> checks = checks_;
  sort_by_key(checks, benchmark_order(), &check_key, &check_group);
  return checks;
}

void Report::write(const std::string& dir_name, const std::string& mode, double wall_time,
                   unsigned threads) const {
  std::lock_guard lock(mutex_);
  const std::filesystem::path dir(dir_name);
  std::filesystem::create_directories(dir);
  const std::vector<std::string> benchmarks = benchmark_order();
  const std::vector<Check> checks = sorted_checks();
  std::vector<RunRecord> runs = runs_;
  sort_by_key(runs, benchmarks, &run_key, &run_group);

  {
    std::ofstream f(dir / "checks.csv");
    f << "benchmark,label,E_b,method,n,quantity,value,reference,error,tolerance,criterion,status,"
         "note\n";
    for (const Check& c : checks) {
      const char* crit = c.criterion == Criterion::error_at_most    ? "abs_error_at_most"
                         : c.criterion == Criterion::value_at_least ? "value_at_least"
                                                                    : "report_only";
      f << fmt::format("{},{},{:g},{},{},{},{:.10g},{:.10g},{:.6g},{:g},{},{},{}\n",
                       csv_field(c.key.benchmark), csv_field(c.key.label), c.key.E_b,
                       csv_field(c.key.method), c.key.n, csv_field(c.quantity), c.value,
                       c.reference, c.error, c.tolerance, crit, status_text(c), csv_field(c.note));
    }
  }
  for (const Curve& c : curves_) write_curve(dir, c);
  const std::string plot_status = curves_.empty() ? std::string("no curves") : plot_curves(dir);

  std::ofstream md(dir / "report.md");
  md << "# fiberdem verification report\n\n";
  md << fmt::format("{} - matrix: {} - {} worker threads - suite wall time {:.1f} s\n\n", utc_now(),
                    mode, threads, wall_time);
  if (!preamble_.empty()) md << preamble_ << "\n\n";

  md << "## Summary\n\nReported-only checks are shown for information and not judged.\n\n"
        "| benchmark | checks | passed | failed | reported only |\n|---|---|---|---|---|\n";
  for (const std::string& b : benchmarks)
    md << fmt::format("| {} | {} | {} | {} | {} |\n", b, count_checks(checks, b, ""),
                      count_checks(checks, b, "passed"), count_checks(checks, b, "failed"),
                      count_checks(checks, b, "reported"));
  md << '\n';

  for (const std::string& b : benchmarks) {
    md << "## " << b << "\n\n";
    for (const auto& [nb, text] : notes_)
      if (nb == b) md << text << "\n\n";
    // The judged checks, then the report-only ones in a table of their own.
    for (const bool judged : {true, false}) {
      std::vector<const Check*> rows;
      for (const Check& c : checks)
        if (c.key.benchmark == b && c.judged() == judged) rows.push_back(&c);
      if (rows.empty()) continue;
      const bool any_note =
          std::any_of(rows.begin(), rows.end(), [](const Check* c) { return !c->note.empty(); });
      if (!judged) md << "Reported only (not judged):\n\n";
      md << "| case | E_b | method | n | quantity | value | reference | error |"
         << (judged ? " tolerance | ok |" : "") << (any_note ? " note |" : "")
         << "\n|---|---|---|---|---|---|---|---|" << (judged ? "---|---|" : "")
         << (any_note ? "---|" : "") << '\n';
      for (const Check* c : rows) {
        const bool order = check_group(*c) == 1;
        md << fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} |", md_cell(c->key.label),
                          format_modulus(c->key.E_b), c->key.method, c->key.n, md_cell(c->quantity),
                          num(c->value, order ? "{:.2f}" : "{:.6g}"),
                          order ? "" : num(c->reference), order ? "" : num(c->error, "{:.2e}"));
        if (judged)
          md << fmt::format(" {} | {} |", tolerance_text(*c), c->passed ? "pass" : "**FAIL**");
        if (any_note) md << ' ' << md_cell(c->note) << " |";
        md << '\n';
      }
      md << '\n';
    }
    for (const Curve& c : curves_)
      if (c.name.rfind(b, 0) == 0 && std::filesystem::exists(dir / (c.name + ".png")))
        md << fmt::format("![{0}]({0}.png)\n\n", c.name);
  }

  if (!damping_.empty()) {
    std::vector<DampingRow> rows = damping_;
    std::sort(rows.begin(), rows.end(), [](const DampingRow& a, const DampingRow& b) {
      return std::make_tuple(method_rank(a.method), a.E_b) <
             std::make_tuple(method_rank(b.method), b.E_b);
    });
    md << "## Numerical damping (undamped mode-1 free vibration, 10 periods)\n\n"
          "| method | E_b | n | frequency error | amplitude decay per period | energy change | "
          "steps | wall [s] |\n|---|---|---|---|---|---|---|---|\n";
    for (const DampingRow& r : rows)
      md << fmt::format("| {} | {} | {} | {} | {} | {} | {} | {:.2f} |\n", r.method,
                        format_modulus(r.E_b), r.n, num(r.frequency_error, "{:+.3e}"),
                        num(r.decay_per_period, "{:.3e}"), num(r.energy_drift, "{:+.3e}"), r.steps,
                        r.wall_time);
    md << '\n';
  }

  md << "## Solver statistics\n\n### Per method\n\n"
        "| method | runs | wall [s] | steps | rhs evaluations | jacobian evaluations |\n"
        "|---|---|---|---|---|---|\n";
  std::map<std::tuple<int, std::string>,
           std::tuple<int, double, std::int64_t, std::int64_t, std::int64_t>>
      per_method;
  for (const RunRecord& r : runs) {
    auto& [count, wall, steps, rhs, jac] = per_method[{method_rank(r.key.method), r.key.method}];
    ++count;
    wall += r.wall_time;
    steps += r.steps;
    rhs += r.rhs_evaluations;
    jac += r.jacobian_evaluations;
  }
  for (const auto& [k, v] : per_method)
    md << fmt::format("| {} | {} | {:.1f} | {} | {} | {} |\n", std::get<1>(k), std::get<0>(v),
                      std::get<1>(v), std::get<2>(v), std::get<3>(v), std::get<4>(v));
  md << fmt::format(
      "\nRuns share {} worker threads, so a run's wall time includes some "
      "contention.\n\n### Per run\n\n",
      threads);
  md << "| benchmark | case | E_b | method | n | t_end/T_1 | wall [s] | steps | rhs | jac | status "
        "|\n|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const RunRecord& r : runs)
    md << fmt::format("| {} | {} | {} | {} | {} | {:.3g} | {:.3f} | {} | {} | {} | {} |\n",
                      r.key.benchmark, md_cell(r.key.label), format_modulus(r.key.E_b),
                      r.key.method, r.key.n, r.simulated_periods, r.wall_time, r.steps,
                      r.rhs_evaluations, r.jacobian_evaluations,
                      r.failed ? "**failed**: " + md_cell(r.error) : std::string("ok"));
  md << "\n## Plots\n\n" << plot_status << ".\n\n";
  md << fmt::format("**{} passed, {} failed, {} reported only (not judged)**\n",
                    count_checks(checks, "", "passed"), count_checks(checks, "", "failed"),
                    count_checks(checks, "", "reported"));
}

}  // namespace fiberdem::verification
