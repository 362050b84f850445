#include "app/checkpoint.hpp"

#include <fmt/format.h>
#include <cmath>
#include <fstream>
#include <limits>

#include "app/json_files.hpp"
#include "app/json_reader.hpp"
#include "app/run_output.hpp"
#include "app/state_json.hpp"

namespace fiberdem {

using nlohmann::json;

namespace {

constexpr const char* kFormat = "fiberdem-checkpoint";
constexpr int kVersion = 1;
/// | |q| - 1 | a checkpointed state may have. Every integrator now keeps q unit to round-off;
/// checkpoints of earlier versions hold the drift their arkode and ida allowed (renormalised
/// past 10 (atol + rtol)), more than the packing files' 1e-6.
constexpr double kQuaternionDrift = 0.05;

json ledger_json(const EnergyLedger& l) {
  return {{"dissipated", l.dissipated},
          {"bond_dissipated", l.bond_dissipated},
          {"external_work", l.external_work}};
}

EnergyLedger read_ledger(const JsonReader& r, const json& j, const std::string& where) {
  return {r.number(j, "dissipated", where), r.number(j, "bond_dissipated", where),
          r.number(j, "external_work", where)};
}

/// The counters as solver_statistics_json (summary.json's "solver_statistics") writes them.
SolverStats read_stats(const JsonReader& r, const json& j) {
  const std::string w = "stats";
  SolverStats s;
  s.steps = r.integer64(j, "steps", w);
  s.failed_steps = r.integer64(j, "failed_steps", w);
  s.rhs_evaluations = r.integer64(j, "rhs_evaluations", w);
  s.jacobian_evaluations = r.integer64(j, "jacobian_evaluations", w);
  s.newton_iterations = r.integer64(j, "newton_iterations", w);
  s.newton_failures = r.integer64(j, "newton_failures", w);
  s.linear_setups = r.integer64(j, "linear_setups", w);
  s.linear_iterations = r.integer64(j, "linear_iterations", w);
  // (absent from checkpoints written before it was counted)
  s.linear_failures = j.contains("linear_failures") ? r.integer64(j, "linear_failures", w) : 0;
  s.explicit_substeps = r.integer64(j, "explicit_substeps", w);
  s.explicit_bond_steps =
      j.contains("explicit_bond_steps") ? r.integer64(j, "explicit_bond_steps", w) : 0;
  s.newton_run_iterations =
      j.contains("newton_run_iterations") ? r.integer64(j, "newton_run_iterations", w) : 0;
  s.stability_limited_steps = r.integer64(j, "stability_limited_steps", w);
  // (absent from checkpoints written before the orientation unknowns were rotation vectors)
  s.orientation_rebases =
      j.contains("orientation_rebases") ? r.integer64(j, "orientation_rebases", w) : 0;
  s.run_linearisations =
      j.contains("run_linearisations") ? r.integer64(j, "run_linearisations", w) : 0;
  s.last_step = r.number(j, "last_step", w);
  s.min_step = r.number(j, "min_step", w);
  s.max_step = r.number(j, "max_step", w);
  s.current_order = r.integer(j, "last_order", w);
  return s;
}

/// JSON has no NaN or infinity: they are written as null and read back as NaN.
json number_or_null(double x) {
  return std::isfinite(x) ? json(x) : json(nullptr);
}

}  // namespace

void write_checkpoint_file(const std::filesystem::path& file, const RunCheckpoint& c) {
  json j;
  j["format"] = kFormat;
  j["version"] = kVersion;
  j["reason"] = c.reason;
  j["inputs"] = c.inputs;
  j["time"] = c.time;
  j["next_frame"] = c.next_frame;
  j["run"] = {{"e0", c.e0},
              {"energy_scale", c.energy_scale},
              {"max_energy_imbalance", number_or_null(c.max_energy_imbalance)},
              {"max_quaternion_drift", c.max_quaternion_drift},
              {"max_overlap_ratio", number_or_null(c.max_overlap_ratio)},
              {"contact_critical_step", number_or_null(c.contact_critical_step)},
              {"wall_time", c.wall_time}};
  j["columns"] = c.columns;
  json rows = json::array();
  for (const std::vector<double>& row : c.rows) {
    json r = json::array();
    for (const double v : row) r.push_back(number_or_null(v));
    rows.push_back(std::move(r));
  }
  j["rows"] = std::move(rows);
  j["stats"] = solver_statistics_json(c.stats);
  const IntegratorSnapshot& s = c.integrator;
  json forces = json::array();
  for (const Forces& f : s.forces) forces.push_back(forces_json(f));
  j["integrator"] = {{"method", s.method},
                     {"t", s.t},
                     {"state", state_json(s.state)},
                     {"ledger", ledger_json(s.ledger)},
                     {"output_t", s.output_t},
                     {"output_state", state_json(s.output_state)},
                     {"output_ledger", ledger_json(s.output_ledger)},
                     {"forces", std::move(forces)}};
  j["contacts"] = {{"history", contacts_json(c.contacts)},
                   {"list_state", c.list_state ? state_json(*c.list_state) : json()}};
  j["recorders"] = c.recorders;
  j["packing"] = c.packing;
  write_file_atomically(file, j.dump() + "\n");
}

RunCheckpoint read_checkpoint_file(const std::filesystem::path& file) {
  const JsonReader r(file.string());
  std::ifstream in(file);
  if (!in) r.fail("open", "cannot open the checkpoint");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::parse_error& e) {
    r.fail("parse", fmt::format("not a whole JSON file ({})", e.what()));
  }
  if (!j.is_object() || j.value("format", std::string()) != kFormat)
    r.fail("format", fmt::format("not a checkpoint (expected \"format\": \"{}\")", kFormat));
  if (r.integer(j, "version", "") != kVersion)
    r.fail("version", fmt::format("unsupported version (this fiberdem reads {})", kVersion));

