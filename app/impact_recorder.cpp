#include "app/impact_recorder.hpp"

#include "app/json_files.hpp"

#include "app/json_reader.hpp"
#include "app/state_json.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>

#include "app/packing_file.hpp"

namespace fiberdem {

ImpactRecorder::ImpactRecorder(const BuiltModel& model, double floor_z, int layers)
    : model_(model), floor_z_(floor_z), layers_(layers) {
  const DemSystem& sys = *model.system;
  if (!model.contacts || model.sphere_bodies.size() != 1)
    throw std::logic_error("ImpactRecorder: needs a bed model with a ball");
  fiber_of_body_.assign(sys.body_count(), -1);
  for (std::size_t f = 0; f < sys.fibers().size(); ++f) {
    const FiberRecord& rec = sys.fibers()[f];
    for (int e = 0; e < rec.elements; ++e)
      fiber_of_body_[static_cast<std::size_t>(rec.first_body + e)] = static_cast<int>(f);
  }
  ball_ = model.sphere_bodies.front();
  for (const auto& [name, body] : model.plate_bodies)
    if (name == "source") plate_ = body;
  if (plate_ < 0) throw std::logic_error("ImpactRecorder: no source plate");
  height_ = sys.initial_state().x[static_cast<std::size_t>(plate_)].z() - floor_z_;
}

std::vector<std::string> ImpactRecorder::columns() const {
  return {"plane.source.force", "plane.receiver.force", "ball.force", "plate.source.z"};
}

int ImpactRecorder::layer_of(double z) const {
  const auto k = static_cast<int>(std::floor((z - floor_z_) / height_ * layers_));
  return std::clamp(k, 0, layers_ - 1);
}

std::vector<double> ImpactRecorder::sample(const State& s, double t) {
  const DemSystem& sys = *model_.system;
  const int n = static_cast<int>(sys.fibers().size());
  const int source_node = n, receiver_node = n + 1;
  Row row{t, std::vector<double>(static_cast<std::size_t>(layers_), 0.0),
          std::vector<double>(static_cast<std::size_t>(layers_), 0.0),
          std::vector<double>(static_cast<std::size_t>(layers_), 0.0)};
  double source = 0.0, receiver = 0.0, ball = 0.0, total_force = 0.0;
  std::map<std::pair<int, int>, double> pairs;
  for (const ContactForceSample& c : model_.contacts->contact_forces(t, s)) {
    const int fa = fiber_of_body_[static_cast<std::size_t>(c.body_a)];
    const int fb = c.body_b >= 0 ? fiber_of_body_[static_cast<std::size_t>(c.body_b)] : -1;
    const bool a_plate = c.body_a == plate_, b_plate = c.body_b == plate_;
    const bool a_ball = c.body_a == ball_, b_ball = c.body_b == ball_;
    if (fa >= 0 && fb >= 0) {
      row.force[static_cast<std::size_t>(layer_of(c.point.z()))] += c.normal_force;
      total_force += c.normal_force;
      if (fa != fb) pairs[std::minmax(fa, fb)] += c.normal_force;
    } else if ((fa >= 0 && b_plate) || (fb >= 0 && a_plate)) {
      source += c.normal_force;
      pairs[{std::max(fa, fb), source_node}] += c.normal_force;
    } else if (fa >= 0 && c.body_b == -1 - floor_wall) {
      receiver += c.normal_force;
      pairs[{fa, receiver_node}] += c.normal_force;
    } else if ((a_ball && b_plate) || (b_ball && a_plate)) {
      ball += c.normal_force;
    }
  }
  double total_kinetic = 0.0;
  const std::vector<BodyInertia>& inertia = sys.inertia();
  for (std::size_t b = 0; b < s.size(); ++b) {
    if (fiber_of_body_[b] < 0) continue;
    const Vec3 iw = world_inertia(s.q[b], inertia[b].moments) * s.w[b];
    const double k = 0.5 * inertia[b].mass * s.v[b].squaredNorm() + 0.5 * s.w[b].dot(iw);
    row.kinetic[static_cast<std::size_t>(layer_of(s.x[b].z()))] += k;
    total_kinetic += k;
  }
  double total_bond = 0.0;
  for (const DemSystem::BondSample& b : sys.bond_samples(s)) {
    row.potential[static_cast<std::size_t>(layer_of(b.position.z()))] += b.energy;
    total_bond += b.energy;
  }
  auto mismatch = [&](const std::vector<double>& v, double total) {
    double sum = 0.0;
    for (double x : v) sum += x;
    return std::abs(sum - total) / std::max(std::abs(total), 1e-300);
  };
  mismatch_ = std::max({mismatch_, mismatch(row.force, total_force),
                        mismatch(row.kinetic, total_kinetic), mismatch(row.potential, total_bond)});
  rows_.push_back(std::move(row));

  auto network = [&] {
    NetworkSnapshot net;
    net.t = t;
    net.network.node_count = n;
    for (const auto& [key, f] : pairs) net.network.contacts.push_back({key.first, key.second, f});
    net.state = s;
    return net;
  };
  if (first_) {
    first_ = false;
    source0_ = source;
    pre_impact_ = network();
  }
  if (source - source0_ > source_peak_) {
    source_peak_ = source - source0_;
    at_peak_ = network();
  }
  return {source, receiver, ball, s.x[static_cast<std::size_t>(plate_)].z()};
}

namespace {

nlohmann::json network_json(const NetworkSnapshot& n) {
  nlohmann::json contacts = nlohmann::json::array();
  for (const ForceContact& c : n.network.contacts) contacts.push_back({c.a, c.b, c.force});
  return {{"t", n.t},
          {"nodes", n.network.node_count},
          {"contacts", contacts},
          {"state", state_json(n.state)}};
}

NetworkSnapshot read_network(const JsonReader& r, const nlohmann::json& j, const std::string& where,
                             std::size_t bodies) {
  NetworkSnapshot n;
  n.t = r.number(j, "t", where);
  n.network.node_count = r.integer(j, "nodes", where);
  const nlohmann::json& contacts = r.array(j, "contacts", where);
  for (std::size_t i = 0; i < contacts.size(); ++i) {
    const auto v = r.numbers(contacts[i], 3, fmt::format("{}.contacts[{}]", where, i));
    n.network.contacts.push_back({static_cast<int>(v[0]), static_cast<int>(v[1]), v[2]});
  }
  n.state = read_state(r, r.at(j, "state", where), where + ".state", bodies, 0.05);
  return n;
}

}  // namespace

nlohmann::json ImpactRecorder::save() const {
  nlohmann::json rows = nlohmann::json::array();
  for (const Row& row : rows_)
    rows.push_back({{"t", row.t}, {"F", row.force}, {"K", row.kinetic}, {"U", row.potential}});
  return {{"rows", rows},
          {"source0", source0_},
          {"source_peak", source_peak_},
          {"first", first_},
          {"mismatch", mismatch_},
          {"pre_impact", first_ ? nlohmann::json() : network_json(pre_impact_)},
          {"at_peak", first_ ? nlohmann::json() : network_json(at_peak_)}};
}

void ImpactRecorder::restore(const nlohmann::json& saved, const std::string& file) {
  const JsonReader r(file);
  const std::string where = "recorders.impact";
  const std::size_t bodies = model_.system->body_count();
  std::vector<Row> rows;
  const nlohmann::json& saved_rows = r.array(saved, "rows", where);
  for (std::size_t i = 0; i < saved_rows.size(); ++i) {
    const std::string at = fmt::format("{}.rows[{}]", where, i);
    Row row;
    row.t = r.number(saved_rows[i], "t", at);
    const auto layer_values = [&](const char* key) {
      return r.numbers(r.at(saved_rows[i], key, at), static_cast<std::size_t>(layers_),
                       JsonReader::join(at, key));
    };
    row.force = layer_values("F");
    row.kinetic = layer_values("K");
    row.potential = layer_values("U");
    rows.push_back(std::move(row));
  }
  first_ = r.boolean(saved, "first", where);
  if (!first_) {
    pre_impact_ = read_network(r, r.at(saved, "pre_impact", where), where + ".pre_impact", bodies);
    at_peak_ = read_network(r, r.at(saved, "at_peak", where), where + ".at_peak", bodies);
  }
  source0_ = r.number(saved, "source0", where);
  source_peak_ = r.number(saved, "source_peak", where);
  mismatch_ = r.number(saved, "mismatch", where);
  rows_ = std::move(rows);
}

void ImpactRecorder::write_layers_csv(const std::filesystem::path& file) const {
  TextFile out(file.string());
  out.print("t,layer,z_bottom,z_top,F_c,K,U,dF_c,dK,dU\n");
  if (rows_.empty()) {
    out.close();
    return;
  }
  const Row& r0 = rows_.front();
  const double dz = height_ / layers_;
  for (const Row& r : rows_)
    for (std::size_t k = 0; k < static_cast<std::size_t>(layers_); ++k)
      out.print("{:.9g},{},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g}\n", r.t, k,
                floor_z_ + k * dz, floor_z_ + (k + 1) * dz, r.force[k], r.kinetic[k],
                r.potential[k], r.force[k] - r0.force[k], r.kinetic[k] - r0.kinetic[k],
                r.potential[k] - r0.potential[k]);
  out.close();
}

}  // namespace fiberdem
