#include "dem_system.hpp"

#include <algorithm>
#include <cmath>

namespace fiberdem {

double CriticalSteps::min() const {
  return std::min({bond_axial, bond_shear, bond_bending, bond_twist, bond, contact});
}

int DemSystem::add_body(const BodyInertia& inertia, const Vec3& x, const Quat& q) {
  inertia_.push_back(inertia);
  initial_.x.push_back(x);
  initial_.q.push_back(q.normalized());
  initial_.v.push_back(Vec3::Zero());
  initial_.w.push_back(Vec3::Zero());
  return static_cast<int>(inertia_.size()) - 1;
}

BondEndPose DemSystem::end_pose(const State& s, int body, const BondEndPose& fixed) const {
  if (body == BondLink::fixed) return fixed;
  const auto i = static_cast<std::size_t>(body);
  return {s.x[i], s.q[i], s.v[i], s.w[i]};
}

Vec3 DemSystem::fiber_tip(const State& s, std::size_t fiber) const {
  const FiberRecord& f = fibers_.at(fiber);
  const auto i = static_cast<std::size_t>(f.tip_body());
  return s.x[i] + s.q[i].normalized() * f.tip_anchor();
}

std::vector<DemSystem::BondSample> DemSystem::bond_samples(const State& s) const {
  std::vector<BondSample> out(bonds_.size());
  for (std::size_t k = 0; k < bonds_.size(); ++k) {
    const BondLink& link = bonds_[k];
    const BondEndPose a = end_pose(s, link.body_a, link.fixed_a);
    const BondEndPose b = end_pose(s, link.body_b, link.fixed_b);
    out[k].energy = link.law.energy(a, b);
    out[k].position = link.body_a != BondLink::fixed
                          ? Vec3(a.x + a.q.normalized() * link.law.end_a().anchor)
                          : Vec3(b.x + b.q.normalized() * link.law.end_b().anchor);
  }
  return out;
}

double DemSystem::gravity_energy(const State& s) const {
  double e = 0.0;
  for (std::size_t i = 0; i < body_count(); ++i) e -= inertia_[i].mass * gravity_.dot(s.x[i]);
  return e;
}

void DemSystem::add_bond(BondLink link) {
  const int k = static_cast<int>(bonds_.size());
  for (const int body : {link.body_a, link.body_b})
    if (body != BondLink::fixed) {
      const auto i = static_cast<std::size_t>(body);
      if (bonds_of_body_.size() <= i) bonds_of_body_.resize(i + 1);
      bonds_of_body_[i].push_back(k);
    }
  const int owner = link.body_a == BondLink::fixed   ? link.body_b
                    : link.body_b == BondLink::fixed ? link.body_a
                                                     : std::min(link.body_a, link.body_b);
  if (!bond_owner_.empty() && owner < bond_owner_.back()) owners_in_order_ = false;
  bond_owner_.push_back(owner);
  bonds_.push_back(std::move(link));
}

void DemSystem::add_load(const DeadLoad& load) {
  const auto i = static_cast<std::size_t>(load.body);
  if (loads_of_body_.size() <= i) loads_of_body_.resize(i + 1);
  loads_of_body_[i].push_back(static_cast<int>(loads_.size()));
  loads_.push_back(load);
}

void DemSystem::add_body_terms(double t, const State& s, std::size_t i, Forces& out,
                               ForcePowers& powers) const {
  const Vec3 fg = inertia_[i].mass * gravity_;
  out.force[i] += fg;
  powers.external += fg.dot(s.v[i]);
  if (global_damping_ > 0.0) {
    const Vec3 fd = -global_damping_ * inertia_[i].mass * s.v[i];
    const Vec3 td = -global_damping_ * (world_inertia(s.q[i], inertia_[i].moments) * s.w[i]);
    out.force[i] += fd;
    out.torque[i] += td;
    powers.dissipation -= fd.dot(s.v[i]) + td.dot(s.w[i]);
  }
  if (i >= loads_of_body_.size()) return;
  for (const int l : loads_of_body_[i]) {
    const DeadLoad& load = loads_[static_cast<std::size_t>(l)];
    const double f = load.factor(t);
    const Vec3 lever = s.q[i].normalized() * load.anchor;
    const Vec3 force = f * load.force, moment = f * load.moment;
    out.force[i] += force;
    out.torque[i] += lever.cross(force) + moment;
    powers.external += force.dot(s.v[i] + s.w[i].cross(lever)) + moment.dot(s.w[i]);
  }
}

namespace {

/// Adds one evaluated bond to its movable ends' forces and its dissipation to the powers.
void add_bond_result(const BondLink& link, const BondEvaluation& e, Forces& out,
                     ForcePowers& powers) {
  if (link.body_a != BondLink::fixed) {
    out.force[link.body_a] += e.force_a;
    out.torque[link.body_a] += e.torque_a;
  }
  if (link.body_b != BondLink::fixed) {
    out.force[link.body_b] += e.force_b;
    out.torque[link.body_b] += e.torque_b;
  }
  powers.bond_dissipation += e.dissipation_power;
}

}  // namespace

void DemSystem::implicit_forces(double t, const State& s, Forces& out) const {
  const std::size_t n = body_count();
  out.reset(n);
  // Bonds are evaluated in parallel and summed serially in bond order: the same sums, bit for
  // bit, at every thread count.
  thread_local std::vector<BondEvaluation> evaluated;
  evaluated.resize(bonds_.size());
  BondEvaluation* results = evaluated.data();  // the caller's buffer, not each thread's own
  const auto bonds = static_cast<std::ptrdiff_t>(bonds_.size());
#pragma omp parallel for schedule(static) if (bonds > 512)
  for (std::ptrdiff_t k = 0; k < bonds; ++k) {
    const BondLink& link = bonds_[k];
    results[k] = link.law.evaluate(end_pose(s, link.body_a, link.fixed_a),
                                   end_pose(s, link.body_b, link.fixed_b));
  }
  ForcePowers powers;
  for (std::size_t k = 0; k < bonds_.size(); ++k) {
    const BondLink& link = bonds_[k];
    add_bond_result(link, evaluated[k], out, powers);
  }
  powers.dissipation = powers.bond_dissipation;
  for (std::size_t i = 0; i < n; ++i) add_body_terms(t, s, i, out, powers);
  out.dissipation_power = powers.dissipation;
  out.bond_dissipation_power = powers.bond_dissipation;
  out.external_power = powers.external;
}

void DemSystem::bonds_of_range(std::size_t first, std::size_t last, std::vector<int>& bonds) const {
  bonds.clear();
  for (std::size_t i = first; i < last && i < bonds_of_body_.size(); ++i)
    for (const int k : bonds_of_body_[i])
      if (static_cast<std::size_t>(bond_owner_[static_cast<std::size_t>(k)]) == i)
        bonds.push_back(k);  // once per bond: at its owner
  std::sort(bonds.begin(), bonds.end());
}

std::optional<std::pair<int, int>> DemSystem::bond_interval(std::size_t first,
                                                            std::size_t last) const {
  if (!owners_in_order_) return std::nullopt;
  const auto at = [&](std::size_t body) {
    return static_cast<int>(
        std::lower_bound(bond_owner_.begin(), bond_owner_.end(), static_cast<int>(body)) -
        bond_owner_.begin());
  };
  return std::pair{at(first), at(last)};
}

bool DemSystem::implicit_forces_of(double t, const State& s, std::size_t first, std::size_t last,
                                   Forces& out, ForcePowers& powers) const {
  // The range's bonds in bond order, so that each body sums them as implicit_forces() does.
  for (std::size_t i = first; i < last; ++i) out.force[i].setZero(), out.torque[i].setZero();
  powers = {};
  const auto add = [&](std::size_t k) {
    const BondLink& link = bonds_[k];
    add_bond_result(link,
                    link.law.evaluate(end_pose(s, link.body_a, link.fixed_a),
                                      end_pose(s, link.body_b, link.fixed_b)),
                    out, powers);
  };
  if (const auto interval = bond_interval(first, last)) {
    for (int k = interval->first; k < interval->second; ++k) add(static_cast<std::size_t>(k));
  } else {
    thread_local std::vector<int> bonds;
    bonds_of_range(first, last, bonds);
    for (const int k : bonds) add(static_cast<std::size_t>(k));
  }
  powers.dissipation = powers.bond_dissipation;
  for (std::size_t i = first; i < last; ++i) add_body_terms(t, s, i, out, powers);
  return true;
}

void DemSystem::add_bond_linearisation(const State& s, const BondLink& link,
                                       std::vector<LinearisationBlock>& out) const {
  const BondLinearisation l = link.law.linearise(end_pose(s, link.body_a, link.fixed_a),
                                                 end_pose(s, link.body_b, link.fixed_b));
  const int ends[2] = {link.body_a, link.body_b};
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 2; ++c)
      if (ends[r] != BondLink::fixed && ends[c] != BondLink::fixed)
        out.push_back({static_cast<std::size_t>(ends[r]), static_cast<std::size_t>(ends[c]),
                       l.stiffness.block<6, 6>(6 * r, 6 * c), l.damping.block<6, 6>(6 * r, 6 * c)});
}