  RunCheckpoint c;
  const json& reason = r.at(j, "reason", "");
  if (!reason.is_string()) r.fail("reason", "expected a string");
  c.reason = reason.get<std::string>();
  c.inputs = r.at(j, "inputs", "");
  if (!c.inputs.is_object()) r.fail("inputs", "expected an object");
  c.time = r.number(j, "time", "");
  c.next_frame = r.integer(j, "next_frame", "");
  if (c.next_frame < 1) r.fail("next_frame", "must be >= 1");
  const json& run = r.at(j, "run", "");
  const auto nan_or = [&](const char* key) {
    const json& v = r.at(run, key, "run");
    return v.is_null() ? std::numeric_limits<double>::quiet_NaN()
                       : r.number(v, JsonReader::join("run", key));
  };
  c.e0 = r.number(run, "e0", "run");
  c.energy_scale = r.number(run, "energy_scale", "run");
  c.max_energy_imbalance = nan_or("max_energy_imbalance");
  c.max_quaternion_drift = r.number(run, "max_quaternion_drift", "run");
  c.max_overlap_ratio = nan_or("max_overlap_ratio");
  c.contact_critical_step = nan_or("contact_critical_step");
  if (std::isnan(c.contact_critical_step))
    c.contact_critical_step = std::numeric_limits<double>::infinity();
  c.wall_time = r.number(run, "wall_time", "run");

