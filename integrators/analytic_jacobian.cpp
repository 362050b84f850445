#include "analytic_jacobian.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "integrators/rigid_body_ode.hpp"

namespace fiberdem {

namespace {

using Block = Eigen::Matrix<double, kBodyStride, kBodyStride>;

/// The per-body factors of the Jacobian (see the header), at one state.
struct BodyTerms {
  Mat3 g;             ///< dphi/dtheta = J_l(theta)
  Mat3 force_map;     ///< P_F / m: dv' = force_map dF
  Mat3 torque_map;    ///< P_alpha I_w^-1 P_T: dw' = torque_map dT (0: no rotation)
  Mat3 own_rotation;  ///< P_alpha dalpha/dphi at fixed T
  Mat3 own_spin;      ///< P_alpha dalpha/dw at fixed T
  Mat3 theta_theta;   ///< dtheta'/dtheta
  Mat3 theta_w;       ///< dtheta'/dw
};

BodyTerms body_terms(const BodyInertia& b, const Quat& q, const Vec3& theta, const Vec3& w,
                     const Vec3& torque) {
  BodyTerms t;
  t.g = left_jacobian(theta);
  t.theta_theta = right_jacobian_inverse_transpose_derivative(theta, w);
  t.theta_w = right_jacobian_inverse(theta).transpose();

  // The projections of constrain() and RigidBodyOde::derivative.
  const Mat3 id = Mat3::Identity(), aa = b.axis * b.axis.transpose();
  Mat3 pf = id, pt = id, palpha = id;
  bool rotates = true;
  switch (b.motion) {
    case Motion::free:
      break;
    case Motion::along_axis:
      pf = aa, rotates = false;
      break;
    case Motion::planar:
      pf = id - aa, pt = aa, palpha = aa;
      break;
    case Motion::fixed:
      pf.setZero(), rotates = false;
      break;
  }
  t.force_map = pf / b.mass;
  if (!rotates) {
    t.torque_map.setZero();
    t.own_rotation.setZero();
    t.own_spin.setZero();
    return t;
  }
  const Mat3 iw = world_inertia(q, b.moments);
  const Mat3 iw_inv = iw.inverse();
  const Vec3 iww = iw * w;
  const Vec3 rhs = pt * torque - w.cross(iww);  // b = I_w alpha
  const Vec3 alpha = iw_inv * rhs;
  const Mat3 dh_dphi = skew(w) * (iw * skew(w) - skew(iww));  // h = w x I_w w
  const Mat3 dh_dw = skew(w) * iw - skew(iww);
  t.torque_map = palpha * iw_inv * pt;
  t.own_rotation = palpha * (-skew(alpha) + iw_inv * (skew(rhs) - dh_dphi));
  t.own_spin = -palpha * iw_inv * dh_dw;
  return t;
}

}  // namespace

AnalyticJacobian::AnalyticJacobian(const RigidBodyOde& ode, const BlockJacobian& pattern)
    : ode_(ode), system_(ode.system()), pattern_(pattern), state_(ode.system().body_count()) {
  // Recover each column body's row blocks from the pattern: column 12 j holds 12 consecutive
  // rows per neighbour, in increasing order (BlockJacobian's layout).
  const std::size_t n = system_.body_count();
  if (pattern.size() != static_cast<BlockJacobian::Index>(n * kBodyStride))
    throw std::logic_error("AnalyticJacobian: pattern size does not match the system");
  const auto& colptr = pattern.column_pointers();
  const auto& rows = pattern.row_indices();
  first_slot_.assign(n + 1, 0);
  for (std::size_t j = 0; j < n; ++j) {
    first_slot_[j] = neighbours_.size();
    const auto begin = colptr[j * kBodyStride], end = colptr[j * kBodyStride + 1];
    if ((end - begin) % kBodyStride != 0)
      throw std::logic_error("AnalyticJacobian: pattern is not made of 12x12 blocks");
    for (auto k = begin; k < end; k += kBodyStride)
      neighbours_.push_back(static_cast<std::size_t>(rows[k] / kBodyStride));
  }
  first_slot_[n] = neighbours_.size();
  stiffness_.resize(neighbours_.size());
  damping_.resize(neighbours_.size());
}

std::ptrdiff_t AnalyticJacobian::slot(std::size_t i, std::size_t j) const {
  const auto begin = neighbours_.begin() + static_cast<std::ptrdiff_t>(first_slot_[j]);
  const auto end = neighbours_.begin() + static_cast<std::ptrdiff_t>(first_slot_[j + 1]);
  const auto it = std::lower_bound(begin, end, i);
  return it != end && *it == i ? it - neighbours_.begin() : -1;
}

bool AnalyticJacobian::fill(double t, const double* y, double* values) {
  ode_.unpack(y, state_);
  if (!system_.implicit_linearisation(t, state_, blocks_)) return false;
  // The torque enters dalpha/dtheta (I_w turns with the body).
  system_.implicit_forces(t, state_, forces_);
  const std::size_t n = state_.size();
  for (std::size_t i = 0; i < n; ++i)
    if (!forces_.force[i].allFinite() || !forces_.torque[i].allFinite())
      throw RecoverableEvaluationError("non-finite force or torque on body " + std::to_string(i));

  std::fill(stiffness_.begin(), stiffness_.end(), Mat6::Zero());
  std::fill(damping_.begin(), damping_.end(), Mat6::Zero());
  for (const LinearisationBlock& b : blocks_) {
    const std::ptrdiff_t s = b.row < n && b.col < n ? slot(b.row, b.col) : -1;
    if (s < 0)
      throw std::logic_error("implicit_linearisation couples bodies " + std::to_string(b.row) +
                             " and " + std::to_string(b.col) + " outside implicit_coupling()");
    stiffness_[s] += b.stiffness;
    damping_[s] += b.damping;
  }

  const auto& inertia = system_.inertia();
  std::vector<BodyTerms> terms(n);
  for (std::size_t i = 0; i < n; ++i)
    terms[i] =
        body_terms(inertia[i], state_.q[i],
                   Vec3(y[i * kBodyStride + 3], y[i * kBodyStride + 4], y[i * kBodyStride + 5]),
                   state_.w[i], forces_.torque[i]);

  const auto& colptr = pattern_.column_pointers();
  Block jac;
  for (std::size_t j = 0; j < n; ++j) {
    const BodyTerms& tj = terms[j];
    for (std::size_t s = first_slot_[j]; s < first_slot_[j + 1]; ++s) {
      const std::size_t i = neighbours_[s];
      const BodyTerms& ti = terms[i];
      const Mat6& k = stiffness_[s];
      const Mat6& c = damping_[s];
      jac.setZero();
      if (i == j) {
        jac.block<3, 3>(0, 6).setIdentity();
        jac.block<3, 3>(3, 3) = ti.theta_theta;
        jac.block<3, 3>(3, 9) = ti.theta_w;
      }
      // Rows v' (6) and w' (9); columns x (0), theta (3), v (6), w (9).
      jac.block<3, 3>(6, 0) = -ti.force_map * k.block<3, 3>(0, 0);
      jac.block<3, 3>(6, 3) = -ti.force_map * k.block<3, 3>(0, 3) * tj.g;
      jac.block<3, 3>(6, 6) = -ti.force_map * c.block<3, 3>(0, 0);
      jac.block<3, 3>(6, 9) = -ti.force_map * c.block<3, 3>(0, 3);
      Mat3 rotation = -ti.torque_map * k.block<3, 3>(3, 3);
      Mat3 spin = -ti.torque_map * c.block<3, 3>(3, 3);
      if (i == j) {
        rotation += ti.own_rotation;
        spin += ti.own_spin;
      }
      jac.block<3, 3>(9, 0) = -ti.torque_map * k.block<3, 3>(3, 0);
      jac.block<3, 3>(9, 3) = rotation * tj.g;
      jac.block<3, 3>(9, 6) = -ti.torque_map * c.block<3, 3>(3, 0);
      jac.block<3, 3>(9, 9) = spin;
      // Column c of body j holds this block's 12 rows at offset 12 (s - first_slot_[j]).
      const auto offset = static_cast<BlockJacobian::Index>(kBodyStride * (s - first_slot_[j]));
      for (int col = 0; col < kBodyStride; ++col) {
        double* out = values + colptr[j * kBodyStride + col] + offset;
        for (int row = 0; row < kBodyStride; ++row) out[row] = jac(row, col);
      }
    }
  }
  return true;
}

}  // namespace fiberdem
