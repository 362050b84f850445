#include "app/packing_file.hpp"

#include <fmt/format.h>
#include <fstream>
#include <stdexcept>

namespace fiberdem {

using nlohmann::json;

namespace {

constexpr const char* kFormat = "fiberdem-packing";
constexpr int kVersion = 1;

json vec(const Vec3& a) {
  return json::array({a.x(), a.y(), a.z()});
}

/// Reads entries of one packing file, naming the file and the entry in every error.
class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const std::string& where, const std::string& problem) const {
    throw std::runtime_error(fmt::format("{}: {}: {}", file_, where, problem));
  }
  const json& at(const json& j, const char* key, const std::string& where) const {
    if (!j.is_object() || !j.contains(key)) fail(where, fmt::format("missing '{}'", key));
    return j.at(key);
  }
  double number(const json& j, const std::string& where) const {
    if (!j.is_number()) fail(where, "expected a number");
    return j.get<double>();
  }
  double number(const json& j, const char* key, const std::string& where) const {
    return number(at(j, key, where), fmt::format("{}.{}", where, key));
  }
  int integer(const json& j, const char* key, const std::string& where) const {
    const json& v = at(j, key, where);
    if (!v.is_number_integer()) fail(fmt::format("{}.{}", where, key), "expected an integer");
    return v.get<int>();
  }
  std::vector<double> numbers(const json& j, std::size_t n, const std::string& where) const {
    if (!j.is_array() || j.size() != n) fail(where, fmt::format("expected {} numbers", n));
    std::vector<double> out;
    for (std::size_t i = 0; i < n; ++i) out.push_back(number(j[i], where));
    return out;
  }
  Vec3 vector(const json& j, const char* key, const std::string& where) const {
    const auto v = numbers(at(j, key, where), 3, fmt::format("{}.{}", where, key));
    return Vec3(v[0], v[1], v[2]);
  }

 private:
  std::string file_;
};

}  // namespace

std::size_t Packing::element_count() const {
  std::size_t n = 0;
  for (const PackedFiber& f : fibers) n += f.bodies.size();
  return n;
}

void write_packing_file(const std::filesystem::path& file, const Packing& p) {
  json j;
  j["format"] = kFormat;
  j["version"] = kVersion;
  j["inputs"] = p.inputs;
  j["time"] = p.time;
  j["container"] = {{"radius", p.container_radius}, {"floor_z", p.floor_z}};
  json fibers = json::array();
  for (const PackedFiber& f : p.fibers) {
    json bodies = json::array();
    for (const BodyState& b : f.bodies)
      bodies.push_back({b.x.x(), b.x.y(), b.x.z(), b.q.w(), b.q.x(), b.q.y(), b.q.z(), b.v.x(),
                        b.v.y(), b.v.z(), b.w.x(), b.w.y(), b.w.z()});
    fibers.push_back({{"start", vec(f.start)},
                      {"end", vec(f.end)},
                      {"radius", f.radius},
                      {"elements", f.bodies.size()},
                      {"bodies", bodies}});
  }
  j["fibers"] = fibers;
  j["plate"] =
      p.plate ? json{{"mass", p.plate->mass}, {"z", p.plate->z}, {"vz", p.plate->vz}} : json();
  json contacts = json::array();
  for (const SavedContact& c : p.contacts)
    contacts.push_back({{"a", c.body_a},
                        {"b", c.body_b},
                        {"slot", c.slot},
                        {"xi", vec(c.tangential_displacement)},
                        {"sliding", c.sliding},
                        {"v_rel", vec(c.v_rel)},
                        {"spin", c.spin},
                        {"t", c.t}});
  j["contacts"] = contacts;
  j["report"] = p.report;
  std::ofstream out(file);
  out << j.dump(1) << '\n';
  if (!out)
    throw std::runtime_error(fmt::format("{}: cannot write the packing file", file.string()));
}

