#pragma once
/// Kinematic state of a set of rigid bodies. The integrator owns the one "current" State; laws
/// only read the State they are handed.

#include <cstddef>
#include <vector>

#include "so3.hpp"

namespace fiberdem {

/// How a body may move: freely (6 DOF), only along a fixed world axis (a load-cell plate, no
/// rotation), in the plane normal to the axis and turning about it (planar problems; the axis
/// must be a principal axis of the body), or not at all (a fixed sphere).
enum class Motion { free, along_axis, planar, fixed };

/// Inertia of one rigid body: mass (kg) and principal moments (kg m^2) about the body axes,
/// with its motion constraint.
struct BodyInertia {
  double mass = 0.0;
  Vec3 moments = Vec3::Zero();
  Motion motion = Motion::free;
  Vec3 axis = Vec3::UnitZ();  ///< unit world axis for Motion::along_axis and Motion::planar
};

/// Whether the body may turn (free or planar): fixed and along-axis bodies keep their
/// orientation.
inline bool turns(const BodyInertia& b) {
  return b.motion != Motion::fixed && b.motion != Motion::along_axis;
}

/// Projects a force and torque onto the motions a body allows (the constraint reaction is
/// implied, not computed): along_axis keeps F.axis, planar the in-plane force and the torque
/// about the axis, fixed nothing.
inline void constrain(const BodyInertia& b, Vec3& force, Vec3& torque) {
  switch (b.motion) {
    case Motion::free:
      return;
    case Motion::along_axis:
      force = force.dot(b.axis) * b.axis;
      torque.setZero();
      return;
    case Motion::planar:
      force -= force.dot(b.axis) * b.axis;
      torque = torque.dot(b.axis) * b.axis;
      return;
    case Motion::fixed:
      force.setZero();
      torque.setZero();
      return;
  }
}

/// Positions (m), orientations (unit quaternions, body -> world), velocities (m/s) and
/// world-frame angular velocities (rad/s) of N bodies, structure of arrays.
struct State {
  std::vector<Vec3> x;
  std::vector<Quat> q;
  std::vector<Vec3> v;
  std::vector<Vec3> w;

  explicit State(std::size_t n = 0)
      : x(n, Vec3::Zero()), q(n, Quat::Identity()), v(n, Vec3::Zero()), w(n, Vec3::Zero()) {}
  std::size_t size() const { return x.size(); }
};

/// World-frame inertia tensor of a body with principal moments `moments` at orientation q.
inline Mat3 world_inertia(const Quat& q, const Vec3& moments) {
  const Mat3 r = q.normalized().toRotationMatrix();
  return r * moments.asDiagonal() * r.transpose();
}

/// Reciprocals of a body's mass and principal moments (0 where the inertia is 0): the
/// integrators multiply by them every step, where a division would cost several times more.
struct InverseInertia {
  double mass = 0.0;            ///< 1/kg
  Vec3 moments = Vec3::Zero();  ///< 1/(kg m^2), body axes
};
std::vector<InverseInertia> inverse_inertia(const std::vector<BodyInertia>& inertia);

/// The body's world inertia tensor I_w = R diag(moments) R^T at one orientation, applied to
/// vectors: I_w w and I_w^-1 l, for the integrators' inner loops. A body symmetric about its z
/// axis (moments x == y: fiber elements, spheres) needs only that axis e = R e_z:
/// I_w w = I_t w + (I_a - I_t) (e.w) e, and the same with the reciprocals for I_w^-1 (a third
/// of the work of the rotation matrix and two products); other bodies use the matrix.
class WorldInertia {
 public:
  WorldInertia() = default;
  WorldInertia(const Quat& q, const Vec3& moments, const InverseInertia& inverse)
      : moments_(moments), inverse_(inverse.moments), symmetric_(moments.x() == moments.y()) {
    // (the rotation only where it is used: the integrators form one of these per body several
    // times a step)
    if (symmetric_) [[likely]] {
      // (the axis as three scalars: as a Vec3 member GCC built it on the stack and read it back
      // with a wider load than it was stored with, a store-forwarding stall that perf showed in
      // imex's trial state; measured gain small, 1 to 2 % on the colliding bed)
      ax_ = 2.0 * (q.x() * q.z() + q.w() * q.y());
      ay_ = 2.0 * (q.y() * q.z() - q.w() * q.x());
      az_ = 1.0 - 2.0 * (q.x() * q.x() + q.y() * q.y());
    } else {
      rotation_ = q.toRotationMatrix();
    }
  }
  /// I_w w
  Vec3 times(const Vec3& w) const {
    if (symmetric_) [[likely]]
      return along_axis(moments_.x(), moments_.z() - moments_.x(), w);
    return rotated(rotation_, moments_, w);
  }
  /// I_w^-1 l (zero components where a moment is zero)
  Vec3 solve(const Vec3& l) const {
    if (symmetric_) [[likely]]
      return along_axis(inverse_.x(), inverse_.z() - inverse_.x(), l);
    return rotated(rotation_, inverse_, l);
  }

 private:
  /// a v + b (e.v) e, e the body axis
  Vec3 along_axis(double a, double b, const Vec3& v) const {
    const double k = b * (ax_ * v.x() + ay_ * v.y() + az_ * v.z());
    return Vec3(a * v.x() + k * ax_, a * v.y() + k * ay_, a * v.z() + k * az_);
  }
  /// R diag(d) R^T v, for the bodies that are not axisymmetric (out of line: rare).
  [[gnu::noinline]] static Vec3 rotated(const Mat3& r, const Vec3& d, const Vec3& v) {
    return r * d.cwiseProduct(r.transpose() * v);
  }

  Vec3 moments_ = Vec3::Zero(), inverse_ = Vec3::Zero();
  bool symmetric_ = true;
  double ax_ = 0.0, ay_ = 0.0, az_ = 1.0;  ///< the body z axis in the world, where symmetric_
  Mat3 rotation_;                          ///< where not symmetric_
};

/// Kinetic energy (J) of all bodies.
double kinetic_energy(const State& s, const std::vector<BodyInertia>& inertia);

}  // namespace fiberdem
