#include "app/state_json.hpp"

#include <cmath>

namespace fiberdem {

using nlohmann::json;

json vec_json(const Vec3& a) {
  return json::array({a.x(), a.y(), a.z()});
}

json body_state_json(const State& s, std::size_t i) {
  return {s.x[i].x(), s.x[i].y(), s.x[i].z(), s.q[i].w(), s.q[i].x(), s.q[i].y(), s.q[i].z(),
          s.v[i].x(), s.v[i].y(), s.v[i].z(), s.w[i].x(), s.w[i].y(), s.w[i].z()};
}

void read_body_state(const JsonReader& r, const json& j, const std::string& where, State& s,
                     std::size_t i, double unit_tolerance) {
  const auto v = r.numbers(j, 13, where);
  s.x[i] = Vec3(v[0], v[1], v[2]);
  s.q[i] = Quat(v[3], v[4], v[5], v[6]);
  s.v[i] = Vec3(v[7], v[8], v[9]);
  s.w[i] = Vec3(v[10], v[11], v[12]);
  if (!(std::abs(s.q[i].norm() - 1.0) <= unit_tolerance))
    r.fail(where, "quaternion is not a unit quaternion");
}

json state_json(const State& s) {
  json a = json::array();
  for (std::size_t i = 0; i < s.size(); ++i) a.push_back(body_state_json(s, i));
  return a;
}

State read_state(const JsonReader& r, const json& j, const std::string& where, std::size_t bodies,
                 double unit_tolerance) {
  if (!j.is_array() || j.size() != bodies)
    r.fail(where, fmt::format("expected an array of {} body states", bodies));
  State s(bodies);
  for (std::size_t i = 0; i < bodies; ++i)
    read_body_state(r, j[i], fmt::format("{}[{}]", where, i), s, i, unit_tolerance);
  return s;
}

json contacts_json(const std::vector<SavedContact>& contacts) {
  json a = json::array();
  for (const SavedContact& c : contacts)
    a.push_back({{"a", c.body_a},
                 {"b", c.body_b},
                 {"slot", c.slot},
                 {"xi", vec_json(c.tangential_displacement)},
                 {"sliding", c.sliding},
                 {"v_rel", vec_json(c.v_rel)},
                 {"spin", c.spin},
                 {"t", c.t}});
  return a;
}

std::vector<SavedContact> read_contacts(const JsonReader& r, const json& j,
                                        const std::string& where, int bodies, int walls) {
  if (!j.is_array()) r.fail(where, "expected an array");
  std::vector<SavedContact> out;
  out.reserve(j.size());
  for (std::size_t i = 0; i < j.size(); ++i) {
    const std::string at = fmt::format("{}[{}]", where, i);
    const json& c = j[i];
    SavedContact s;
    s.body_a = r.integer(c, "a", at);
    s.body_b = r.integer(c, "b", at);
    if (s.body_a < 0 || s.body_a >= bodies || s.body_b >= bodies || s.body_b < -walls)
      r.fail(at, fmt::format("body out of range (a = {}, b = {}, {} bodies, {} walls)", s.body_a,
                             s.body_b, bodies, walls));
    s.slot = r.integer(c, "slot", at);
    s.tangential_displacement = r.vector(c, "xi", at);
    s.sliding = r.boolean(c, "sliding", at);
    s.v_rel = r.vector(c, "v_rel", at);
    s.spin = r.number(c, "spin", at);
    s.t = r.number(c, "t", at);
    out.push_back(s);
  }
  return out;
}

json forces_json(const Forces& f) {
  json force = json::array(), torque = json::array();
  for (const Vec3& v : f.force) force.push_back(vec_json(v));
  for (const Vec3& v : f.torque) torque.push_back(vec_json(v));
  return {{"force", force},
          {"torque", torque},
          {"dissipation_power", f.dissipation_power},
          {"bond_dissipation_power", f.bond_dissipation_power},
          {"external_power", f.external_power}};
}

Forces read_forces(const JsonReader& r, const json& j, const std::string& where,
                   std::size_t bodies) {
  Forces f;
  f.reset(bodies);
  for (const char* key : {"force", "torque"}) {
    const json& a = r.array(j, key, where);
    const std::string at = JsonReader::join(where, key);
    if (a.size() != bodies) r.fail(at, fmt::format("expected {} vectors", bodies));
    std::vector<Vec3>& out = key[0] == 'f' ? f.force : f.torque;
    for (std::size_t i = 0; i < bodies; ++i) {
      const auto v = r.numbers(a[i], 3, fmt::format("{}[{}]", at, i));
      out[i] = Vec3(v[0], v[1], v[2]);
    }
  }
  f.dissipation_power = r.number(j, "dissipation_power", where);
  f.bond_dissipation_power = r.number(j, "bond_dissipation_power", where);
  f.external_power = r.number(j, "external_power", where);
  return f;
}

}  // namespace fiberdem
