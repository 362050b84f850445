#include "verification/contact_benchmarks.hpp"

#include <string>
#include <utility>

#include "verification/contact_suite.hpp"

namespace fiberdem::verification {

namespace {

const std::vector<std::string> kAllMethods{"explicit", "cvode", "ida", "arkode", "imex"};

}  // namespace

std::vector<Benchmark> contact_benchmarks() {
  auto grid = [](std::vector<std::string> methods, std::vector<double> params,
                 std::vector<double> moduli = {1.0}, std::vector<int> elements = {1}) {
    return Grid{std::move(moduli), std::move(methods), std::move(elements), std::move(params)};
  };
  const std::vector<double> e_values{0.1, 0.3, 0.5, 0.7, 0.9, 1.0};
  const std::vector<double> angles{5, 10, 15, 20, 25, 30, 35, 40, 45, 50, 60, 70, 80, 85};
  std::vector<Benchmark> b;
  b.push_back({"sphere_plane_hertz", contact_suite::sphere_plane_hertz, grid(kAllMethods, {0, 1}),
               grid({"explicit", "cvode"}, {1})});
  b.push_back(
      {"sphere_sphere_hertz", contact_suite::sphere_sphere_hertz, grid(kAllMethods, {0}), Grid{}});
  b.push_back({"restitution", contact_suite::restitution,
               grid(kAllMethods, e_values, {0.01, 0.1, 1.0}),
               grid({"explicit"}, {0.1, 0.5, 1.0}, {0.01, 1.0})});
  b.push_back({"oblique_impact", contact_suite::oblique_impact, grid(kAllMethods, angles),
               grid({"explicit"}, {10, 60})});
  b.push_back({"spherocylinder_drop", contact_suite::spherocylinder_drop,
               grid(kAllMethods, {0, 1, 2}), Grid{}});
  b.push_back({"sphere_chain_energy", contact_suite::sphere_chain_energy,
               grid(kAllMethods, {1}, {1.0}, {5, 10}),
               grid({"explicit", "arkode"}, {1}, {1.0}, {8})});
  b.push_back(
      {"methods_agree", contact_suite::methods_agree, grid(kAllMethods, {0, 1, 2}), Grid{}});
  return b;
}

}  // namespace fiberdem::verification