Packing read_packing_file(const std::filesystem::path& file) {
  const Reader r(file.string());
  std::ifstream in(file);
  if (!in) r.fail("open", "cannot open the packing file (make it with `fiberdem pack CASE`)");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::parse_error& e) {
    r.fail("parse", e.what());
  }
  if (!j.is_object() || j.value("format", std::string()) != kFormat)
    r.fail("format", fmt::format("not a packing file (expected \"format\": \"{}\")", kFormat));
  if (r.integer(j, "version", "version") != kVersion)
    r.fail("version", fmt::format("unsupported version (this fiberdem reads {})", kVersion));

  Packing p;
  p.inputs = r.at(j, "inputs", "inputs");
  p.time = r.number(j, "time", "");
  const json& container = r.at(j, "container", "container");
  p.container_radius = r.number(container, "radius", "container");
  p.floor_z = r.number(container, "floor_z", "container");
  const json& fibers = r.at(j, "fibers", "fibers");
  if (!fibers.is_array() || fibers.empty()) r.fail("fibers", "expected a non-empty array");
  for (std::size_t i = 0; i < fibers.size(); ++i) {
    const std::string where = fmt::format("fibers[{}]", i);
    PackedFiber f;
    f.start = r.vector(fibers[i], "start", where);
    f.end = r.vector(fibers[i], "end", where);
    f.radius = r.number(fibers[i], "radius", where);
    if (!(f.radius > 0.0)) r.fail(where + ".radius", "must be > 0");
    const int elements = r.integer(fibers[i], "elements", where);
    const json& bodies = r.at(fibers[i], "bodies", where);
    if (elements < 1 || !bodies.is_array() || bodies.size() != static_cast<std::size_t>(elements))
      r.fail(where + ".bodies", fmt::format("expected {} element states", elements));
    for (std::size_t e = 0; e < bodies.size(); ++e) {
      const auto v = r.numbers(bodies[e], 13, fmt::format("{}.bodies[{}]", where, e));
      BodyState b;
      b.x = Vec3(v[0], v[1], v[2]);
      b.q = Quat(v[3], v[4], v[5], v[6]);
      b.v = Vec3(v[7], v[8], v[9]);
      b.w = Vec3(v[10], v[11], v[12]);
      if (std::abs(b.q.norm() - 1.0) > 1e-6)
        r.fail(fmt::format("{}.bodies[{}]", where, e), "quaternion is not a unit quaternion");
      f.bodies.push_back(b);
    }
    p.fibers.push_back(std::move(f));
  }
  const json& plate = r.at(j, "plate", "plate");
  if (!plate.is_null())
    p.plate = PackedPlate{r.number(plate, "mass", "plate"), r.number(plate, "z", "plate"),
                          r.number(plate, "vz", "plate")};
  const json& contacts = r.at(j, "contacts", "contacts");
  if (!contacts.is_array()) r.fail("contacts", "expected an array");
  const auto bodies = static_cast<int>(p.element_count() + (p.plate ? 1 : 0));
  for (std::size_t i = 0; i < contacts.size(); ++i) {
    const std::string where = fmt::format("contacts[{}]", i);
    const json& c = contacts[i];
    SavedContact s;
    s.body_a = r.integer(c, "a", where);
    s.body_b = r.integer(c, "b", where);
    if (s.body_a < 0 || s.body_a >= bodies || s.body_b >= bodies || s.body_b < -2)
      r.fail(where, fmt::format("body out of range (a = {}, b = {}, {} bodies)", s.body_a, s.body_b,
                                bodies));
    s.slot = r.integer(c, "slot", where);
    s.tangential_displacement = r.vector(c, "xi", where);
    if (!r.at(c, "sliding", where).is_boolean()) r.fail(where + ".sliding", "expected a boolean");
    s.sliding = c.at("sliding").get<bool>();
    s.v_rel = r.vector(c, "v_rel", where);
    s.spin = r.number(c, "spin", where);
    s.t = r.number(c, "t", where);
    p.contacts.push_back(s);
  }
  p.report = j.value("report", json::object());
  return p;
}

}  // namespace fiberdem