void DemSystem::add_damping_linearisation(const State& s, std::size_t i,
                                          std::vector<LinearisationBlock>& out) const {
  // Background damping F = -c m v, T = -c I_w w with I_w = R I R^T: dI_w = [dtheta]x I_w -
  // I_w [dtheta]x, so -dT/dtheta = c (I_w [w]x - [I_w w]x). Gravity is constant.
  const Mat3 iw = world_inertia(s.q[i], inertia_[i].moments);
  LinearisationBlock b{i, i, Mat6::Zero(), Mat6::Zero()};
  b.damping.topLeftCorner<3, 3>() = global_damping_ * inertia_[i].mass * Mat3::Identity();
  b.damping.bottomRightCorner<3, 3>() = global_damping_ * iw;
  b.stiffness.bottomRightCorner<3, 3>() = global_damping_ * (iw * skew(s.w[i]) - skew(iw * s.w[i]));
  out.push_back(b);
}

void DemSystem::add_load_linearisation(double t, const State& s, const DeadLoad& load,
                                       std::vector<LinearisationBlock>& out) const {
  // T = (R r) x f + M: d(R r) = -[R r]x dtheta, so -dT/dtheta = -[f]x [R r]x.
  const auto i = static_cast<std::size_t>(load.body);
  const Vec3 lever = s.q[i].normalized() * load.anchor;
  LinearisationBlock b{i, i, Mat6::Zero(), Mat6::Zero()};
  b.stiffness.bottomRightCorner<3, 3>() = -skew(load.factor(t) * load.force) * skew(lever);
  out.push_back(b);
}

