#include "integrators/sparse_linear_solver.hpp"

#include <fmt/format.h>

#include <map>
#include <mutex>
#include <stdexcept>

namespace fiberdem {
namespace {

struct Registry {
  std::mutex mutex;
  std::map<std::string, SparseLinearSolverFactory> factories;
};

Registry& registry() {
  static Registry r;
  return r;
}

}  // namespace

void register_sparse_linear_solver(const std::string& name, SparseLinearSolverFactory factory) {
  Registry& r = registry();
  const std::lock_guard lock(r.mutex);
  r.factories[name] = std::move(factory);
}

std::vector<std::string> registered_sparse_linear_solvers() {
  Registry& r = registry();
  const std::lock_guard lock(r.mutex);
  std::vector<std::string> names;
  for (const auto& [name, factory] : r.factories) names.push_back(name);
  return names;
}

std::unique_ptr<SparseLinearSolver> make_sparse_linear_solver(const std::string& name,
                                                              const LinearSolverOptions& options) {
  SparseLinearSolverFactory factory;
  {
    Registry& r = registry();
    const std::lock_guard lock(r.mutex);
    if (const auto it = r.factories.find(name); it != r.factories.end()) factory = it->second;
  }
  if (!factory) {
    if (name == "petsc")
      throw std::invalid_argument(
          "integrator.linear_solver = \"petsc\" is not available: this fiberdem was built "
          "without PETSc. Install Debian's petsc-dev (apt-get install petsc-dev), then configure "
          "again (cmake -S . -B build) and rebuild; the configure step prints \"PETSc back-end: "
          "on\". Or use linear_solver = \"klu\"");
    throw std::invalid_argument(fmt::format(
        "integrator.linear_solver = \"{}\" is not a linear solver of this build", name));
  }
  return factory(options);
}

}  // namespace fiberdem