  const json& columns = r.array(j, "columns", "");
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (!columns[i].is_string()) r.fail(fmt::format("columns[{}]", i), "expected a string");
    c.columns.push_back(columns[i].get<std::string>());
  }
  const json& rows = r.array(j, "rows", "");
  if (rows.empty()) r.fail("rows", "expected at least the first sample");
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const std::string where = fmt::format("rows[{}]", i);
    if (!rows[i].is_array() || rows[i].size() != c.columns.size())
      r.fail(where, fmt::format("expected {} values (the columns)", c.columns.size()));
    std::vector<double> row;
    row.reserve(c.columns.size());
    for (const json& v : rows[i])
      row.push_back(v.is_null() ? std::numeric_limits<double>::quiet_NaN() : r.number(v, where));
    c.rows.push_back(std::move(row));
  }
  if (static_cast<std::size_t>(c.next_frame) != c.rows.size())
    r.fail("next_frame",
           fmt::format("{} does not follow the {} rows", c.next_frame, c.rows.size()));
  c.stats = read_stats(r, r.at(j, "stats", ""));

  const json& integ = r.at(j, "integrator", "");
  IntegratorSnapshot& s = c.integrator;
  const json& method = r.at(integ, "method", "integrator");
  if (!method.is_string()) r.fail("integrator.method", "expected a string");
  s.method = method.get<std::string>();
  const json& state = r.at(integ, "state", "integrator");
  if (!state.is_array() || state.empty()) r.fail("integrator.state", "expected body states");
  const std::size_t bodies = state.size();
  s.t = r.number(integ, "t", "integrator");
  s.state = read_state(r, state, "integrator.state", bodies, kQuaternionDrift);
  s.ledger = read_ledger(r, r.at(integ, "ledger", "integrator"), "integrator.ledger");
  s.output_t = r.number(integ, "output_t", "integrator");
  s.output_state = read_state(r, r.at(integ, "output_state", "integrator"),
                              "integrator.output_state", bodies, kQuaternionDrift);
  s.output_ledger =
      read_ledger(r, r.at(integ, "output_ledger", "integrator"), "integrator.output_ledger");
  const json& forces = r.array(integ, "forces", "integrator");
  for (std::size_t i = 0; i < forces.size(); ++i)
    s.forces.push_back(read_forces(r, forces[i], fmt::format("integrator.forces[{}]", i), bodies));
  if (!(s.t >= s.output_t) || !(s.output_t >= c.time))
    r.fail("integrator.t", fmt::format("times out of order (t = {:.17g}, output_t = {:.17g}, time "
                                       "= {:.17g})",
                                       s.t, s.output_t, c.time));

  const json& contacts = r.at(j, "contacts", "");
  // Walls are checked against the model by ContactModel::restore_history.
  c.contacts = read_contacts(r, r.at(contacts, "history", "contacts"), "contacts.history",
                             static_cast<int>(bodies), std::numeric_limits<int>::max());
  const json& list = r.at(contacts, "list_state", "contacts");
  if (!list.is_null())
    c.list_state = read_state(r, list, "contacts.list_state", bodies, kQuaternionDrift);
  c.recorders = r.at(j, "recorders", "");
  c.packing = r.at(j, "packing", "");
  return c;
}

namespace {

/// The first path where a and b differ ("run.output_interval"), or "" when they are equal.
std::string first_difference(const json& a, const json& b, const std::string& path) {
  if (a.is_object() && b.is_object()) {
    for (const auto& [key, value] : a.items()) {
      const std::string at = path.empty() ? key : path + "." + key;
      if (!b.contains(key)) return at;
      if (std::string d = first_difference(value, b.at(key), at); !d.empty()) return d;
    }
    for (const auto& [key, value] : b.items())
      if (!a.contains(key)) return path.empty() ? key : path + "." + key;
    return "";
  }
  return a == b ? "" : (path.empty() ? std::string("(root)") : path);
}

/// The parts of a case echo a restart may change.
json comparable(json inputs) {
  for (const char* key : {"integrator", "output", "source"}) inputs.erase(key);
  if (inputs.contains("run") && inputs["run"].is_object()) {
    inputs["run"].erase("duration");
    inputs["run"].erase("checkpoint_interval");
    inputs["run"].erase("energy_tolerance");
  }
  return inputs;
}

}  // namespace

void check_restart_inputs(const RunCheckpoint& c, const json& inputs, const std::string& file) {
  const std::string d = first_difference(comparable(c.inputs), comparable(inputs), "");
  if (!d.empty())
    throw std::runtime_error(fmt::format(
        "{}: inputs.{}: the case differs from the checkpointed run's here (a restart may change "
        "only [integrator] settings but the method, [output], run.duration, "
        "run.energy_tolerance and run.checkpoint_interval)",
        file, d));
  const auto method = c.inputs.contains("integrator")
                          ? c.inputs["integrator"].value("method", std::string())
                          : std::string();
  const auto wanted = inputs.contains("integrator")
                          ? inputs["integrator"].value("method", std::string())
                          : std::string();
  if (method != wanted)
    throw std::runtime_error(fmt::format(
        "{}: integrator.method: the checkpoint continues with method \"{}\" only (the case asks "
        "for \"{}\"); its other integrator settings may change",
        file, method, wanted));
}

}  // namespace fiberdem
