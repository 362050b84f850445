#include "sweep/compare_command.hpp"

#include <fmt/format.h>

#include <iostream>
#include <map>
#include <nlohmann/json.hpp>

#include "app/analysis_script.hpp"
#include "app/json_files.hpp"

namespace fiberdem {

namespace {

/// The value of `key` at point p (every compare key is a varied key).
const SweepValue& value_of(const SweepPoint& p, const std::string& key) {
  for (const SweepValue& v : p.varied)
    if (v.key == key) return v;
  throw std::logic_error("compare: " + key + " is not varied");
}

/// {point name: {group, role}}; throws SweepError when a role does not pick exactly one point
/// per group value.
nlohmann::json assign_roles(const SweepPlan& plan) {
  const CompareSpec& c = *plan.compare;
  nlohmann::json roles = nlohmann::json::object();
  std::map<std::string, std::map<std::string, int>> count;  // group label -> role -> points
  std::vector<std::string> groups;
  for (const SweepPoint& p : plan.points) {
    const std::string group = value_of(p, c.group).label;
    if (!count.contains(group)) groups.push_back(group);
    count[group];
    std::string role = "";
    for (const auto& [name, values] : c.roles) {
      bool match = true;
      for (const SweepValue& v : values) match = match && value_of(p, v.key).toml == v.toml;
      if (match) {
        role = name;
        ++count[group][name];
        break;
      }
    }
    roles[p.name] = {{"group", group}, {"role", role}};
  }
  for (const std::string& g : groups)
    for (const auto& [name, _] : c.roles)
      if (count[g][name] != 1)
        throw SweepError(fmt::format("{}: compare.{} picks {} points where {} = {}, it must pick 1",
                                     plan.file.string(), name, count[g][name], c.group, g));
  return {{"group", c.group}, {"groups", groups}, {"points", roles}};
}

}  // namespace

int compare_command(const SweepOptions& options) {
  SweepPlan plan;
  nlohmann::json roles;
  try {
    plan = read_sweep_file(options.file);
    if (!plan.compare)
      throw SweepError(
          fmt::format("{}: compare: missing [compare] table (group, reference, "
                      "check): see the README, Method comparison",
                      options.file));
    roles = assign_roles(plan);
  } catch (const std::exception& e) {
    std::cerr << "fiberdem: error: " << e.what() << '\n';
    return 1;
  }
  const int code = run_sweep(plan, options);
  if (code == 1 || options.dry_run) return code;
  try {
    write_file_atomically(plan.dir / "compare_roles.json", roles.dump(2) + "\n");
  } catch (const std::exception& e) {
    std::cerr << "fiberdem: error: " << e.what() << '\n';
    return 2;
  }
  if (!run_analysis_script("compare_methods.py", {plan.dir.string()}, false) && code == 0) return 2;
  return code;
}

}  // namespace fiberdem
