#include "state.hpp"

namespace fiberdem {

std::vector<InverseInertia> inverse_inertia(const std::vector<BodyInertia>& inertia) {
  auto reciprocal = [](double x) { return x > 0.0 ? 1.0 / x : 0.0; };
  std::vector<InverseInertia> out(inertia.size());
  for (std::size_t i = 0; i < inertia.size(); ++i) {
    out[i].mass = reciprocal(inertia[i].mass);
    out[i].moments = inertia[i].moments.unaryExpr(reciprocal);
  }
  return out;
}

double kinetic_energy(const State& s, const std::vector<BodyInertia>& inertia) {
  double e = 0.0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Vec3 iw = world_inertia(s.q[i], inertia[i].moments) * s.w[i];
    e += 0.5 * inertia[i].mass * s.v[i].squaredNorm() + 0.5 * s.w[i].dot(iw);
  }
  return e;
}

}  // namespace fiberdem
