#pragma once
/// The one list of time-integration methods: names, what each is, and how to make it. The case
/// reader, the factory, the verification suite and the benchmarks all take the names from here.

#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "integrators/integrator.hpp"

namespace fiberdem {

struct IntegratorMethod {
  std::string_view name;
  std::string_view summary;  ///< one line, for --help and errors
  bool implicit_bonds;       ///< bonds advanced implicitly (false: explicit velocity Verlet)
  std::function<std::unique_ptr<Integrator>(MechanicalSystem&, const State&, double,
                                            const IntegratorSettings&)>
      make;
};

/// All methods, the default first.
const std::vector<IntegratorMethod>& integrator_methods();
/// The method called `name`, or null.
const IntegratorMethod* find_integrator_method(std::string_view name);
/// The names, in order.
std::vector<std::string> integrator_method_names();

}  // namespace fiberdem
