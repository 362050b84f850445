#pragma once
/// Elastic beam bond between two rigid elements (Guo et al. bonded sphero-cylinders), in total
/// form so that it has a potential energy.
///
/// Each end carries a joint anchor r (body frame, m) and a bond frame C (body frame; in the rest
/// configuration R_a C_a == R_b C_b, with the bond axis along the bond frame's z). With
/// A = R_a C_a, B = R_b C_b, joint gap d = (x_b + R_b r_b) - (x_a + R_a r_a) and relative
/// rotation vector theta = log(A^T B) (components equal in A and B frames):
///
///   U = 1/2 k_s |d|^2 + 1/4 (k_n - k_s) ((d.a_z)^2 + (d.b_z)^2)          stretch and shear
///     + 1/2 k_bend (theta_x^2 + theta_y^2) + 1/2 k_twist theta_z^2        bending and twist
///
/// Swapping the two ends maps d -> -d, theta -> -theta and leaves U unchanged; U is invariant
/// under rigid motions. For small deformation the stretch term is 1/2 k_n (d.n)^2.
///
/// Damping is viscous per mode on the relative velocity of the two bodies' material points at
/// the joint midpoint (objective: zero under rigid rotation) and on the relative angular
/// velocity, split along n = normalise(a_z + b_z). Damping forces act at the joint midpoint so
/// they conserve angular momentum.

#include "so3.hpp"

namespace fiberdem {

/// Stiffnesses: normal and shear in N/m, bending and twist in N m/rad.
struct BondStiffness {
  double normal = 0.0, shear = 0.0, bending = 0.0, twist = 0.0;
};

/// Viscous coefficients: normal and shear in N s/m, bending and twist in N m s/rad.
struct BondDampingCoefficients {
  double normal = 0.0, shear = 0.0, bending = 0.0, twist = 0.0;
};

/// Pose and velocity of one end's body. A fixed end (a clamp) has zero velocities.
struct BondEndPose {
  Vec3 x = Vec3::Zero();
  Quat q = Quat::Identity();
  Vec3 v = Vec3::Zero();
  Vec3 w = Vec3::Zero();
};

/// Joint geometry of one end in its body frame.
struct BondEndGeometry {
  Vec3 anchor = Vec3::Zero();
  Quat frame = Quat::Identity();
};

struct BondEvaluation {
  Vec3 force_a = Vec3::Zero(), torque_a = Vec3::Zero();  ///< on body a, world, N and N m
  Vec3 force_b = Vec3::Zero(), torque_b = Vec3::Zero();
  double energy = 0.0;             ///< J, elastic
  double dissipation_power = 0.0;  ///< W, >= 0
};

/// Linearisation of a bond's forces about a pose, for the implicit integrators' Jacobian.
/// Unknowns in the order (a, b), 6 per end: stiffness columns (dx, dphi), damping columns
/// (dv, dw), with dphi a world rotation vector applied as q -> exp(dphi) q. Rows in the order
/// (F_a, T_a, F_b, T_b), world frame. stiffness = -d(F, T)/d(dx, dphi) at the given velocities
/// (elastic terms and the position dependence of the damping forces), damping =
/// -d(F, T)/d(v, w). The elastic part of stiffness is symmetric at rest, where it is the Hessian
/// of U, and not off rest (world rotation increments do not commute); damping is symmetric.
struct BondLinearisation {
  Eigen::Matrix<double, 12, 12> stiffness = Eigen::Matrix<double, 12, 12>::Zero();
  Eigen::Matrix<double, 12, 12> damping = Eigen::Matrix<double, 12, 12>::Zero();
};

/// Deformation measures (for output and tests): joint gap and relative rotation vector.
struct BondDeformation {
  Vec3 gap = Vec3::Zero();       ///< d, world, m
  Vec3 rotation = Vec3::Zero();  ///< theta, bond frame, rad
};

class BeamBond {
 public:
  BeamBond(BondEndGeometry a, BondEndGeometry b, BondStiffness k, BondDampingCoefficients c)
      : a_(a), b_(b), k_(k), c_(c) {}

  BondEvaluation evaluate(const BondEndPose& a, const BondEndPose& b) const;
  double energy(const BondEndPose& a, const BondEndPose& b) const;
  BondDeformation deformation(const BondEndPose& a, const BondEndPose& b) const;
  /// Exact derivatives of evaluate() (see BondLinearisation; derivation in beam_bond.cpp).
  BondLinearisation linearise(const BondEndPose& a, const BondEndPose& b) const;

  const BondStiffness& stiffness() const { return k_; }
  const BondDampingCoefficients& damping() const { return c_; }
  const BondEndGeometry& end_a() const { return a_; }
  const BondEndGeometry& end_b() const { return b_; }

 private:
  BondEndGeometry a_, b_;
  BondStiffness k_;
  BondDampingCoefficients c_;
};

}  // namespace fiberdem
