#pragma once
/// The JSON encoding of body states, contact history and carried forces, shared by packing files
/// (app/packing_file.hpp) and checkpoints (app/checkpoint.hpp). Numbers are written with
/// round-trip precision: what is read back is bit for bit what was written.
///
///   body state  [x, y, z, qw, qx, qy, qz, vx, vy, vz, wx, wy, wz] (SI units, unit quaternion
///               body -> world)
///   contact     {a, b, slot, xi, sliding, v_rel, spin, t} (ContactModel's SavedContact)
///   forces      {force: [[fx, fy, fz], ...], torque: [...], dissipation_power,
///               bond_dissipation_power, external_power}

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "app/json_reader.hpp"
#include "contact/contact_model.hpp"
#include "model/mechanical_system.hpp"
#include "model/state.hpp"

namespace fiberdem {

nlohmann::json vec_json(const Vec3& a);

nlohmann::json body_state_json(const State& s, std::size_t body);
/// Body `body` of s from a body-state entry at `where`; the quaternion's norm must be within
/// `unit_tolerance` of 1 (checkpoints of earlier versions kept their integrators' drift).
void read_body_state(const JsonReader& r, const nlohmann::json& j, const std::string& where,
                     State& s, std::size_t body, double unit_tolerance = 1e-6);

/// All bodies, as an array of body states.
nlohmann::json state_json(const State& s);
/// An array of `bodies` body states.
State read_state(const JsonReader& r, const nlohmann::json& j, const std::string& where,
                 std::size_t bodies, double unit_tolerance = 1e-6);

nlohmann::json contacts_json(const std::vector<SavedContact>& contacts);
/// Records whose bodies lie in [0, bodies) (b also a wall: -walls <= b < 0).
std::vector<SavedContact> read_contacts(const JsonReader& r, const nlohmann::json& j,
                                        const std::string& where, int bodies, int walls);

nlohmann::json forces_json(const Forces& f);
Forces read_forces(const JsonReader& r, const nlohmann::json& j, const std::string& where,
                   std::size_t bodies);

}  // namespace fiberdem
