#include "app/packing_file.hpp"

#include <fmt/format.h>
#include <fstream>
#include <stdexcept>

#include "app/json_files.hpp"
#include "app/json_reader.hpp"
#include "app/state_json.hpp"

namespace fiberdem {

using nlohmann::json;

namespace {

constexpr const char* kFormat = "fiberdem-packing";
constexpr int kVersion = 1;

}  // namespace

std::size_t Packing::element_count() const {
  std::size_t n = 0;
  for (const PackedFiber& f : fibers) n += f.bodies.size();
  return n;
}

json packing_document(const Packing& p) {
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
    fibers.push_back({{"start", vec_json(f.start)},
                      {"end", vec_json(f.end)},
                      {"radius", f.radius},
                      {"elements", f.bodies.size()},
                      {"bodies", bodies}});
  }
  j["fibers"] = fibers;
  j["plate"] =
      p.plate ? json{{"mass", p.plate->mass}, {"z", p.plate->z}, {"vz", p.plate->vz}} : json();
  j["contacts"] = contacts_json(p.contacts);
  j["report"] = p.report;
  return j;
}

void write_packing_file(const std::filesystem::path& file, const Packing& p) {
  write_file_atomically(file, packing_document(p).dump(1) + "\n");
}

Packing read_packing_file(const std::filesystem::path& file) {
  const JsonReader r(file.string());
  std::ifstream in(file);
  if (!in) r.fail("open", "cannot open the packing file (make it with `fiberdem pack CASE`)");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::parse_error& e) {
    r.fail("parse", e.what());
  }
  return read_packing_document(j, file.string());
}

Packing read_packing_document(const json& j, const std::string& source) {
  const JsonReader r(source);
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
  const auto bodies = static_cast<int>(p.element_count() + (p.plate ? 1 : 0));
  p.contacts = read_contacts(r, r.at(j, "contacts", "contacts"), "contacts", bodies, 2);
  p.report = j.value("report", json::object());
  return p;
}

}  // namespace fiberdem
