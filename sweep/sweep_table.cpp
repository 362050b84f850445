#include "sweep/sweep_table.hpp"

#include "app/json_files.hpp"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

namespace fiberdem {

using nlohmann::json;
namespace fs = std::filesystem;

const std::vector<std::string>& sweep_metric_columns() {
  static const std::vector<std::string> columns{"waves.v_w",
                                                "waves.v_pk",
                                                "waves.alpha",
                                                "waves.F_S_peak",
                                                "waves.F_R_peak",
                                                "waves.t_S",
                                                "waves.t_R",
                                                "waves.t_S_peak",
                                                "waves.t_R_peak",
                                                "waves.H",
                                                "chain.fibers",
                                                "chain.at_source_peak.fibers",
                                                "chain.eq5",
                                                "chain.dispersive_distance",
                                                "packing.phi",
                                                "packing.phi_bulk",
                                                "packing.theta_mean_deg",
                                                "packing.theta_std_deg",
                                                "packing.H0",
                                                "packing.contacts_per_fiber",
                                                "packing.support.floor_share",
                                                "energy_split.impact_energy_J",
                                                "energy_split.kinetic",
                                                "energy_split.bond_stored",
                                                "energy_split.contact_stored",
                                                "energy_split.contact_dissipated",
                                                "energy_split.bond_dissipated",
                                                "energy_split.external_work",
                                                "final.energy.balance",
                                                "max_energy_balance_over_scale",
                                                "solver_statistics.steps",
                                                "solver_statistics.rhs_evaluations",
                                                "solver_statistics.newton_iterations",
                                                "solver_statistics.linear_setups",
                                                "wall_time_s",
                                                "record.wall_s",
                                                "record.pack_wall_s"};
  return columns;
}

namespace {

/// The value at a dotted path, or null; a key that itself holds dots (final."energy.balance")
/// matches the rest of the path whole.
json at_path(const json& j, const std::string& path) {
  if (!j.is_object()) return json();
  if (j.contains(path)) return j.at(path);
  for (std::size_t dot = path.find('.'); dot != std::string::npos; dot = path.find('.', dot + 1))
    if (j.contains(path.substr(0, dot))) {
      json v = at_path(j.at(path.substr(0, dot)), path.substr(dot + 1));
      if (!v.is_null()) return v;
    }
  return json();
}

std::string csv_cell(const json& v) {
  if (v.is_number_integer()) return fmt::format("{}", v.get<std::int64_t>());
  if (v.is_number()) {
    const double x = v.get<double>();
    return std::isfinite(x) ? fmt::format("{}", x) : "";
  }
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  if (v.is_string()) {
    std::string s = v.get<std::string>();
    if (s.find_first_of(",\"\n") == std::string::npos) return s;
    std::string quoted = "\"";
    for (const char c : s) quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
    return quoted + "\"";
  }
  return "";
}

}  // namespace

SweepTableCounts write_sweep_table(const SweepPlan& plan, const std::vector<PointTask>& tasks) {
  SweepTableCounts counts;
  std::string csv = "point";
  for (const std::string& key : plan.varied_keys) csv += "," + key;
  csv += ",status";
  for (const std::string& c : sweep_metric_columns()) csv += "," + c;
  csv += "\n";
  json points = json::array();
  for (std::size_t i = 0; i < plan.points.size(); ++i) {
    const SweepPoint& p = plan.points[i];
    json record = read_json_or_null(record_path(plan, p));
    const PointState state = point_state(plan, p, tasks[i]);
    json row{{"point", p.name}};
    for (const SweepValue& v : p.varied) {
      // Numbers, booleans and arrays read as JSON; a TOML string ('imex') is its label.
      json value = json::parse(v.toml, nullptr, false);
      row["inputs"][v.key] = value.is_discarded() ? json(v.label) : value;
    }
    std::string status;
    json summary;
    if (state == PointState::finished) {
      status = "finished";
      ++counts.finished;
      summary = read_json_or_null(plan.dir / "points" / p.name / "summary.json");
      summary["record"] = record;
    } else if (state == PointState::conflict) {
      status = "failed";
      row["error"] = "the point's directory holds results made with other settings";
      ++counts.failed;
    } else if (record.is_object() && record.value("status", "") == "failed") {
      status = "failed";
      row["error"] = record.value("error", "");
      ++counts.failed;
    } else {
      status = "pending";
      ++counts.pending;
    }
    row["status"] = status;
    csv += p.name;
    for (const SweepValue& v : p.varied) csv += "," + csv_cell(json(v.label));
    csv += "," + status;
    for (const std::string& c : sweep_metric_columns()) {
      const json v = at_path(summary, c);
      csv += "," + csv_cell(v);
      if (!v.is_null()) row["metrics"][c] = v;
    }
    csv += "\n";
    points.push_back(row);
  }
  json out{{"sweep", plan.file.string()},
           {"base", plan.base.string()},
           {"varied", plan.varied_keys},
           {"finished", counts.finished},
           {"failed", counts.failed},
           {"pending", counts.pending},
           {"points", points}};
  fs::create_directories(plan.dir);
  write_file_atomically(plan.dir / "sweep.csv", csv);
  write_file_atomically(plan.dir / "sweep.json", out.dump(2) + "\n");
  return counts;
}

}  // namespace fiberdem
