#include "verification/benchmark.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <exception>
#include <limits>
#include <ostream>
#include <thread>

namespace fiberdem::verification {

Runner::Runner(Report& report, std::ostream& progress, unsigned threads)
    : report_(report), progress_(progress), threads_(std::max(1u, threads)) {}

void Runner::for_each(std::size_t count, const std::function<void(std::size_t)>& job) {
  std::atomic<std::size_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto worker = [&] {
    for (std::size_t i = next++; i < count; i = next++) {
      try {
        job(i);
      } catch (...) {
        std::lock_guard lock(error_mutex);
        if (!error) error = std::current_exception();
      }
    }
  };
  std::vector<std::thread> pool;
  const std::size_t n = std::min<std::size_t>(threads_, count);
  for (std::size_t t = 1; t < n; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

void Runner::progress(const std::string& line) {
  std::lock_guard lock(progress_mutex_);
  progress_ << line << '\n';
  progress_.flush();
}

bool record_run(Runner& runner, const RunKey& key, const SimulationResult& r, double time_unit,
                std::vector<Check>& checks) {
  RunRecord rec;
  rec.key = key;
  rec.wall_time = r.wall_time;
  rec.steps = r.stats.steps;
  rec.rhs_evaluations = r.stats.rhs_evaluations;
  rec.jacobian_evaluations = r.stats.jacobian_evaluations;
  rec.simulated_periods = r.final_time / time_unit;
  rec.failed = r.failed;
  rec.error = r.error;
  runner.report().add_run(rec);
  if (r.failed) {
    constexpr double nan = std::numeric_limits<double>::quiet_NaN();
    Check c = make_check(key, "run completed", nan, nan, nan, 0.0);
    c.note = r.error;
    checks.insert(checks.begin(), c);
  }
  return std::none_of(checks.begin(), checks.end(), [](const Check& c) { return c.failed(); });
}

Check relative_check(const RunKey& key, const std::string& quantity, double value, double reference,
                     double tolerance) {
  return make_check(key, quantity, value, reference, (value - reference) / reference, tolerance);
}

std::string trimmed(double v) {
  return fmt::format("{:g}", v);
}

std::vector<double> zero_crossings(const std::vector<double>& t, const std::vector<double>& y) {
  std::vector<double> c;
  for (std::size_t i = 2; i < std::min(t.size(), y.size()); ++i) {
    const double a = y[i - 1], b = y[i];
    if ((a < 0.0) == (b < 0.0) || a == b) continue;
    c.push_back(t[i - 1] + (t[i] - t[i - 1]) * a / (a - b));
  }
  return c;
}

double crossing_frequency(const std::vector<double>& crossings) {
  if (crossings.size() < 3) return std::numeric_limits<double>::quiet_NaN();
  const double half_periods = static_cast<double>(crossings.size() - 1);
  return half_periods / (2.0 * (crossings.back() - crossings.front()));
}

}  // namespace fiberdem::verification