bool DemSystem::implicit_linearisation(double t, const State& s,
                                       std::vector<LinearisationBlock>& out) const {
  out.clear();
  for (const BondLink& link : bonds_) add_bond_linearisation(s, link, out);
  if (global_damping_ > 0.0)
    for (std::size_t i = 0; i < body_count(); ++i) add_damping_linearisation(s, i, out);
  for (const DeadLoad& load : loads_) add_load_linearisation(t, s, load, out);
  return true;
}

bool DemSystem::implicit_linearisation_of(double t, const State& s, std::size_t first,
                                          std::size_t last,
                                          std::vector<LinearisationBlock>& out) const {
  out.clear();
  thread_local std::vector<int> bonds;
  bonds_of_range(first, last, bonds);
  for (const int k : bonds) add_bond_linearisation(s, bonds_[static_cast<std::size_t>(k)], out);
  if (global_damping_ > 0.0)
    for (std::size_t i = first; i < last; ++i) add_damping_linearisation(s, i, out);
  for (const DeadLoad& load : loads_)
    if (static_cast<std::size_t>(load.body) >= first && static_cast<std::size_t>(load.body) < last)
      add_load_linearisation(t, s, load, out);
  return true;
}

void DemSystem::explicit_forces(double t, const State& s, Forces& out) const {
  if (explicit_) explicit_->add_forces(t, s, out);
}

void DemSystem::commit_explicit_step(double t, double dt, const State& s) {
  if (explicit_) explicit_->commit_step(t, dt, s);
}

double DemSystem::explicit_step_limit(const State& s) const {
  return explicit_ ? explicit_->step_limit(s) : CriticalSteps::none;
}

