#include "rigid_body_ode.hpp"

#include <algorithm>
#include <cmath>

namespace fiberdem {

namespace {

Vec3 rotation_of(const double* body) {
  return Vec3(body[3], body[4], body[5]);
}

}  // namespace

std::vector<double> tolerance_vector(std::size_t bodies, const Tolerances& tol) {
  std::vector<double> a(bodies * kBodyStride);
  for (std::size_t i = 0; i < bodies; ++i) {
    double* p = a.data() + i * kBodyStride;
    for (int k = 0; k < 3; ++k) p[k] = tol.position;
    for (int k = 3; k < 6; ++k) p[k] = tol.orientation;
    for (int k = 6; k < 9; ++k) p[k] = tol.velocity;
    for (int k = 9; k < 12; ++k) p[k] = tol.angular_velocity;
  }
  return a;
}

RigidBodyOde::RigidBodyOde(MechanicalSystem& system)
    : system_(system),
      inverse_(inverse_inertia(system.inertia())),
      reference_(system.body_count(), Quat::Identity()),
      state_(system.body_count()) {}

void RigidBodyOde::pack(const State& s, double* y) {
  for (std::size_t i = 0; i < s.size(); ++i, y += kBodyStride) {
    reference_[i] = unit(s.q[i]);
    for (int k = 0; k < 3; ++k) y[k] = s.x[i][k];
    for (int k = 3; k < 6; ++k) y[k] = 0.0;
    for (int k = 0; k < 3; ++k) y[6 + k] = s.v[i][k];
    for (int k = 0; k < 3; ++k) y[9 + k] = s.w[i][k];
  }
}

void RigidBodyOde::unpack(const double* y, State& s) const {
  for (std::size_t i = 0; i < s.size(); ++i, y += kBodyStride) {
    s.x[i] = Vec3(y[0], y[1], y[2]);
    s.q[i] = unit(turned(reference_[i], rotation_of(y)));
    s.v[i] = Vec3(y[6], y[7], y[8]);
    s.w[i] = Vec3(y[9], y[10], y[11]);
  }
}

double RigidBodyOde::max_rotation(const double* y) const {
  double largest = 0.0;
  for (std::size_t i = 0; i < reference_.size(); ++i, y += kBodyStride)
    largest = std::max(largest, rotation_of(y).norm());
  return largest;
}

void RigidBodyOde::rebase(double* y) {
  for (std::size_t i = 0; i < reference_.size(); ++i, y += kBodyStride) {
    reference_[i] = unit(turned(reference_[i], rotation_of(y)));
    for (int k = 3; k < 6; ++k) y[k] = 0.0;
  }
  ++rebases_;
}

void RigidBodyOde::derivative(const State& s, const Forces& f, const double* y,
                              double* ydot) const {
  const auto& inertia = system_.inertia();
  for (std::size_t i = 0; i < s.size(); ++i, y += kBodyStride, ydot += kBodyStride) {
    const Vec3& w = s.w[i];
    const Vec3 theta_dot = right_jacobian_inverse_transpose_times(rotation_of(y), w);  // J_l^-1 w
    Vec3 force = f.force[i], torque = f.torque[i];
    constrain(inertia[i], force, torque);
    const Vec3 a = inverse_[i].mass * force;
    Vec3 alpha = Vec3::Zero();
    if (turns(inertia[i])) {
      const WorldInertia iw(s.q[i], inertia[i].moments, inverse_[i]);
      alpha = iw.solve(torque - w.cross(iw.times(w)));
      if (inertia[i].motion == Motion::planar) alpha = alpha.dot(inertia[i].axis) * inertia[i].axis;
    }
    for (int k = 0; k < 3; ++k) {
      ydot[k] = s.v[i][k];
      ydot[3 + k] = theta_dot[k];
      ydot[6 + k] = a[k];
      ydot[9 + k] = alpha[k];
    }
  }
}

void RigidBodyOde::rhs(double t, const double* y, double* ydot, bool include_explicit) {
  unpack(y, state_);
  system_.implicit_forces(t, state_, forces_);
  if (include_explicit) system_.explicit_forces(t, state_, forces_);
  ++evaluations_;
  for (std::size_t i = 0; i < state_.size(); ++i)
    if (!forces_.force[i].allFinite() || !forces_.torque[i].allFinite())
      throw RecoverableEvaluationError("non-finite force or torque on body " + std::to_string(i));
  derivative(state_, forces_, y, ydot);
}

void RigidBodyOde::explicit_rhs(double t, const double* y, double* ydot) {
  unpack(y, state_);
  forces_.reset(state_.size());
  system_.explicit_forces(t, state_, forces_);
  ++evaluations_;
  const auto& inertia = system_.inertia();
  for (std::size_t i = 0; i < state_.size(); ++i) {
    double* d = ydot + i * kBodyStride;
    Vec3 force = forces_.force[i], torque = forces_.torque[i];
    constrain(inertia[i], force, torque);
    const Vec3 a = inverse_[i].mass * force;
    Vec3 alpha = Vec3::Zero();
    if (turns(inertia[i])) {
      alpha = WorldInertia(state_.q[i], inertia[i].moments, inverse_[i]).solve(torque);
      if (inertia[i].motion == Motion::planar) alpha = alpha.dot(inertia[i].axis) * inertia[i].axis;
    }
    for (int k = 0; k < 3; ++k) {
      d[k] = 0.0;
      d[3 + k] = 0.0;
      d[6 + k] = a[k];
      d[9 + k] = alpha[k];
    }
  }
}

}  // namespace fiberdem
