#include "bench_command.hpp"

#include <fmt/format.h>
#include <cstdlib>
#include <iostream>

#include "bench/colliding_bed.hpp"
#include "bench/contact_scaling.hpp"
#include "bench/quasi_static_cantilever.hpp"

namespace fiberdem {

int bench_command(const BenchOptions& options) {
  if (options.filter.empty() ||
      std::string("quasi_static_cantilever").find(options.filter) != std::string::npos) {
    const int elements = 50;
    const double modulus = 1e10;
    fmt::print(
        "quasi_static_cantilever: {} elements, E_b = {:.0e} Pa, slow ramp to P L^2/(EI) = 1e-3,\n"
        "  until the tip is within 1 % of its static deflection\n",
        elements, modulus);
    fmt::print("  {:<9} {:>10} {:>12} {:>10} {:>10} {:>8} {:>10}\n", "method", "wall [s]",
               "sim. t [s]", "steps", "RHS", "Jac", "tip/static");
    QuasiStaticResult results[2];
    const char* methods[2] = {"cvode", "explicit"};
    for (int i = 0; i < 2; ++i) {
      const QuasiStaticResult& r = results[i] =
          run_quasi_static_cantilever(methods[i], elements, modulus);
      fmt::print("  {:<9} {:>10.4f} {:>12.5g} {:>10} {:>10} {:>8} {:>10.5f}\n", r.method,
                 r.wall_time, r.simulated_time, r.stats.steps, r.stats.rhs_evaluations,
                 r.stats.jacobian_evaluations, r.tip_deflection / r.static_deflection);
    }
    fmt::print("  wall-time ratio explicit / cvode = {:.1f}\n",
               results[1].wall_time / results[0].wall_time);
  }
  if (options.filter.empty() ||
      std::string("contact_scaling").find(options.filter) != std::string::npos) {
    print_contact_scaling(ContactScalingOptions{});
  }
  int status = 0;
  if (options.filter.empty() ||
      std::string("colliding_bed").find(options.filter) != std::string::npos) {
    CollidingBedOptions bed;
    if (options.duration) {
      bed.duration = *options.duration;
    } else if (const char* d = std::getenv("FIBERDEM_BENCH_DURATION"); d && *d) {
      char* end = nullptr;
      bed.duration = std::strtod(d, &end);
      if (*end != '\0') bed.duration = 0.0;
    }
    if (!(bed.duration > 0.0)) {
      fmt::print(stderr, "colliding_bed: the duration (FIBERDEM_BENCH_DURATION) must be > 0 s\n");
      return 2;
    }
    if (options.output_dir) {
      bed.output_dir = *options.output_dir;
    } else if (const char* o = std::getenv("FIBERDEM_BENCH_OUTPUT_DIR"); o && *o) {
      bed.output_dir = o;
    }
    status = print_colliding_bed(bed);
  }
  return status;
}

}  // namespace fiberdem
