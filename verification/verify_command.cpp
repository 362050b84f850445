#include "verify_command.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <iostream>
#include <thread>

#include "verification/beam_benchmarks.hpp"
#include "verification/benchmark.hpp"
#include "verification/contact_benchmarks.hpp"
#include "verification/fiber_contact_benchmarks.hpp"
#include "verification/report.hpp"

namespace fiberdem {

namespace {

/// The console's last line; report-only checks are neither passed nor failed.
std::string summary(int passed, int failed, int reported) {
  return fmt::format("verify: {} passed, {} failed, {} reported only (not judged)\n", passed,
                     failed, reported);
}

}  // namespace

int verify_command(const VerifyOptions& options) {
  using namespace verification;
  const auto wall0 = std::chrono::steady_clock::now();
  try {
    std::filesystem::create_directories(options.report_dir);
  } catch (const std::exception& e) {
    std::cerr << "fiberdem verify: cannot create " << options.report_dir << ": " << e.what()
              << '\n';
    return 1;
  }

  Report report;
  report.set_preamble(
      "Beam benchmarks: " + beam_suite_description() +
      "\n\nContact benchmarks: Hertz-Mindlin impacts of spheres and sphero-cylinder elements "
      "against Hertz theory, restitution, impulse theory for oblique impacts, energy "
      "conservation of an elastic chain, and agreement of the four methods."
      "\n\nFiber contact benchmarks: contacts on multi-element fibers, whose dissipation and "
      "forces must not change with the bond modulus, the element count or a tiny tilt: a flat "
      "drop over nine decades of E_b, a stiff fiber resting on a plane, elements meeting side "
      "by side, and a fiber of short elements at rest.");
  std::vector<Benchmark> benchmarks = beam_benchmarks();
  for (Benchmark& b : contact_benchmarks()) benchmarks.push_back(std::move(b));
  for (Benchmark& b : fiber_contact_benchmarks()) benchmarks.push_back(std::move(b));
  // Benchmarks run side by side, one per thread: as many as cores, or OMP_NUM_THREADS when set
  // (CTest reserves the verify_quick test's processors, so `ctest -j` does not oversubscribe).
  unsigned threads = std::thread::hardware_concurrency();
  if (const char* env = std::getenv("OMP_NUM_THREADS"); env && std::atoi(env) > 0)
    threads = static_cast<unsigned>(std::atoi(env));
  threads = std::clamp(threads, 1u, 16u);
  Runner runner(report, std::cerr, threads);
  int selected = 0;
  for (const Benchmark& b : benchmarks) {
    if (b.name.find(options.filter) == std::string::npos) continue;
    const Grid& grid = options.quick ? b.quick : b.full;
    if (grid.empty()) continue;
    ++selected;
    try {
      b.run(grid, runner);
    } catch (const std::exception& e) {
      // A benchmark that throws (a model or reference error) fails as a whole; the others run.
      Check c = make_check({b.name, "", 0.0, "", 0}, "benchmark completed", 0.0, 0.0, 1.0, 0.0);
      c.passed = false;
      c.note = e.what();
      report.add_check(c);
      std::cerr << "verify: " << b.name << " FAILED: " << e.what() << '\n';
    }
  }
  if (selected == 0)
    std::cerr << fmt::format("fiberdem verify: no benchmark matches filter \"{}\"\n",
                             options.filter);

  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  try {
    report.write(options.report_dir, options.quick ? "quick" : "full", wall, threads);
  } catch (const std::exception& e) {
    std::cerr << "fiberdem verify: writing the report failed: " << e.what() << '\n';
    std::cout << summary(report.passed(), report.failed() + 1, report.reported());
    return 1;
  }
  const int failed = report.failed();
  std::cout << summary(report.passed(), failed, report.reported());
  std::cerr << fmt::format("fiberdem verify: report in {} ({:.1f} s)\n", options.report_dir, wall);
  return failed == 0 && selected > 0 ? 0 : 1;
}

}  // namespace fiberdem
