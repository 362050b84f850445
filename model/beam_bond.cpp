#include "beam_bond.hpp"

namespace fiberdem {

namespace {

struct Kinematics {
  Mat3 ra, rb;        // body rotations
  Mat3 fa, fb;        // bond frames A = R_a C_a, B = R_b C_b
  Vec3 rho_a, rho_b;  // world lever arms from body centres to joints
  Vec3 d;             // joint gap
  Vec3 theta;         // relative rotation vector, bond frame
};

bool identity_frames(const BondEndGeometry& ga, const BondEndGeometry& gb) {
  const Eigen::Vector4d one(0.0, 0.0, 0.0, 1.0);  // Eigen's coefficient order: x, y, z, w
  return ga.frame.coeffs() == one && gb.frame.coeffs() == one;
}

Kinematics kinematics(const BondEndGeometry& ga, const BondEndGeometry& gb, const BondEndPose& a,
                      const BondEndPose& b) {
  Kinematics k;
  const Quat qa = unit(a.q), qb = unit(b.q);
  // The bond frames as quaternions, and the relative rotation A^T B as their product: no
  // rotation matrix converted back to a quaternion.
  // Fibers' bonds have identity frames: the bond frames are the body frames.
  const bool identity = identity_frames(ga, gb);
  const Quat frame_a = identity ? qa : Quat(qa * ga.frame);
  const Quat frame_b = identity ? qb : Quat(qb * gb.frame);
  k.ra = qa.toRotationMatrix();
  k.rb = qb.toRotationMatrix();
  k.fa = identity ? k.ra : frame_a.toRotationMatrix();
  k.fb = identity ? k.rb : frame_b.toRotationMatrix();
  k.rho_a = k.ra * ga.anchor;
  k.rho_b = k.rb * gb.anchor;
  k.d = (b.x + k.rho_b) - (a.x + k.rho_a);
  k.theta = quat_log_unit(frame_a.conjugate() * frame_b);
  return k;
}

double elastic_energy(const BondStiffness& s, const Kinematics& k) {
  const double sa = k.d.dot(k.fa.col(2)), sb = k.d.dot(k.fb.col(2));
  const Vec3& t = k.theta;
  return 0.5 * s.shear * k.d.squaredNorm() + 0.25 * (s.normal - s.shear) * (sa * sa + sb * sb) +
         0.5 * s.bending * (t.x() * t.x() + t.y() * t.y()) + 0.5 * s.twist * t.z() * t.z();
}

}  // namespace

double BeamBond::energy(const BondEndPose& a, const BondEndPose& b) const {
  return elastic_energy(k_, kinematics(a_, b_, a, b));
}

BondDeformation BeamBond::deformation(const BondEndPose& a, const BondEndPose& b) const {
  const Kinematics k = kinematics(a_, b_, a, b);
  return {k.d, k.theta};
}

BondEvaluation BeamBond::evaluate(const BondEndPose& a, const BondEndPose& b) const {
  const Kinematics k = kinematics(a_, b_, a, b);
  BondEvaluation e;
  e.energy = elastic_energy(k_, k);

  // Stretch and shear: U_t = 1/2 k_s d.d + 1/2 kappa (s_a^2 + s_b^2), kappa = (k_n - k_s) / 2.
  const Vec3 az = k.fa.col(2), bz = k.fb.col(2);
  const double kappa = 0.5 * (k_.normal - k_.shear);
  const double sa = k.d.dot(az), sb = k.d.dot(bz);
  const Vec3 g = k_.shear * k.d + kappa * (sa * az + sb * bz);  // dU/dd
  e.force_a = g;
  e.force_b = -g;
  // Torques are -dU/dphi for a world-frame rotation increment phi of each body.
  e.torque_a = k.rho_a.cross(g) - kappa * sa * az.cross(k.d);
  e.torque_b = -k.rho_b.cross(g) - kappa * sb * bz.cross(k.d);

  // Bending and twist: dU/dphi_b = B Jr^-T(theta) K theta, and the torque on a is opposite.
  const Vec3 m(k_.bending * k.theta.x(), k_.bending * k.theta.y(), k_.twist * k.theta.z());
  const Vec3 tau_b = -(k.fb * right_jacobian_inverse_transpose_times(k.theta, m));
  e.torque_b += tau_b;
  e.torque_a -= tau_b;

  // Damping at the joint midpoint p_m, on the relative velocity of the material points there.
  if (c_.normal > 0.0 || c_.shear > 0.0 || c_.bending > 0.0 || c_.twist > 0.0) {
    Vec3 n = az + bz;
    const double nn = n.norm();
    n = nn > 1e-12 ? Vec3(n / nn) : az;
    const Vec3 lever_a = k.rho_a + 0.5 * k.d;  // p_m - x_a
    const Vec3 lever_b = k.rho_b - 0.5 * k.d;  // p_m - x_b
    const Vec3 u = (b.v + b.w.cross(lever_b)) - (a.v + a.w.cross(lever_a));
    const double un = u.dot(n);
    const Vec3 fd = -(c_.normal * un * n + c_.shear * (u - un * n));  // on b
    const Vec3 wr = b.w - a.w;
    const double wn = wr.dot(n);
    const Vec3 md = -(c_.twist * wn * n + c_.bending * (wr - wn * n));  // on b
    e.force_b += fd;
    e.force_a -= fd;
    e.torque_b += lever_b.cross(fd) + md;
    e.torque_a -= lever_a.cross(fd) + md;
    e.dissipation_power = -(fd.dot(u) + md.dot(wr));
  }
  return e;
}

// Linearisation. Every quantity's differential is a 3x12 (or 1x12) matrix acting on
// z = (dx_a, dphi_a, dx_b, dphi_b) or on y = (dv_a, dw_a, dv_b, dw_b). A world rotation
// increment turns body vectors as dr = dphi x r = -[r]x dphi, so
//   drho_e = -[rho_e] dphi_e,  da_z = -[a_z] dphi_a,  db_z = -[b_z] dphi_b,
//   dd = dx_b - [rho_b] dphi_b - dx_a + [rho_a] dphi_a.
// Relative rotation: A^T B -> exp(-A^T dphi_a) A^T B exp(B^T dphi_b), and with
// Jl^-1(theta) A^T = Jr^-1(theta) B^T (Jl = Exp(theta) Jr) this gives
//   dtheta = Jr^-1(theta) B^T (dphi_b - dphi_a).
// Products follow d(p x q) = -[q]x dp + [p]x dq. The bending torque tau_b = -B Jr^-T m,
// m = K_theta theta, has d tau_b = [u]x dphi_b - B (N + Jr^-T K_theta) dtheta with u = -tau_b and
// N = d(Jr^-T m)/dtheta at fixed m (right_jacobian_inverse_transpose_derivative). Damping:
// dn = (I - n n^T) (da_z + db_z) / |a_z + b_z| (dn = da_z on the degenerate branch), the lever
// arms l_a = rho_a + d/2, l_b = rho_b - d/2, the relative velocity
// u = v_b + w_b x l_b - v_a - w_a x l_a (du/dz = [w_b]x dl_b - [w_a]x dl_a), and
// f_d = -(c_s u + (c_n - c_s)(u.n) n), m_d = -(c_b w_r + (c_t - c_b)(w_r.n) n), w_r = w_b - w_a.
BondLinearisation BeamBond::linearise(const BondEndPose& a, const BondEndPose& b) const {
  using Row = Eigen::Matrix<double, 1, 12>;
  using Mat312 = Eigen::Matrix<double, 3, 12>;
  const Kinematics k = kinematics(a_, b_, a, b);
  const Mat3 id = Mat3::Identity();
  const Vec3 az = k.fa.col(2), bz = k.fb.col(2);
  // m in column block 0 (x_a or v_a), 1 (phi_a or w_a), 2 (x_b or v_b) or 3 (phi_b or w_b)
  auto at = [](int block, const Mat3& m) {
    Mat312 out = Mat312::Zero();
    out.middleCols<3>(3 * block) = m;
    return out;
  };

  // Differentials of the geometry with respect to z.
  const Mat312 p_a = at(1, -skew(k.rho_a)), p_b = at(3, -skew(k.rho_b));
  const Mat312 dd = p_b - p_a + at(2, id) - at(0, id);
  const Mat312 daz = at(1, -skew(az)), dbz = at(3, -skew(bz));

  // Stretch and shear: g = k_s d + kappa (s_a a_z + s_b b_z), s_e = d.e_z.
  const double kappa = 0.5 * (k_.normal - k_.shear);
  const double sa = k.d.dot(az), sb = k.d.dot(bz);
  const Vec3 g = k_.shear * k.d + kappa * (sa * az + sb * bz);
  const Row dsa = az.transpose() * dd + k.d.transpose() * daz;
  const Row dsb = bz.transpose() * dd + k.d.transpose() * dbz;
  const Mat312 dg = k_.shear * dd + kappa * (az * dsa + sa * daz + bz * dsb + sb * dbz);
  Mat312 dfa = dg, dfb = -dg;
  Mat312 dta = -skew(g) * p_a + skew(k.rho_a) * dg - kappa * az.cross(k.d) * dsa -
               kappa * sa * (-skew(k.d) * daz + skew(az) * dd);
  Mat312 dtb = skew(g) * p_b - skew(k.rho_b) * dg - kappa * bz.cross(k.d) * dsb -
               kappa * sb * (-skew(k.d) * dbz + skew(bz) * dd);

  // Bending and twist.
  const Vec3 kt(k_.bending, k_.bending, k_.twist);
  const Vec3 m = kt.cwiseProduct(k.theta);
  const Mat3 jri = right_jacobian_inverse(k.theta);
  const Mat3 jb = jri * k.fb.transpose();
  const Mat312 dtheta = at(3, jb) - at(1, jb);
  const Vec3 u_bend = k.fb * (jri.transpose() * m);  // -tau_b
  const Mat3 dwm =
      right_jacobian_inverse_transpose_derivative(k.theta, m) + jri.transpose() * kt.asDiagonal();
  const Mat312 dtau_b = at(3, skew(u_bend)) - k.fb * dwm * dtheta;
  dtb += dtau_b;
  dta -= dtau_b;

  BondLinearisation out;
  Mat312 vfa = Mat312::Zero(), vfb = Mat312::Zero(), vta = Mat312::Zero(), vtb = Mat312::Zero();
  if (c_.normal > 0.0 || c_.shear > 0.0 || c_.bending > 0.0 || c_.twist > 0.0) {
    const Vec3 nsum = az + bz;
    const double nn = nsum.norm();
    Vec3 n;
    Mat312 dn;
    if (nn > 1e-12) {
      n = nsum / nn;
      dn = (id - n * n.transpose()) / nn * (daz + dbz);
    } else {
      n = az;
      dn = daz;
    }
    const Vec3 lever_a = k.rho_a + 0.5 * k.d, lever_b = k.rho_b - 0.5 * k.d;
    const Mat312 dlever_a = p_a + 0.5 * dd, dlever_b = p_b - 0.5 * dd;
    const Vec3 u = (b.v + b.w.cross(lever_b)) - (a.v + a.w.cross(lever_a));
    const Mat312 du_z = skew(b.w) * dlever_b - skew(a.w) * dlever_a;
    const Mat312 du_y = at(2, id) - at(0, id) + at(1, skew(lever_a)) - at(3, skew(lever_b));
    const double cns = c_.normal - c_.shear, ctb = c_.twist - c_.bending;
    const double un = u.dot(n);
    const Vec3 fd = -(c_.shear * u + cns * un * n);
    const Mat3 nnt = n * n.transpose();
    const Mat312 dfd_z =
        -(c_.shear * du_z + cns * (n * (n.transpose() * du_z + u.transpose() * dn) + un * dn));
    const Mat312 dfd_y = -(c_.shear * du_y + cns * nnt * du_y);
    const Vec3 wr = b.w - a.w;
    const double wn = wr.dot(n);
    const Mat312 dwr_y = at(3, id) - at(1, id);
    const Mat312 dmd_z = -ctb * (n * (wr.transpose() * dn) + wn * dn);
    const Mat312 dmd_y = -(c_.bending * dwr_y + ctb * nnt * dwr_y);
    // F_b += f_d, F_a -= f_d, T_b += l_b x f_d + m_d, T_a -= l_a x f_d + m_d.
    dfb += dfd_z;
    dfa -= dfd_z;
    dtb += -skew(fd) * dlever_b + skew(lever_b) * dfd_z + dmd_z;
    dta -= -skew(fd) * dlever_a + skew(lever_a) * dfd_z + dmd_z;
    vfb = dfd_y;
    vfa = -dfd_y;
    vtb = skew(lever_b) * dfd_y + dmd_y;
    vta = -(skew(lever_a) * dfd_y + dmd_y);
  }
  out.stiffness << -dfa, -dta, -dfb, -dtb;
  out.damping << -vfa, -vta, -vfb, -vtb;
  return out;
}

}  // namespace fiberdem
