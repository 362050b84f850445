#pragma once
/// Turns a validated CaseSpec into the model and the integrator settings.

#include <memory>

#include "app/case_spec.hpp"
#include "contact/contact_model.hpp"
#include "integrators/integrator.hpp"
#include "model/dem_system.hpp"

namespace fiberdem {

struct BuiltModel {
  std::unique_ptr<DemSystem> system;
  IntegratorSettings integrator;
  ContactModel* contacts = nullptr;  ///< owned by system; null without contact bodies
  std::vector<int> sphere_bodies;    ///< body index of [[spheres]] i
  std::vector<std::pair<std::string, int>> plate_bodies;  ///< (name, body) of [[planes]] with mass
  /// plane.<name>.force: index into ContactModel::target_normal_forces() per [[planes]] entry
  std::vector<std::pair<std::string, std::size_t>> plane_targets;
  /// What each static contact wall is, in the contact model's order: "plane 'floor'",
  /// "cylinder 'container'" (for messages)
  std::vector<std::string> wall_labels;
  /// timeseries.csv gets fiber<i>.tip.{x,y,z} columns (off for packed beds: too many fibers)
  bool record_fiber_tips = true;
};

BuiltModel build_model(const CaseSpec& spec);

IntegratorSettings integrator_settings(const IntegratorSpec& spec);

inline Vec3 to_vec3(const Vector3& a) {
  return Vec3(a[0], a[1], a[2]);
}

}  // namespace fiberdem