std::vector<std::pair<std::size_t, std::size_t>> DemSystem::implicit_coupling() const {
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  for (const BondLink& link : bonds_) {
    if (link.body_a == BondLink::fixed || link.body_b == BondLink::fixed) continue;
    const auto a = static_cast<std::size_t>(link.body_a), b = static_cast<std::size_t>(link.body_b);
    pairs.emplace_back(std::min(a, b), std::max(a, b));
  }
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  return pairs;
}

PotentialEnergies DemSystem::potential_energies(double /*t*/, const State& s) const {
  PotentialEnergies e;
  for (const BondLink& link : bonds_)
    e.bond += link.law.energy(end_pose(s, link.body_a, link.fixed_a),
                              end_pose(s, link.body_b, link.fixed_b));
  if (explicit_) e.contact = explicit_->elastic_energy(s);
  return e;
}

namespace {

using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat36 = Eigen::Matrix<double, 3, 6>;

/// Diagonals, in the bond frame (z along the bond axis), of the bond's translational and
/// rotational coefficient matrices: (k_s, k_s, k_n) and (k_bend, k_bend, k_twist) for the
/// stiffness, the same with c for the damping, or a part of them for one mode.
struct BondDiagonals {
  Vec3 translation = Vec3::Zero();
  Vec3 rotation = Vec3::Zero();
};

/// Gershgorin bound on lambda_max(M^-1 X) for the linearised bond operator X (stiffness or
/// damping) at the rest configuration, in body-frame coordinates (x, phi) per body with
/// M = diag(m, m, m, I_1, I_2, I_3). Per bond, with lever p = C^T r and bond frame C of each end,
/// the joint gap is d = sum_e s_e C_e^T (dx_e - p_e x phi_e) and the relative rotation
/// theta = sum_e s_e C_e^T phi_e (s_a = -1, s_b = +1), so X = sum over bonds of
/// D^T diag(translation) D + T^T diag(rotation) T. The bound is the largest absolute row sum of
/// the symmetric M^-1/2 X M^-1/2 (similar to M^-1 X), with its exact diagonal blocks per body
/// and the off-diagonal blocks per bond. Fixed ends and fixed bodies drop out (a principal
/// submatrix, whose eigenvalues the bound still covers); other motion constraints are ignored
/// (projecting can only lower lambda_max).
template <class Diagonals>
double gershgorin_bound(const std::vector<BondLink>& bonds, const std::vector<BodyInertia>& inertia,
                        Diagonals&& diagonals) {
  const std::size_t n = inertia.size();
  std::vector<Mat6> block(n, Mat6::Zero());
  std::vector<Vec6> off(n, Vec6::Zero());
  std::vector<char> touched(n, 0);
  for (const BondLink& link : bonds) {
    const BondDiagonals dg = diagonals(link);
    if (dg.translation.isZero(0.0) && dg.rotation.isZero(0.0)) continue;
    const int ends[2] = {link.body_a, link.body_b};
    const BondEndGeometry* geometry[2] = {&link.law.end_a(), &link.law.end_b()};
    Mat36 d[2], t[2];
    bool free[2] = {false, false};
    for (int e = 0; e < 2; ++e) {
      const int b = ends[e];
      if (b == BondLink::fixed || inertia[b].motion == Motion::fixed) continue;
      free[e] = true;
      const Mat3 ct = geometry[e]->frame.toRotationMatrix().transpose();
      const Vec3 p = ct * geometry[e]->anchor;
      const double sign = e == 0 ? -1.0 : 1.0;
      d[e] << sign * ct, -sign * skew(p) * ct;
      t[e] << Mat3::Zero(), sign * ct;
      Vec6 scale;
      scale << Vec3::Constant(1.0 / std::sqrt(inertia[b].mass)),
          inertia[b].moments.cwiseSqrt().cwiseInverse();
      d[e] = d[e] * scale.asDiagonal();
      t[e] = t[e] * scale.asDiagonal();
    }
    auto product = [&](int e, int f) -> Mat6 {
      return d[e].transpose() * dg.translation.asDiagonal() * d[f] +
             t[e].transpose() * dg.rotation.asDiagonal() * t[f];
    };
    for (int e = 0; e < 2; ++e)
      if (free[e]) {
        block[ends[e]] += product(e, e);
        touched[ends[e]] = 1;
      }
    if (free[0] && free[1]) {
      const Mat6 ab = product(0, 1).cwiseAbs();
      off[ends[0]] += ab.rowwise().sum();
      off[ends[1]] += ab.colwise().sum().transpose();
    }
  }
  double bound = 0.0;
  for (std::size_t i = 0; i < n; ++i)
    if (touched[i])
      bound = std::max(bound, (block[i].cwiseAbs().rowwise().sum() + off[i]).maxCoeff());
  return bound;
}

/// Largest stable step of velocity Verlet with damping forces evaluated at the predicted
/// velocity v_n + h a_n, for x'' = -w^2 x - g x': h = 2 / (g + sqrt(g^2 + w^2)), i.e.
/// 2 (sqrt(1 + 4 zeta^2) - 2 zeta) / w with g = 2 zeta w. It decreases in both w and g.
double damped_verlet_step(double w2, double g) {
  if (!(w2 > 0.0)) return CriticalSteps::none;
  return 2.0 / (g + std::sqrt(g * g + w2));
}

}  // namespace

