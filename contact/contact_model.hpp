#pragma once
/// All contacts of a scene, as the explicit part of the model (ExplicitForceModel).
///
/// Shapes: fiber elements (sphero-cylinders along the body z axis), spheres, and plates (a
/// plane through a body's centre with a fixed world normal: a load cell), plus static walls
/// (fixed planes and the inside of cylinders). A pair touches at up to three points, each with
/// its own history (contact_geometry.hpp says where and why).
///
/// Self-contact: elements of one fiber never touch when they overlap, or come within the skin,
/// in the rest shape (fibers are straight at rest): elements i and j with
/// |i - j| <= max(1, ceil((2 r + skin) / l)), l the element length. Neighbours are always
/// excluded; an element shorter than the diameter excludes more (an aspect-ratio-3 fiber of 10
/// elements would otherwise push itself apart at rest).
///
/// Effective mass: the damping of a pair uses the pair's translational reduced mass
/// m_a m_b / (m_a + m_b) (a wall or fixed body: the other's mass; a plate: its own mass),
/// constant over the contact and shared among its points by their shares, as in LAMMPS
/// granular, YADE, Tsuji et al. (1992) and Guo et al. (2013): the dissipation of a contact then
/// does not depend on where on an element it sits, nor on the bond modulus. The step limit uses
/// the contact points' own effective masses, 1/m = 1/m_body + (r x n).I^-1.(r x n) (a quarter
/// of an element's mass at its end): the conservative choice for stability.
///
/// Broad phase: a Verlet list. Candidate pairs are found with a uniform cell grid (cell = the
/// largest bounding diameter + skin, so the cost grows linearly with the number of bodies) and
/// kept until some body has moved by more than half the skin since the list was built.
///
/// History and time levels: each active contact keeps its tangential (Mindlin) spring as
/// committed at the end of the last accepted step, t_c, together with the relative velocity
/// then. A force evaluation at a trial state (t, s) advances the spring to t with the mean of
/// the committed and the current tangential velocity (trapezoidal rule), so normal and
/// tangential parts are at the same time level, the force is a smooth function of (t, s) for
/// the implicit integrators, and the update is second order. commit_step() makes that trial
/// spring the new committed one, and drops contacts that have opened.

#include <array>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "contact/contact_geometry.hpp"
#include "contact/hertz_mindlin.hpp"
#include "model/dem_system.hpp"

namespace fiberdem {

struct ContactShape {
  enum class Kind { element, sphere, plate };
  Kind kind = Kind::element;
  double radius = 0.0;          ///< element or sphere radius, m
  double half_length = 0.0;     ///< element: half the cylinder length, m
  Vec3 normal = Vec3::UnitZ();  ///< plate: unit world normal (two-sided: bodies on either side)
  int material = 0;             ///< index into the material list
  int fiber = -1;               ///< element: fiber index
  int element = -1;             ///< element: index along the fiber
  /// element: the axis midpoint sits at x + R (0, 0, centre_offset), m. Non-zero for a fiber's
  /// end elements, whose body origin is the centre of mass including the end cap.
  double centre_offset = 0.0;
};

struct ContactWall {
  enum class Kind { plane, cylinder };
  Kind kind = Kind::plane;
  Plane plane{Vec3::Zero(), Vec3::UnitZ()};             ///< normal points to where bodies are
  Cylinder cylinder{Vec3::Zero(), Vec3::UnitZ(), 1.0};  ///< contact on the inside
  int material = 0;
};

struct ContactSettings {
  double skin = 0.0;               ///< m; 0: half the smallest shape radius
  double contact_fraction = 0.02;  ///< step <= this * Hertz contact time at the normal speed
                                   ///< (closing or opening) of each touching pair
  /// step <= this * 2 / (g + sqrt(g^2 + omega^2)), the damped Verlet limit with Gershgorin
  /// bounds omega^2 and g over each body's contacts (stiffness and normal damping, contact-point
  /// masses). 0.15 of the undamped 2 / omega was needed while bond damping could make the
  /// default bond step unstable; with damped bounds for bonds and contacts, 0.5 reproduces
  /// cases/impact_demo.toml's peak forces within 0.1 % of a run at 1/5 of the step (and the
  /// old step count), where 0.15 took 3.4 times as many steps for the same answer.
  double critical_fraction = 0.5;
};

struct ContactStatistics {
  std::int64_t list_builds = 0;
  std::int64_t candidate_pairs = 0;  ///< in the current list
  std::int64_t active_contacts = 0;  ///< at the last commit
  std::int64_t pair_tests = 0;       ///< narrow-phase tests at commits, cumulative
};

class ContactModel final : public ExplicitForceModel {
 public:
  /// shapes[i] belongs to body i; inertia[i] its mass, moments and motion constraint.
  ContactModel(std::vector<ContactShape> shapes, std::vector<BodyInertia> inertia,
               std::vector<ContactWall> walls, const std::vector<ContactMaterial>& materials,
               const ContactSettings& settings, const State& initial);
  /// Same with point masses at the body centres (infinite: fixed); rotation is then ignored in
  /// the step limit.
  ContactModel(std::vector<ContactShape> shapes, const std::vector<double>& masses,
               std::vector<ContactWall> walls, const std::vector<ContactMaterial>& materials,
               const ContactSettings& settings, const State& initial);

