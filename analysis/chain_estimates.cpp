#include "analysis/chain_estimates.hpp"

#include <fmt/format.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string_view>

namespace fiberdem {
namespace {

void require_positive(double x, std::string_view name, std::string_view where) {
  if (!(x > 0) || !std::isfinite(x)) {
    throw std::invalid_argument(
        fmt::format("{}: {} must be positive and finite, got {}", where, name, x));
  }
}

void require_angle(double theta, std::string_view where) {
  if (!(theta >= 0 && theta <= std::numbers::pi / 2)) {
    throw std::invalid_argument(
        fmt::format("{}: theta must be in [0, pi/2] rad (inclination from the horizontal), got {}",
                    where, theta));
  }
}

}  // namespace

double chain_fiber_count(double V_f_total, double A_s, double d_f, double AR, double phi,
                         double theta) {
  constexpr std::string_view where = "chain fiber count (Eq. 5)";
  require_positive(V_f_total, "V_f_total", where);
  require_positive(A_s, "A_s", where);
  require_positive(d_f, "d_f", where);
  require_positive(AR, "AR", where);
  require_positive(phi, "phi", where);
  if (phi > 1) throw std::invalid_argument(fmt::format("{}: phi must be <= 1, got {}", where, phi));
  require_angle(theta, where);
  const double s = std::sin(theta);
  if (!(s > 0)) {
    throw std::invalid_argument(
        fmt::format("{}: sin(theta) = 0 (horizontal fibers), N is undefined", where));
  }
  return V_f_total / (A_s * d_f * AR * phi * s);
}

double dispersive_distance_ratio(double AR, double d_f, double theta, double D_c) {
  constexpr std::string_view where = "dispersive distance L_s/D_c";
  require_positive(AR, "AR", where);
  require_positive(d_f, "d_f", where);
  require_positive(D_c, "D_c", where);
  require_angle(theta, where);
  return AR * d_f * std::cos(theta) / (2 * D_c);
}

}  // namespace fiberdem
