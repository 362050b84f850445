#include "dense_output.hpp"

namespace fiberdem {

void interpolate_state(const State& a, const State& b, double t_a, double t_b, double t,
                       State& out) {
  const double h = t_b - t_a;
  const double s = h > 0.0 ? (t - t_a) / h : 1.0;
  // Hermite basis and its derivative (per unit s).
  const double h00 = (1 + 2 * s) * (1 - s) * (1 - s), h10 = s * (1 - s) * (1 - s);
  const double h01 = s * s * (3 - 2 * s), h11 = s * s * (s - 1);
  const double d00 = 6 * s * (s - 1), d10 = (1 - s) * (1 - 3 * s);
  const double d01 = -d00, d11 = s * (3 * s - 2);
  out = a;
  for (std::size_t i = 0; i < a.size(); ++i) {
    out.x[i] = h00 * a.x[i] + h10 * h * a.v[i] + h01 * b.x[i] + h11 * h * b.v[i];
    out.v[i] = h > 0.0 ? (d00 * a.x[i] + d01 * b.x[i]) / h + d10 * a.v[i] + d11 * b.v[i] : b.v[i];
    out.q[i] = a.q[i].slerp(s, b.q[i]);
    out.w[i] = (1 - s) * a.w[i] + s * b.w[i];
  }
}

void interpolate_state(const State& a, const State& b, const std::vector<Vec3>& acceleration_a,
                       const std::vector<Vec3>& acceleration_b, double t_a, double t_b, double t,
                       State& out) {
  interpolate_state(a, b, t_a, t_b, t, out);  // orientations and angular velocities
  const double h = t_b - t_a;
  if (!(h > 0.0)) return;
  const double s = (t - t_a) / h, s2 = s * s, s3 = s2 * s, s4 = s3 * s, s5 = s4 * s;
  const double p0 = 1 - 10 * s3 + 15 * s4 - 6 * s5, v0 = s - 6 * s3 + 8 * s4 - 3 * s5;
  const double a0 = 0.5 * s2 - 1.5 * s3 + 1.5 * s4 - 0.5 * s5;
  const double p1 = 10 * s3 - 15 * s4 + 6 * s5, v1 = -4 * s3 + 7 * s4 - 3 * s5;
  const double a1 = 0.5 * s3 - s4 + 0.5 * s5;
  const double h00 = (1 + 2 * s) * (1 - s) * (1 - s), h10 = s * (1 - s) * (1 - s);
  const double h01 = s2 * (3 - 2 * s), h11 = s2 * (s - 1);
  for (std::size_t i = 0; i < a.size(); ++i) {
    out.x[i] = p0 * a.x[i] + v0 * h * a.v[i] + a0 * h * h * acceleration_a[i] + p1 * b.x[i] +
               v1 * h * b.v[i] + a1 * h * h * acceleration_b[i];
    out.v[i] =
        h00 * a.v[i] + h10 * h * acceleration_a[i] + h01 * b.v[i] + h11 * h * acceleration_b[i];
  }
}

void StepSampler::sample(const State& s, double t, const std::vector<Vec3>& acceleration,
                         const EnergyLedger& ledger, double t_out) {
  const double f = t > t_previous ? (t_out - t_previous) / (t - t_previous) : 1.0;
  if (t_out >= t)
    output = s;
  else
    interpolate_state(previous, s, acceleration_previous, acceleration, t_previous, t, t_out,
                      output);
  ledger_output = EnergyLedger::interpolate(ledger_previous, ledger, f);
  t_output = t_out;
}

}  // namespace fiberdem