  void add_forces(double t, const State& s, Forces& out) const override;
  void commit_step(double t, double dt, const State& s) override;
  double step_limit(const State& s) const override;
  double elastic_energy(const State& s) const override;

  /// Normal force (N, >= 0 when pressed) that all contacts apply to each plate body and wall,
  /// at state (t, s): plate bodies first in body order, then walls in their order.
  std::vector<double> target_normal_forces(double t, const State& s) const;
  const ContactStatistics& statistics() const { return stats_; }

 private:
  /// What a touching point keeps from one accepted step to the next.
  struct Record {
    int slot = 0;
    ContactHistory committed;
    Vec3 v_rel = Vec3::Zero();
    double spin = 0.0;  ///< mean angular velocity of the two bodies along the normal, rad/s
    double t = 0.0;
  };
  struct Pair {
    int a, b;  ///< body index, or -1 - wall index for a wall (always a)
  };
  /// One touching point of a pair.
  struct Evaluated {
    ContactGeometry g;
    ContactPairProperties p;  ///< the pair's law scaled by the point's share
    Vec3 v_rel;
    double spin;             ///< see Record
    ContactHistory history;  ///< advanced to the evaluation time
    int slot;
  };
  struct EvaluatedPair {
    std::array<Evaluated, max_contact_points> point;
    int count = 0;
  };

  static std::uint64_t key(const Pair& p, int slot);
  /// The touching points of pair pairs_[k] at (t, s); false when there are none.
  bool evaluate(std::size_t k, double t, const State& s, EvaluatedPair& e) const;
  /// Step limit of the touching points (Gershgorin terms and Hertz resolution) and of the
  /// approach of pair k; see step_limit().
  struct GershgorinTerm {
    int body;
    double stiffness;  ///< k_eff (1/m_a + 1/m_b), 1/s^2
    double damping;    ///< c_n (1/m_a + 1/m_b), 1/s
  };
  double pair_step_limit(std::size_t k, const State& s, const EvaluatedPair* touching,
                         std::vector<GershgorinTerm>& terms) const;
  /// Combines the skin limit, the pair limits and the Gershgorin terms (in order) into a step.
  double combine_step_limit(const State& s, double pair_limit,
                            const std::vector<std::vector<GershgorinTerm>*>& terms) const;
  void build_list(const State& s);
  bool needs_rebuild(const State& s) const;
  Vec3 point_velocity(const State& s, int body, const Vec3& point) const;
  double point_mass(const State& s, int body, const Vec3& point, const Vec3& normal) const;

  std::vector<ContactShape> shapes_;
  std::vector<BodyInertia> inertia_;
  std::vector<double> mass_;    ///< translational mass per body, m (fixed: infinite)
  std::vector<int> exclusion_;  ///< per element body: same-fiber exclusion span (see above)
  std::vector<ContactWall> walls_;
  std::vector<std::vector<MaterialPair>> material_pairs_;
  ContactSettings settings_;
  std::vector<Pair> pairs_;
  /// The touching points at the last commit, by pair in pair order: pair k's are
  /// records_[first_record_[k] ...] (record_count_[k] of them; first -1: none).
  std::vector<Record> records_;
  std::vector<int> first_record_;
  std::vector<std::uint8_t> record_count_;
  const Record* find_record(std::size_t k, int slot) const;
  /// step_limit() of the last committed state, computed by commit_step() in the same pass
  State limit_state_;
  double limit_ = 0.0;
  bool limit_valid_ = false;
  std::vector<Vec3> built_x_;
  std::vector<Quat> built_q_;
  ContactStatistics stats_;
};

}  // namespace fiberdem
