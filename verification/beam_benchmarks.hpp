#pragma once
/// The beam verification benchmarks: a clamped-free fiber under static loads
/// (beam_static_benchmarks.cpp) and in free vibration (beam_vibration_benchmarks.cpp), each
/// compared with its analytic answer (beam_reference.hpp) for a grid of bond moduli, integration
/// methods and element counts.
///
/// Every benchmark is built as a CaseSpec and run through build_model() and simulate(), the
/// same path as `fiberdem run`. For each bond modulus E_b the physical parameters scale so the
/// nondimensional problem is identical; the numerical settings are the defaults for all E_b.

#include <string>
#include <vector>

#include "verification/benchmark.hpp"

namespace fiberdem::verification {

/// The report's opening paragraph: the fiber, the scaling with E_b, the shared settings.
std::string beam_suite_description();

/// All benchmarks with their full and quick matrices, in report order. Grids: `moduli` are bond
/// moduli E_b, `elements` element counts, `params` the benchmark's own list (load factors, moment
/// factors, mode numbers).
std::vector<Benchmark> beam_benchmarks();

}  // namespace fiberdem::verification
