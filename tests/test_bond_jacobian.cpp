// Analytic linearisation of the beam bond (BeamBond::linearise) and of DemSystem's implicit
// forces (DemSystem::implicit_linearisation), against central differences of evaluate() and
// implicit_forces(): random deformed, moving poses from tiny (1e-7) to large (|theta| near
// pi/2) relative rotations, every stiffness and damping mode alone and all together; the
// derivative of Jr^-T(theta) m on both sides of its series switch; symmetry at rest.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <ostream>
#include <random>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "model/beam_bond.hpp"
#include "model/dem_system.hpp"
#include "model/fiber_builder.hpp"
#include "test_support.hpp"

namespace fiberdem {
namespace {

using Mat12 = Eigen::Matrix<double, 12, 12>;
using Vec12 = Eigen::Matrix<double, 12, 1>;

/// Expects |got - ref| <= rtol |ref| + floor max|ref| entrywise.
void expect_matrix_near(const Eigen::MatrixXd& got, const Eigen::MatrixXd& ref, double rtol,
                        double floor, const std::string& what) {
  ASSERT_EQ(got.rows(), ref.rows());
  ASSERT_EQ(got.cols(), ref.cols());
  const double scale = ref.cwiseAbs().maxCoeff();
  int bad = 0;
  for (Eigen::Index i = 0; i < ref.rows(); ++i)
    for (Eigen::Index j = 0; j < ref.cols(); ++j) {
      const double tol = rtol * std::abs(ref(i, j)) + floor * scale;
      if (std::abs(got(i, j) - ref(i, j)) > tol && ++bad <= 5)
        ADD_FAILURE() << what << " (" << i << ", " << j << "): analytic " << got(i, j)
                      << ", finite differences " << ref(i, j) << ", scale " << scale;
    }
  EXPECT_EQ(bad, 0) << what;
}

TEST(BondJacobian, RightJacobianInverseTransposeDerivative) {
  std::mt19937 rng(11);
  // Both sides of the c(t) switch at 1e-4 and of the c'(t)/t switch at 0.3, up to near pi.
  for (double angle : {0.0, 1e-7, 5e-5, 2e-4, 0.01, 0.29, 0.31, 1.0, 1.5, 2.5, 3.0}) {
    const Vec3 theta = angle * test::random_unit(rng), m = test::random_vec(rng, 1.0);
    const Mat3 analytic = right_jacobian_inverse_transpose_derivative(theta, m);
    Mat3 fd;
    const double h = 1e-5;
    for (int k = 0; k < 3; ++k) {
      const Vec3 e = h * Vec3::Unit(k);
      fd.col(k) = (right_jacobian_inverse(theta + e).transpose() * m -
                   right_jacobian_inverse(theta - e).transpose() * m) /
                  (2 * h);
    }
    expect_matrix_near(analytic, fd, 1e-7, 1e-9, "angle " + std::to_string(angle));
  }
}

struct JacobianCase {
  std::string name;
  BondStiffness k;
  BondDampingCoefficients c;
  BondEndGeometry a, b;
  double length;  ///< m, joint size: scales positions and levers
};

Quat frame(double ax, double ay, double az, double angle) {
  return quat_exp(angle * Vec3(ax, ay, az).normalized());
}

std::vector<JacobianCase> cases() {
  const BondEndGeometry top{Vec3(0, 0, 0.05), Quat::Identity()};
  const BondEndGeometry bottom{Vec3(0, 0, -0.05), Quat::Identity()};
  const BondEndGeometry odd_a{Vec3(0.02, -0.01, 0.05), frame(1, 2, -1, 0.7)};
  const BondEndGeometry odd_b{Vec3(-0.03, 0.015, -0.04), frame(-2, 1, 3, 1.9)};
  return {
      {"fiber", {1000.0, 385.0, 0.25, 0.19}, {0.8, 0.5, 2e-3, 1.5e-3}, top, bottom, 0.1},
      {"shear_stiffer_odd_frames",
       {200.0, 800.0, 3.0, 7.0},
       {0.3, 0.9, 0.02, 0.05},
       odd_a,
       odd_b,
       0.06},
      {"spread", {1e6, 1e2, 1e-2, 1e3}, {50.0, 0.1, 1e-4, 0.5}, odd_a, bottom, 0.06},
      {"clamp_ghost",
       {2000.0, 770.0, 0.5, 0.38},
       {1.1, 0.7, 3e-3, 2e-3},
       {Vec3::Zero(), frame(0, 1, 1, 0.5)},
       odd_b,
       0.05},
  };
}

void PrintTo(const JacobianCase& c, std::ostream* os) {
  *os << c.name;
}

struct Poses {
  BondEndPose a, b;
};

/// Rest poses (R_a C_a = R_b C_b, coincident joints), then b turned by a world rotation of
/// angle `turn` about a random axis and both ends moved by `shift` (m per length) and rotated by
/// up to `wobble`, with random velocities.
Poses deformed_poses(const JacobianCase& c, double turn, double shift, double wobble,
                     std::mt19937& rng) {
  Poses p;
  p.a.x = test::random_vec(rng, 0.2);
  p.a.q = test::random_quat(rng);
  p.b.q = (p.a.q * c.a.frame * c.b.frame.conjugate()).normalized();
  p.b.x = p.a.x + p.a.q * c.a.anchor - p.b.q * c.b.anchor;
  p.b.q = test::rotate_world(p.b.q, turn * test::random_unit(rng));
  for (BondEndPose* e : {&p.a, &p.b}) {
    e->x += test::random_vec(rng, shift * c.length);
    e->q = test::rotate_world(e->q, test::random_rotation_vector(rng, wobble));
    e->v = test::random_vec(rng, 1.0);
    e->w = test::random_vec(rng, 10.0);
  }
  return p;
}

Vec12 wrench(const BondEvaluation& e) {
  Vec12 w;
  w << e.force_a, e.torque_a, e.force_b, e.torque_b;
  return w;
}

/// -d(F, T)/d(x, phi) and -d(F, T)/d(v, w) by central differences of evaluate().
BondLinearisation central_differences(const BeamBond& bond, const Poses& p, double length) {
  BondLinearisation fd;
  const double hx = 1e-5 * length, hr = 1e-5, hv = 1e-5, hw = 1e-5 / length;
  for (int end = 0; end < 2; ++end)
    for (int k = 0; k < 3; ++k)
      for (int kind = 0; kind < 4; ++kind) {  // x, phi, v, w
        Poses plus = p, minus = p;
        BondEndPose& ep = end == 0 ? plus.a : plus.b;
        BondEndPose& em = end == 0 ? minus.a : minus.b;
        double h = 0.0;
        switch (kind) {
          case 0:
            h = hx, ep.x[k] += h, em.x[k] -= h;
            break;
          case 1:
            h = hr;
            ep.q = test::rotate_world(ep.q, h * Vec3::Unit(k));
            em.q = test::rotate_world(em.q, -h * Vec3::Unit(k));
            break;
          case 2:
            h = hv, ep.v[k] += h, em.v[k] -= h;
            break;
          case 3:
            h = hw, ep.w[k] += h, em.w[k] -= h;
            break;
        }
        const Vec12 col =
            -(wrench(bond.evaluate(plus.a, plus.b)) - wrench(bond.evaluate(minus.a, minus.b))) /
            (2 * h);
        const int column = 6 * end + 3 * (kind % 2) + k;
        (kind < 2 ? fd.stiffness : fd.damping).col(column) = col;
      }
  return fd;
}

/// diag(1, 1/l) per end: rows (F, T/l), columns (x, phi/l) resp. (v, w/l), all in N/m or N s/m.
Mat12 scaled(const Mat12& m, double length) {
  Vec12 s;
  s << Vec3::Ones(), Vec3::Constant(1.0 / length), Vec3::Ones(), Vec3::Constant(1.0 / length);
  return s.asDiagonal() * m * s.asDiagonal();
}

/// Every mode alone (a small one is not hidden behind a large one) and all together.
std::vector<std::pair<BondStiffness, BondDampingCoefficients>> modes(const JacobianCase& c) {
  const BondStiffness k0{};
  const BondDampingCoefficients c0{};
  return {{c.k, c.c},
          {c.k, c0},
          {k0, c.c},
          {{c.k.normal, 0, 0, 0}, c0},
          {{0, c.k.shear, 0, 0}, c0},
          {{0, 0, c.k.bending, 0}, c0},
          {{0, 0, 0, c.k.twist}, c0},
          {k0, {c.c.normal, 0, 0, 0}},
          {k0, {0, c.c.shear, 0, 0}},
          {k0, {0, 0, c.c.bending, 0}},
          {k0, {0, 0, 0, c.c.twist}}};
}

class BondJacobianCases : public testing::TestWithParam<JacobianCase> {};

// Relative rotations: tiny (1e-7), moderate, and large (pi/2 +- 0.15), each with gaps and
// velocities, against central differences (truncation ~1e-10, round-off ~1e-11 relative).
TEST_P(BondJacobianCases, MatchesCentralDifferences) {
  const JacobianCase& c = GetParam();
  std::mt19937 rng(707);
  struct Regime {
    const char* name;
    double turn, shift, wobble;
  };
  const Regime regimes[] = {{"tiny", 0.0, 1e-7, 1e-7},
                            {"moderate", 0.3, 0.05, 0.1},
                            {"near_half_pi", 0.5 * std::numbers::pi, 0.1, 0.15}};
  for (const Regime& r : regimes)
    for (int trial = 0; trial < 4; ++trial) {
      const Poses p = deformed_poses(c, r.turn, r.shift, r.wobble, rng);
      for (const auto& [k, d] : modes(c)) {
        const BeamBond bond(c.a, c.b, k, d);
        const BondLinearisation analytic = bond.linearise(p.a, p.b);
        const BondLinearisation fd = central_differences(bond, p, c.length);
        const std::string what = std::string(r.name) + " trial " + std::to_string(trial) +
                                 " k = (" + std::to_string(k.normal) + ", " +
                                 std::to_string(k.shear) + ", " + std::to_string(k.bending) + ", " +
                                 std::to_string(k.twist) + ") c = (" + std::to_string(d.normal) +
                                 ", " + std::to_string(d.shear) + ", " + std::to_string(d.bending) +
                                 ", " + std::to_string(d.twist) + ")";
        expect_matrix_near(scaled(analytic.stiffness, c.length), scaled(fd.stiffness, c.length),
                           1e-6, 1e-9, what + " stiffness");
        expect_matrix_near(scaled(analytic.damping, c.length), scaled(fd.damping, c.length), 1e-6,
                           1e-9, what + " damping");
      }
    }
}

// At rest the elastic stiffness is the Hessian of U (gradient zero, so the connection term of
// world rotation increments vanishes): symmetric and positive semi-definite, with the six rigid
// motions in its null space. The damping matrix is symmetric at every pose (J^T S J: the same
// lever arms map velocities to u and f_d to wrenches).
TEST_P(BondJacobianCases, SymmetryAtRest) {
  const JacobianCase& c = GetParam();
  std::mt19937 rng(808);
  for (int trial = 0; trial < 3; ++trial) {
    Poses p = deformed_poses(c, 0.0, 0.0, 0.0, rng);
    p.a.v = p.b.v = p.a.w = p.b.w = Vec3::Zero();
    const BondLinearisation l = BeamBond(c.a, c.b, c.k, c.c).linearise(p.a, p.b);
    const Mat12 k = scaled(l.stiffness, c.length);
    const double scale = k.cwiseAbs().maxCoeff();
    EXPECT_LT((k - k.transpose()).cwiseAbs().maxCoeff(), 1e-12 * scale);
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Mat12>(0.5 * (k + k.transpose())).eigenvalues()(0),
              -1e-12 * scale);
    // Rigid translation and rigid rotation about the joint: no force.
    const Vec3 joint = p.a.x + p.a.q * c.a.anchor;
    for (int axis = 0; axis < 3; ++axis) {
      Vec12 translation, rotation;
      const Vec3 e = Vec3::Unit(axis);
      translation << e, Vec3::Zero(), e, Vec3::Zero();
      rotation << e.cross(p.a.x - joint), e, e.cross(p.b.x - joint), e;
      EXPECT_LT((l.stiffness * translation).norm(), 1e-12 * l.stiffness.norm());
      EXPECT_LT((l.stiffness * rotation).norm(), 1e-11 * l.stiffness.norm() * c.length);
    }
    const Mat12 d = scaled(l.damping, c.length);
    EXPECT_LT((d - d.transpose()).cwiseAbs().maxCoeff(), 1e-12 * d.cwiseAbs().maxCoeff());
  }
  // Damping stays symmetric off rest and at speed.
  const Poses p = deformed_poses(c, 1.0, 0.1, 0.2, rng);
  const Mat12 d = scaled(BeamBond(c.a, c.b, c.k, c.c).linearise(p.a, p.b).damping, c.length);
  EXPECT_LT((d - d.transpose()).cwiseAbs().maxCoeff(), 1e-12 * d.cwiseAbs().maxCoeff());
}

std::string case_name(const testing::TestParamInfo<JacobianCase>& param) {
  return param.param.name;
}

INSTANTIATE_TEST_SUITE_P(Cases, BondJacobianCases, testing::ValuesIn(cases()), case_name);

/// A clamped 5-element fiber and a free 3-element one, bond damping, background damping,
/// gravity and two ramped dead loads with lever arms (one on each fiber).
void build_system(DemSystem& sys) {
  FiberMaterial m;
  m.density = 1000.0;
  m.bond_modulus = 1e6;
  m.bond_damping = 0.2;
  FiberGeometry a;
  a.start = Vec3(0, 0, 0);
  a.end = Vec3(0.1, 0.05, 0.5);
  a.radius = 0.01;
  a.elements = 5;
  a.clamp = FiberClamp::start;
  add_fiber(sys, a, m);
  FiberGeometry b = a;
  b.start = Vec3(0.3, 0, 0);
  b.end = Vec3(0.3, 0.4, 0.1);
  b.elements = 3;
  b.clamp = FiberClamp::none;
  add_fiber(sys, b, m);
  sys.set_gravity(Vec3(0, 0, -9.81));
  sys.set_global_damping(0.5);
  for (std::size_t f = 0; f < 2; ++f) {
    DeadLoad load;
    load.body = sys.fibers()[f].tip_body();
    load.anchor = sys.fibers()[f].tip_anchor() + Vec3(0.004, -0.003, 0.0);
    load.force = Vec3(0.3, -0.2, 0.05);
    load.moment = Vec3(0, 1e-3, 0);
    load.ramp = 1.0;
    sys.add_load(load);
  }
}

/// 6n x 6n generalized forces (F_i, T_i) of implicit_forces at s.
Eigen::VectorXd generalized_forces(const DemSystem& sys, double t, const State& s) {
  Forces f;
  sys.implicit_forces(t, s, f);
  Eigen::VectorXd out(6 * s.size());
  for (std::size_t i = 0; i < s.size(); ++i) out.segment<6>(6 * i) << f.force[i], f.torque[i];
  return out;
}

// The summed blocks of DemSystem::implicit_linearisation against central differences of
// implicit_forces in (x, world rotation, v, w) of every body, at a bent, moving state inside
// the load ramp. Blocks only pair bodies that implicit_coupling() pairs.
TEST(DemSystemLinearisation, MatchesCentralDifferences) {
  DemSystem sys;
  build_system(sys);
  std::mt19937 rng(909);
  State s = sys.initial_state();
  const double l = sys.length_scale();
  for (std::size_t i = 0; i < s.size(); ++i) {
    s.x[i] += test::random_vec(rng, 0.05 * l);
    s.q[i] = test::rotate_world(s.q[i], test::random_rotation_vector(rng, 0.3));
    s.v[i] = test::random_vec(rng, 0.1);
    s.w[i] = test::random_vec(rng, 5.0);
  }
  const double t = 0.4;
  std::vector<LinearisationBlock> blocks;
  ASSERT_TRUE(sys.implicit_linearisation(t, s, blocks));
  const std::size_t n = s.size();
  const auto coupling = sys.implicit_coupling();
  const std::set<std::pair<std::size_t, std::size_t>> pairs(coupling.begin(), coupling.end());
  Eigen::MatrixXd k = Eigen::MatrixXd::Zero(6 * n, 6 * n), c = k;
  for (const LinearisationBlock& b : blocks) {
    ASSERT_LT(b.row, n);
    ASSERT_LT(b.col, n);
    EXPECT_TRUE(b.row == b.col || pairs.count({std::min(b.row, b.col), std::max(b.row, b.col)}))
        << b.row << ", " << b.col;
    k.block<6, 6>(6 * b.row, 6 * b.col) += b.stiffness;
    c.block<6, 6>(6 * b.row, 6 * b.col) += b.damping;
  }

  Eigen::MatrixXd k_fd(6 * n, 6 * n), c_fd(6 * n, 6 * n);
  const double hx = 1e-5 * l, hr = 1e-5, hv = 1e-5, hw = 1e-5 / l;
  for (std::size_t j = 0; j < n; ++j)
    for (int kind = 0; kind < 4; ++kind)
      for (int a = 0; a < 3; ++a) {
        State plus = s, minus = s;
        double h = 0.0;
        switch (kind) {
          case 0:
            h = hx, plus.x[j][a] += h, minus.x[j][a] -= h;
            break;
          case 1:
            h = hr;
            plus.q[j] = test::rotate_world(s.q[j], h * Vec3::Unit(a));
            minus.q[j] = test::rotate_world(s.q[j], -h * Vec3::Unit(a));
            break;
          case 2:
            h = hv, plus.v[j][a] += h, minus.v[j][a] -= h;
            break;
          case 3:
            h = hw, plus.w[j][a] += h, minus.w[j][a] -= h;
            break;
        }
        const Eigen::VectorXd col =
            -(generalized_forces(sys, t, plus) - generalized_forces(sys, t, minus)) / (2 * h);
        (kind < 2 ? k_fd : c_fd).col(6 * j + 3 * (kind % 2) + a) = col;
      }
  Eigen::VectorXd scale(6 * n);  // rows (F, T/l), columns (x, phi/l)
  for (std::size_t i = 0; i < n; ++i) scale.segment<6>(6 * i) << 1, 1, 1, 1 / l, 1 / l, 1 / l;
  const auto sc = [&](const Eigen::MatrixXd& m) -> Eigen::MatrixXd {
    return scale.asDiagonal() * m * scale.asDiagonal();
  };
  expect_matrix_near(sc(k), sc(k_fd), 1e-6, 1e-10, "DemSystem stiffness");
  expect_matrix_near(sc(c), sc(c_fd), 1e-6, 1e-10, "DemSystem damping");
}

}  // namespace
}  // namespace fiberdem