// Steps of velocity Verlet as implemented (damping at the predicted velocity), from bounds
// w^2 >= lambda_max(M^-1 K) and g >= lambda_max(M^-1 C) + c_global of the linearised bond
// system at rest. For the bonds add_fiber builds, C = tau K per fiber (Kelvin-Voigt), and the
// background damping is c_global M, so K and C share their modes: mode j has g_j = tau w_j^2 +
// c_global, and since the step limit decreases in w and g, h(w, g) from the bounds is stable for
// every mode. (For bonds built with other damping the modes need not decouple; the bound is then
// the natural estimate, not a proof.) Geometric stiffness of loaded, deformed bonds is not
// included.
CriticalSteps DemSystem::critical_steps() const {
  auto stiffness = [](Vec3 translation, Vec3 rotation) {
    return [=](const BondLink& link) {
      const BondStiffness& k = link.law.stiffness();
      return BondDiagonals{translation.cwiseProduct(Vec3(k.shear, k.shear, k.normal)),
                           rotation.cwiseProduct(Vec3(k.bending, k.bending, k.twist))};
    };
  };
  auto damping = [](Vec3 translation, Vec3 rotation) {
    return [=](const BondLink& link) {
      const BondDampingCoefficients& c = link.law.damping();
      return BondDiagonals{translation.cwiseProduct(Vec3(c.shear, c.shear, c.normal)),
                           rotation.cwiseProduct(Vec3(c.bending, c.bending, c.twist))};
    };
  };
  auto step = [&](Vec3 translation, Vec3 rotation) {
    const double w2 = gershgorin_bound(bonds_, inertia_, stiffness(translation, rotation));
    const double g = gershgorin_bound(bonds_, inertia_, damping(translation, rotation));
    return damped_verlet_step(w2, g + global_damping_);
  };
  const Vec3 zero = Vec3::Zero(), all = Vec3::Ones();
  CriticalSteps cs;
  cs.bond_axial = step(Vec3(0, 0, 1), zero);
  cs.bond_shear = step(Vec3(1, 1, 0), zero);
  cs.bond_bending = step(zero, Vec3(1, 1, 0));
  cs.bond_twist = step(zero, Vec3(0, 0, 1));
  cs.bond = step(all, all);
  return cs;
}

double DemSystem::length_scale() const {
  double l = std::numeric_limits<double>::infinity();
  for (const FiberRecord& f : fibers_) l = std::min(l, f.element_length);
  return std::isfinite(l) ? l : 1.0;
}

double DemSystem::rate_scale() const {
  // The highest bond frequency (undamped), from the same bound as the coupled critical step.
  const double w2 = gershgorin_bound(bonds_, inertia_, [](const BondLink& link) {
    const BondStiffness& k = link.law.stiffness();
    return BondDiagonals{Vec3(k.shear, k.shear, k.normal), Vec3(k.bending, k.bending, k.twist)};
  });
  return w2 > 0.0 ? std::sqrt(w2) : 1.0;
}

}  // namespace fiberdem
