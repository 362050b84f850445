#include "sweep/sweep_plan.hpp"

#include <fmt/format.h>

#include <toml++/toml.h>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

namespace fiberdem {

namespace {

struct Reader {
  std::string file;
  [[noreturn]] void fail(const toml::node& at, std::string_view key,
                         std::string_view problem) const {
    throw SweepError(fmt::format("{}:{}: {}: {}", file, at.source().begin.line, key, problem));
  }
};

/// A table's entries in the order of the file (toml++ iterates in key order).
std::vector<std::pair<std::string, const toml::node*>> in_file_order(const toml::table& t) {
  std::vector<std::pair<std::string, const toml::node*>> entries;
  for (auto&& [k, v] : t) entries.emplace_back(std::string(k.str()), &v);
  std::stable_sort(entries.begin(), entries.end(), [](const auto& a, const auto& b) {
    const auto& pa = a.second->source().begin;
    const auto& pb = b.second->source().begin;
    return pa.line != pb.line ? pa.line < pb.line : pa.column < pb.column;
  });
  return entries;
}

/// A float as TOML text that reads back as the same float (never as an integer).
std::string float_toml(double x) {
  std::string s = fmt::format("{}", x);  // shortest round trip
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

/// A scalar (or an array of scalars) as TOML text and as a label for names and tables.
SweepValue make_value(const Reader& r, const std::string& key, const toml::node& v) {
  if (const auto* d = v.as_floating_point())
    return {key, float_toml(d->get()), fmt::format("{:g}", d->get())};
  if (const auto* i = v.as_integer())
    return {key, fmt::format("{}", i->get()), fmt::format("{}", i->get())};
  if (const auto* b = v.as_boolean())
    return {key, b->get() ? "true" : "false", b->get() ? "true" : "false"};
  if (const auto* s = v.as_string()) {
    std::ostringstream os;
    os << *s;  // quoted and escaped
    return {key, os.str(), s->get()};
  }
  if (const auto* a = v.as_array()) {
    std::ostringstream os;
    os << *a;
    std::string label;
    for (const toml::node& e : *a) {
      if (!e.is_number()) r.fail(v, key, "an array value must hold numbers");
      if (!label.empty()) label.push_back(',');
      label.append(fmt::format("{:g}", e.value<double>().value()));
    }
    return {key, os.str(), label};
  }
  r.fail(v, key, "expected a number, string, boolean or array of numbers");
}

/// The values of one [[vary]] key: an array, or a { from, to, per_decade } table.
std::vector<SweepValue> axis_values(const Reader& r, const std::string& key, const toml::node& v) {
  std::vector<SweepValue> out;
  if (const auto* a = v.as_array()) {
    if (a->empty()) r.fail(v, key, "needs at least one value");
    for (const toml::node& e : *a) out.push_back(make_value(r, key, e));
    return out;
  }
  if (const auto* t = v.as_table()) {
    for (auto&& [k, _] : *t)
      if (k.str() != "from" && k.str() != "to" && k.str() != "per_decade")
        r.fail(v, key + "." + std::string(k.str()), "unknown key (from, to, per_decade)");
    const auto from = (*t)["from"].value<double>(), to = (*t)["to"].value<double>();
    const toml::node* per_node = t->get("per_decade");
    if (per_node && !per_node->is_integer())
      r.fail(*per_node, key + ".per_decade", "expected an integer");
    const auto per = per_node ? per_node->value<std::int64_t>().value_or(1) : 1;
    if (!from || !to || !(*from > 0.0) || !(*to >= *from) || !std::isfinite(*to))
      r.fail(v, key, "a range needs finite from > 0 and to >= from");
    if (per < 1 || per > 100) r.fail(v, key, "per_decade must be in 1..100");
    for (double x : decade_range(*from, *to, static_cast<int>(per)))
      out.push_back({key, float_toml(x), fmt::format("{:g}", x)});
    return out;
  }
  r.fail(v, key, "expected an array of values or { from, to, per_decade }");
}

/// File-name safe: letters, digits and . + - , =; everything else becomes '-'.
std::string safe(std::string s) {
  for (char& c : s)
    if (!std::isalnum(static_cast<unsigned char>(c)) &&
        std::string_view(".+-,=").find(c) == std::string_view::npos)
      c = '-';
  return s;
}

/// The shortest dotted suffix of each key that tells it from the other keys.
std::vector<std::string> short_names(const std::vector<std::string>& keys) {
  std::vector<std::string> out;
  for (const std::string& key : keys) {
    std::size_t cut = key.rfind('.');
    while (true) {
      const std::string tail = cut == std::string::npos ? key : key.substr(cut + 1);
      const bool unique = std::count_if(keys.begin(), keys.end(), [&](const std::string& k) {
                            return k == tail || (k.size() > tail.size() && k.ends_with("." + tail));
                          }) == 1;
      if (unique || cut == std::string::npos) {
        out.push_back(tail);
        break;
      }
      cut = cut == 0 ? std::string::npos : key.rfind('.', cut - 1);
    }
  }
  return out;
}

}  // namespace

std::vector<double> decade_range(double from, double to, int per_decade) {
  std::vector<double> out;
  const double start = std::log10(from);
  for (int k = 0;; ++k) {
    const double x =
        std::stod(fmt::format("{:.12g}", std::pow(10.0, start + double(k) / per_decade)));
    if (x > to * (1.0 + 1e-9)) break;
    out.push_back(x);
  }
  return out;
}

std::vector<std::string> SweepPoint::overrides() const {
  std::vector<std::string> out = fixed;
  for (const SweepValue& v : varied) out.push_back(v.key + "=" + v.toml);
  return out;
}

SweepPlan parse_sweep(std::string_view text, const std::filesystem::path& file) {
  const Reader r{file.string()};
  toml::table doc;
  try {
    doc = toml::parse(text, file.string());
  } catch (const toml::parse_error& e) {
    throw SweepError(
        fmt::format("{}:{}: {}", file.string(), e.source().begin.line, e.description()));
  }
  SweepPlan plan;
  plan.file = file;
  for (auto&& [k, v] : doc)
    if (k.str() != "sweep" && k.str() != "set" && k.str() != "vary" && k.str() != "compare")
      r.fail(v, k.str(), "unknown table (sweep, set, vary, compare)");
  const toml::table* sweep = doc["sweep"].as_table();
  if (!sweep)
    throw SweepError(
        fmt::format("{}: sweep: missing [sweep] table (base = the case file)", file.string()));
  for (auto&& [k, v] : *sweep) {
    const std::string key = "sweep." + std::string(k.str());
    if (k.str() == "base" || k.str() == "dir" || k.str() == "packings") {
      if (!v.is_string()) r.fail(v, key, "expected a string (a path)");
    } else if (k.str() == "jobs" || k.str() == "threads") {
      const auto n = v.value<std::int64_t>();
      if (!v.is_integer() || *n < (k.str() == "jobs" ? 0 : 1) || *n > 1024)
        r.fail(v, key,
               k.str() == "jobs" ? "expected an integer in 0..1024 (0: cores / threads)"
                                 : "expected an integer in 1..1024");
    } else {
      r.fail(v, key, "unknown key (base, dir, packings, jobs, threads)");
    }
  }
  const auto base = (*sweep)["base"].value<std::string>();
  if (!base)
    throw SweepError(fmt::format("{}: sweep.base: missing (the case file to vary)", file.string()));
  plan.base = std::filesystem::absolute(file.parent_path() / *base).lexically_normal();
  if (!std::filesystem::is_regular_file(plan.base))
    r.fail(*(*sweep)["base"].node(), "sweep.base",
           fmt::format("no such case file: {}", plan.base.string()));
  plan.dir = std::filesystem::absolute(
                 (*sweep)["dir"].value<std::string>().value_or("out/" + file.stem().string()))
                 .lexically_normal();
  plan.packings = std::filesystem::absolute((*sweep)["packings"].value<std::string>().value_or(
                                                (plan.dir / "packings").string()))
                      .lexically_normal();
  plan.jobs = static_cast<int>((*sweep)["jobs"].value<std::int64_t>().value_or(0));
  plan.threads = static_cast<int>((*sweep)["threads"].value<std::int64_t>().value_or(1));

  std::vector<std::string> fixed;
  std::set<std::string> seen;
  if (const toml::node* set = doc.get("set")) {
    if (!set->is_table()) r.fail(*set, "set", "expected a table of \"dotted.key\" = value");
    for (const auto& [key, node] : in_file_order(*set->as_table())) {
      const toml::node& v = *node;
      if (key == "output.dir")
        r.fail(v, "set.\"output.dir\"",
               "the sweep sets each point's output.dir; set sweep.dir instead");
      fixed.push_back(key + "=" + make_value(r, key, v).toml);
      seen.insert(key);
    }
  }
  // Axes: each [[vary]] table is a list of keys that change together.
  std::vector<std::vector<std::vector<SweepValue>>> axes;  // axis -> key -> values
  if (const toml::node* vary = doc.get("vary")) {
    const toml::array* tables = vary->as_array();
    if (!tables || !tables->is_array_of_tables()) r.fail(*vary, "vary", "expected [[vary]] tables");
    for (const toml::node& t : *tables) {
      std::vector<std::vector<SweepValue>> keys;
      for (const auto& [key, node] : in_file_order(*t.as_table())) {
        const toml::node& v = *node;
        if (key == "output.dir")
          r.fail(v, "vary.\"output.dir\"", "the sweep sets each point's output.dir");
        if (!seen.insert(key).second) r.fail(v, "vary.\"" + key + "\"", "set or varied twice");
        keys.push_back(axis_values(r, key, v));
        plan.varied_keys.push_back(key);
        if (keys.back().size() != keys.front().size())
          r.fail(v, "vary.\"" + key + "\"",
                 fmt::format("{} values, but {} has {}: keys in one [[vary]] change together",
                             keys.back().size(), keys.front().front().key, keys.front().size()));
      }
      if (keys.empty()) r.fail(t, "vary", "an empty [[vary]] table");
      axes.push_back(std::move(keys));
    }
  }
  if (const toml::node* compare = doc.get("compare")) {
    const toml::table* t = compare->as_table();
    if (!t) r.fail(*compare, "compare", "expected a table");
    CompareSpec spec;
    for (const auto& [key, node] : in_file_order(*t)) {
      const std::string where = "compare." + key;
      if (key == "group") {
        if (!node->is_string()) r.fail(*node, where, "expected the name of a varied key");
        spec.group = node->value<std::string>().value();
        if (std::find(plan.varied_keys.begin(), plan.varied_keys.end(), spec.group) ==
            plan.varied_keys.end())
          r.fail(*node, where, fmt::format("\"{}\" is not a varied key", spec.group));
      } else if (key == "reference" || key == "check" || key == "default") {
        if (!node->is_table()) r.fail(*node, where, "expected { \"varied.key\" = value, ... }");
        std::vector<SweepValue> values;
        for (const auto& [k, v] : in_file_order(*node->as_table())) {
          if (std::find(plan.varied_keys.begin(), plan.varied_keys.end(), k) ==
              plan.varied_keys.end())
            r.fail(*v, where + ".\"" + k + "\"", "not a varied key");
          values.push_back(make_value(r, k, *v));
        }
        spec.roles.emplace_back(key, std::move(values));
      } else {
        r.fail(*node, where, "unknown key (group, reference, check, default)");
      }
    }
    for (const char* role : {"reference", "check"})
      if (std::none_of(spec.roles.begin(), spec.roles.end(),
                       [&](const auto& x) { return x.first == role; }))
        r.fail(*compare, "compare", fmt::format("missing {} = {{ ... }}", role));
    if (spec.group.empty()) r.fail(*compare, "compare.group", "missing");
    plan.compare = std::move(spec);
  }
  // The crossed product, first axis slowest.
  const std::vector<std::string> names = short_names(plan.varied_keys);
  std::vector<std::size_t> index(axes.size(), 0);
  while (true) {
    SweepPoint p;
    p.fixed = fixed;
    for (std::size_t a = 0; a < axes.size(); ++a)
      for (const auto& values : axes[a]) p.varied.push_back(values[index[a]]);
    for (std::size_t k = 0; k < p.varied.size(); ++k)
      p.name.append(fmt::format("{}{}={}", k ? "_" : "", names[k], safe(p.varied[k].label)));
    if (p.name.empty()) p.name = "base";
    plan.points.push_back(std::move(p));
    std::size_t a = axes.size();
    while (a > 0 && ++index[a - 1] == axes[a - 1].front().size()) index[--a] = 0;
    if (a == 0) break;
  }
  std::set<std::string> unique;
  for (const SweepPoint& p : plan.points)
    if (!unique.insert(p.name).second)
      throw SweepError(fmt::format("{}: vary: two points are both named {} (a value repeats)",
                                   file.string(), p.name));
  return plan;
}

SweepPlan read_sweep_file(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw SweepError(fmt::format("{}: cannot read the sweep file", file.string()));
  std::stringstream text;
  text << in.rdbuf();
  return parse_sweep(text.str(), file);
}

}  // namespace fiberdem
