#include "app/case_file.hpp"

#include "integrators/integrator_registry.hpp"

#include <fmt/format.h>
#include <toml++/toml.h>
#include <unistd.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <initializer_list>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

namespace fiberdem {
namespace {

// Source path given to the parse of an override's value, so that the nodes it creates can be
// told apart from the file's (toml++ keeps a node's source when it is moved into the document).
constexpr std::string_view kSetPrefix = "--set ";

// ---------------------------------------------------------------------------------------------
// Suggestions

// Optimal string alignment distance: insertions, deletions, substitutions, adjacent swaps.
std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
  for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  }
  return d[a.size()][b.size()];
}

// Words longer than this get no suggestion: the distance costs length x length (a hostile file's
// 100 kB material name would take gigabytes), and no key is that long.
constexpr std::size_t kMaxSuggestedLength = 64;

std::optional<std::string> closest(std::string_view word, const std::vector<std::string>& options) {
  std::optional<std::string> best;
  if (word.size() > kMaxSuggestedLength) return best;
  std::size_t best_distance = std::numeric_limits<std::size_t>::max();
  for (const auto& option : options) {
    if (option.size() > kMaxSuggestedLength) continue;
    const std::size_t distance = edit_distance(word, option);
    const bool close = distance <= std::max<std::size_t>(2, word.size() / 3) &&
                       distance < std::max(word.size(), option.size());
    const bool prefix = word.size() >= 3 && option.starts_with(word);
    if ((close || prefix) && distance < best_distance) {
      best = option;
      best_distance = distance;
    }
  }
  return best;
}

std::string join(const std::vector<std::string>& words) {
  std::string out;
  for (const auto& word : words) out += (out.empty() ? "" : ", ") + word;
  return out;
}

/// "; did you mean 'x'?" or "; <what>: a, b, c".
std::string suggestion(std::string_view word, const std::vector<std::string>& options,
                       std::string_view what) {
  if (auto best = closest(word, options)) return fmt::format("; did you mean '{}'?", *best);
  if (options.empty()) return "";
  return fmt::format("; {}: {}", what, join(options));
}

// ---------------------------------------------------------------------------------------------
// Locations and messages

std::string join_key(std::string_view path, std::string_view key) {
  return path.empty() ? std::string(key) : fmt::format("{}.{}", path, key);
}

std::string_view type_name(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::table:
      return "a table";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a floating-point number";
    case toml::node_type::boolean:
      return "a boolean";
    case toml::node_type::date:
      return "a date";
    case toml::node_type::time:
      return "a time";
    case toml::node_type::date_time:
      return "a date-time";
    case toml::node_type::none:
      break;
  }
  return "nothing";
}

bool from_override(const toml::node& node) {
  const auto& path = node.source().path;
  return path && path->starts_with(kSetPrefix);
}

class Context {
 public:
  explicit Context(std::string source) : source_(std::move(source)) {}

  const std::string& source() const { return source_; }
  void add_override_key(std::string key) { override_keys_.push_back(std::move(key)); }

  /// Every dotted key the readers looked up, present or not, in the order first looked up:
  /// the vocabulary of this case (parse_case's keys_read).
  void note_key_read(std::string path) const {
    if (std::find(keys_read_.begin(), keys_read_.end(), path) == keys_read_.end())
      keys_read_.push_back(std::move(path));
  }
  const std::vector<std::string>& keys_read() const { return keys_read_; }

  /// Throws `<file>:<line>: <key>: <problem>` with the line of `at`, whose dotted path is at_path
  /// (the key's own node, or the enclosing table when the key is missing).
  [[noreturn]] void fail(const toml::node& at, std::string_view at_path, std::string_view key,
                         std::string_view problem) const {
    std::string set_key;
    std::string location = source_;
    if (from_override(at)) {
      set_key = at.source().path->substr(kSetPrefix.size());
    } else if (at.source().begin.line > 0) {
      location = fmt::format("{}:{}", source_, at.source().begin.line);
    } else {
      set_key = override_covering(at_path);  // a table that an override created
    }
    if (!set_key.empty()) location = fmt::format("{}: --set {}", source_, set_key);
    if (set_key == key) throw CaseError(fmt::format("{}: {}", location, problem));
    throw CaseError(fmt::format("{}: {}: {}", location, key, problem));
  }

  /// Error in an override itself, before it reached the document.
  [[noreturn]] void fail_override(std::string_view override_text, std::string_view problem) const {
    throw CaseError(fmt::format("{}: --set {}: {}", source_, override_text, problem));
  }

 private:
  std::string override_covering(std::string_view path) const {
    for (auto it = override_keys_.rbegin(); it != override_keys_.rend(); ++it) {
      const std::string& key = *it;
      if (key == path || key.starts_with(fmt::format("{}.", path)) || path.starts_with(key + "."))
        return key;
    }
    return "";
  }

  std::string source_;
  std::vector<std::string> override_keys_;
  mutable std::vector<std::string> keys_read_;
};

// ---------------------------------------------------------------------------------------------
// Typed access to one table, with the key path for messages

struct Constraint {
  bool (*ok)(double);
  std::string_view requirement;
};

constexpr Constraint kAny{[](double) { return true; }, ""};
constexpr Constraint kPositive{[](double v) { return v > 0.0; }, "must be > 0"};
constexpr Constraint kNonNegative{[](double v) { return v >= 0.0; }, "must be >= 0"};
constexpr Constraint kFraction{[](double v) { return v > 0.0 && v <= 1.0; }, "must be in (0, 1]"};
constexpr Constraint kPoisson{[](double v) { return v > -1.0 && v < 0.5; }, "must be in (-1, 0.5)"};
constexpr Constraint kOrder{[](double v) { return v >= 1.0 && v <= 5.0; }, "must be in 1..5"};

/// Reads one table. The keys a table accepts are the keys its reader looks up: the reader
/// records every key it asks for (present or not), and finish() rejects the others, so each key
/// is declared once, where it is read.
class TableReader {
 public:
  TableReader(const Context& ctx, const toml::table& table, std::string path)
      : TableReader(ctx, table, table, path, path) {}

  /// The sub-table at key (which must be a table if present); when absent, an empty one whose
  /// messages point at this table.
  TableReader table(std::string_view key) const {
    const toml::node* node = find(key);
    if (!node) return TableReader(ctx_, empty_table(), anchor_, anchor_path_, path(key));
    if (!node->is_table()) fail(key, fmt::format("expected a table, got {}", type_name(*node)));
    return TableReader(ctx_, *node->as_table(), path(key));
  }

  /// Rejects the first key (in file order) that the reader never asked for, suggesting the
  /// closest one it did. Call once the table is read; a table whose keys are names (materials)
  /// is never finished.
  void finish() const {
    // Override-made nodes (line 1 of their own parse) after the file's.
    const toml::node* first = nullptr;
    std::string first_key;
    auto order = [](const toml::node& n) {
      return std::pair(from_override(n), n.source().begin.line);
    };
    for (const auto& [key, node] : table_) {
      if (was_asked(key.str())) continue;
      if (!first || order(node) < order(*first)) {
        first = &node;
        first_key = key.str();
      }
    }
    if (first)
      ctx_.fail(*first, path(first_key), path(first_key),
                "unknown key" + suggestion(first_key, asked_, "valid keys are"));
  }

  const Context& context() const { return ctx_; }
  std::string path(std::string_view key) const { return join_key(path_, key); }
  int line() const { return static_cast<int>(anchor_.source().begin.line); }
  /// The key's node, or null; records that the key belongs to this table's vocabulary.
  const toml::node* find(std::string_view key) const {
    if (!was_asked(key)) {
      asked_.emplace_back(key);
      ctx_.note_key_read(path(key));
    }
    return table_.get(key);
  }

  /// Error at key's node, or at this table when the key is absent.
  [[noreturn]] void fail(std::string_view key, std::string_view problem) const {
    if (const toml::node* node = find(key)) ctx_.fail(*node, path(key), path(key), problem);
    ctx_.fail(anchor_, anchor_path_, path(key), problem);
  }
  void check(bool ok, std::string_view key, std::string_view problem) const {
    if (!ok) fail(key, problem);
  }

  std::optional<double> opt_number(std::string_view key, Constraint c = kAny) const {
    const toml::node* node = find(key);
    if (!node) return std::nullopt;
    const double v = number_value(*node, key, "");
    check_constraint(v, key, c);
    return v;
  }
  double number(std::string_view key, Constraint c = kAny) const {
    return required(opt_number(key, c), key);
  }

  std::optional<long long> opt_integer(std::string_view key, Constraint c = kAny) const {
    const toml::node* node = find(key);
    if (!node) return std::nullopt;
    const auto* integer = node->as_integer();
    if (!integer) fail(key, fmt::format("expected an integer, got {}", type_name(*node)));
    const long long v = integer->get();
    check_constraint(static_cast<double>(v), key, c);
    return v;
  }
  std::optional<int> opt_int(std::string_view key, Constraint c = kAny) const {
    const auto v = opt_integer(key, c);
    if (!v) return std::nullopt;
    if (*v > INT_MAX || *v < INT_MIN) fail(key, fmt::format("{} is out of range", *v));
    return static_cast<int>(*v);
  }
  int integer(std::string_view key, Constraint c = kAny) const {
    return required(opt_int(key, c), key);
  }

  std::optional<std::string> opt_string(std::string_view key) const {
    const toml::node* node = find(key);
    if (!node) return std::nullopt;
    const auto* str = node->as_string();
    if (!str) fail(key, fmt::format("expected a string, got {}", type_name(*node)));
    if (str->get().empty()) fail(key, "must not be empty");
    return str->get();
  }
  std::string string(std::string_view key) const { return required(opt_string(key), key); }

  std::optional<bool> opt_boolean(std::string_view key) const {
    const toml::node* node = find(key);
    if (!node) return std::nullopt;
    const auto* boolean = node->as_boolean();
    if (!boolean) fail(key, fmt::format("expected a boolean, got {}", type_name(*node)));
    return boolean->get();
  }

  std::optional<Vector3> opt_vector(std::string_view key) const {
    const toml::node* node = find(key);
    if (!node) return std::nullopt;
    const auto* array = node->as_array();
    if (!array || array->size() != 3) {
      const std::string got =
          array ? fmt::format("{} elements", array->size()) : std::string(type_name(*node));
      fail(key, fmt::format("expected an array of 3 numbers, got {}", got));
    }
    Vector3 v{};
    for (std::size_t i = 0; i < 3; ++i)
      v[i] = number_value(*array->get(i), key, fmt::format("element {}: ", i));
    return v;
  }
  Vector3 vector(std::string_view key) const { return required(opt_vector(key), key); }

  /// A string that must be one of the options' names.
  template <class T>
  std::optional<T> opt_choice(std::string_view key,
                              std::initializer_list<std::pair<std::string_view, T>> options) const {
    return opt_choice(key, std::vector<std::pair<std::string_view, T>>(options));
  }
  template <class T>
  std::optional<T> opt_choice(std::string_view key,
                              const std::vector<std::pair<std::string_view, T>>& options) const {
    const auto value = opt_string(key);
    if (!value) return std::nullopt;
    std::vector<std::string> names;
    for (const auto& [name, result] : options) {
      if (name == *value) return result;
      names.emplace_back(name);
    }
    fail(key,
         fmt::format("unknown value '{}'{}", *value, suggestion(*value, names, "expected one of")));
  }

 private:
  TableReader(const Context& ctx, const toml::table& table, const toml::node& anchor,
              std::string anchor_path, std::string path)
      : ctx_(ctx),
        table_(table),
        anchor_(anchor),
        anchor_path_(std::move(anchor_path)),
        path_(std::move(path)) {}

  bool was_asked(std::string_view key) const {
    return std::find(asked_.begin(), asked_.end(), key) != asked_.end();
  }

  static const toml::table& empty_table() {
    static const toml::table empty;
    return empty;
  }

  double number_value(const toml::node& node, std::string_view key,
                      std::string_view element) const {
    double v = 0.0;
    if (const auto* integer = node.as_integer()) {
      v = static_cast<double>(integer->get());
    } else if (const auto* floating = node.as_floating_point()) {
      v = floating->get();
    } else {
      ctx_.fail(node, path(key), path(key),
                fmt::format("{}expected a number, got {}", element, type_name(node)));
    }
    if (!std::isfinite(v))
      ctx_.fail(node, path(key), path(key), fmt::format("{}must be finite", element));
    return v;
  }

  void check_constraint(double v, std::string_view key, Constraint c) const {
    if (!c.ok(v)) fail(key, fmt::format("{} (got {})", c.requirement, v));
  }

  /// A missing required key is most often a misspelt one: then the error points at the key
  /// as written, as finish() would.
  template <class T>
  T required(std::optional<T> value, std::string_view key) const {
    if (value) return *std::move(value);
    const std::vector<std::string> wanted{std::string(key)};
    for (const auto& [written, node] : table_)
      if (!was_asked(written.str()) && closest(written.str(), wanted))
        ctx_.fail(node, path(written.str()), path(written.str()),
                  fmt::format("unknown key; did you mean '{}'?", key));
    fail(key, "missing required key");
  }

  const Context& ctx_;
  const toml::table& table_;
  const toml::node& anchor_;  // where messages about this table point (a parent if it is absent)
  std::string anchor_path_;
  std::string path_;
  mutable std::vector<std::string> asked_;  // in the order first asked (for suggestions)
};

/// read(r) on the sub-table at key (empty when absent), then its unknown keys rejected.
template <class Read>
auto read_table(const TableReader& parent, std::string_view key, Read read) {
  const TableReader r = parent.table(key);
  auto spec = read(r);
  r.finish();
  return spec;
}

/// read(element) for each table of the array of tables at key (none when it is absent), each
/// element's unknown keys rejected.
template <class Read>
auto read_array(const TableReader& parent, std::string_view key, Read read) {
  std::vector<decltype(read(parent))> specs;
  const toml::node* node = parent.find(key);
  if (!node) return specs;
  const auto* array = node->as_array();
  if (!array)
    parent.fail(key,
                fmt::format("expected an array of tables ([[{}]]), got {}", key, type_name(*node)));
  for (std::size_t i = 0; i < array->size(); ++i) {
    const toml::node& element = *array->get(i);
    const std::string element_path = parent.path(fmt::format("{}.{}", key, i));
    if (!element.is_table())
      parent.context().fail(element, element_path, element_path,
                            fmt::format("expected a table, got {}", type_name(element)));
    const TableReader r(parent.context(), *element.as_table(), element_path);
    specs.push_back(read(r));
    r.finish();
  }
  return specs;
}

bool is_zero(const Vector3& v) {
  return v[0] == 0.0 && v[1] == 0.0 && v[2] == 0.0;
}

// ---------------------------------------------------------------------------------------------
// One reader per table kind

using Materials = std::map<std::string, MaterialSpec>;

std::string material_ref(const TableReader& r, const Materials& materials) {
  std::string name = r.string("material");
  if (materials.contains(name)) return name;
  std::vector<std::string> names;
  for (const auto& [known, spec] : materials) names.push_back(known);
  r.fail("material", fmt::format("unknown material '{}'{}", name,
                                 names.empty() ? std::string("; no [materials] are defined")
                                               : suggestion(name, names, "defined materials")));
}

// Hostile input: limits that no real case comes near, so that a typo or a hostile file gets a
// clear error instead of an integer overflow, a hang or an allocation the machine cannot make.
constexpr double kMaxSamples = 1e8;  // output samples per run (the time series is held in memory)
constexpr double kMaxSteps = 1e12;   // duration / step: time would hardly advance

RunSpec read_run(const TableReader& r) {
  RunSpec run;
  run.duration = r.number("duration", kPositive);
  run.output_interval = r.opt_number("output_interval", kPositive).value_or(run.duration / 100.0);
  const double samples = run.duration / run.output_interval;
  if (samples > kMaxSamples)
    r.fail("output_interval",
           fmt::format("{:g} s gives {:.3g} output samples over run.duration = {:g} s (at most "
                       "{:.0e}: the time series is held in memory)",
                       run.output_interval, samples, run.duration, kMaxSamples));
  run.seed = r.opt_integer("seed", kNonNegative).value_or(run.seed);
  run.gravity = r.opt_vector("gravity").value_or(run.gravity);
  run.global_damping = r.opt_number("global_damping", kNonNegative).value_or(run.global_damping);
  run.energy_tolerance = r.opt_number("energy_tolerance", kPositive).value_or(run.energy_tolerance);
  run.checkpoint_interval =
      r.opt_number("checkpoint_interval", kNonNegative).value_or(run.checkpoint_interval);
  run.max_overlap = r.opt_number("max_overlap", kPositive).value_or(run.max_overlap);
  return run;
}

AbsoluteTolerances read_atol(const TableReader& r) {
  AbsoluteTolerances atol;
  const toml::node* node = r.find("atol");
  if (!node) return atol;
  if (node->is_number()) {
    atol.position = r.opt_number("atol", kPositive);
    return atol;
  }
  if (!node->is_table())
    r.fail("atol", fmt::format("expected a number or a table {{position, orientation, velocity, "
                               "angular_velocity}}, got {}",
                               type_name(*node)));
  return read_table(r, "atol", [&](const TableReader& t) {
    atol.position = t.opt_number("position", kPositive);
    atol.orientation = t.opt_number("orientation", kPositive);
    atol.velocity = t.opt_number("velocity", kPositive);
    atol.angular_velocity = t.opt_number("angular_velocity", kPositive);
    return atol;
  });
}

/// integrator.method: the registry's names (integrators/integrator_registry.hpp).
std::vector<std::pair<std::string_view, std::string_view>> method_choices() {
  std::vector<std::pair<std::string_view, std::string_view>> choices;
  for (const IntegratorMethod& m : integrator_methods()) choices.emplace_back(m.name, m.name);
  return choices;
}

/// A step (integrator.dt, max_step) must fit in the run and advance its time.
void check_step(const TableReader& r, std::string_view key, std::optional<double> step,
                double duration) {
  if (!step) return;
  if (*step > duration)
    r.fail(key, fmt::format("{:g} s is longer than run.duration = {:g} s", *step, duration));
  if (duration / *step > kMaxSteps)
    r.fail(key, fmt::format("{:g} s would take {:.3g} steps over run.duration = {:g} s (at most "
                            "{:.0e}: the run would never finish)",
                            *step, duration / *step, duration, kMaxSteps));
}

IntegratorSpec read_integrator(const TableReader& r, double duration) {
  IntegratorSpec in;
  in.method = r.opt_choice<std::string_view>("method", method_choices()).value_or(in.method);
  in.linear_solver =
      r.opt_choice<std::string_view>("linear_solver", {{"klu", "klu"}, {"petsc", "petsc"}})
          .value_or(in.linear_solver);
  in.rtol = r.opt_number("rtol", kPositive).value_or(in.rtol);
  in.atol = read_atol(r);
  in.dt = r.opt_number("dt", kPositive);
  in.safety = r.opt_number("safety", kFraction).value_or(in.safety);
  in.implicit_bonds =
      r.opt_choice<std::string_view>("implicit_bonds", {{"auto", "auto"}, {"always", "always"}})
          .value_or(in.implicit_bonds);
  in.max_step = r.opt_number("max_step", kPositive);
  in.order = r.opt_int("order", kOrder);
  in.contact_fraction = r.opt_number("contact_fraction", kFraction).value_or(in.contact_fraction);
  in.petsc_options = read_table(r, "petsc", [](const TableReader& t) {
    const toml::node* node = t.find("options");
    if (node && node->is_string() && node->as_string()->get().empty()) return std::string();
    return t.opt_string("options").value_or("");
  });
  check_step(r, "dt", in.dt, duration);
  check_step(r, "max_step", in.max_step, duration);
  return in;
}

Materials read_materials(const TableReader& root) {
  Materials materials;
  const toml::node* node = root.find("materials");
  if (!node) return materials;
  if (!node->is_table())
    root.fail("materials", fmt::format("expected a table of materials ([materials.NAME]), got {}",
                                       type_name(*node)));
  // Its keys are names, so this table is never finished.
  const TableReader all(root.context(), *node->as_table(), "materials");
  for (const auto& [key, value] : *node->as_table()) {
    const std::string name(key.str());
    if (name.empty()) all.fail(name, "material name must not be empty");
    const TableReader r = all.table(name);
    MaterialSpec m;
    m.name = name;
    m.density = r.number("density", kPositive);
    m.youngs_modulus = r.number("youngs_modulus", kPositive);
    m.poisson_ratio = r.opt_number("poisson_ratio", kPoisson).value_or(m.poisson_ratio);
    m.restitution = r.opt_number("restitution", kFraction).value_or(m.restitution);
    m.friction = r.opt_number("friction", kNonNegative).value_or(m.friction);
    m.bond_modulus = r.opt_number("bond_modulus", kPositive);
    m.bond_damping = r.opt_number("bond_damping", kNonNegative).value_or(m.bond_damping);
    r.finish();
    materials.emplace(name, std::move(m));
  }
  return materials;
}

FiberSpec read_fiber(const TableReader& r, const Materials& materials) {
  FiberSpec f;
  f.line = r.line();
  f.material = material_ref(r, materials);
  f.radius = r.number("radius", kPositive);
  f.start = r.vector("start");
  f.end = r.vector("end");
  r.check(f.start != f.end, "end", "must differ from start (zero-length fiber)");
  f.elements = r.integer("elements", kPositive);
  f.clamp = r.opt_choice<Clamp>(
                 "clamp", {{"none", Clamp::none}, {"start", Clamp::start}, {"end", Clamp::end}})
                .value_or(f.clamp);
  f.velocity = r.opt_vector("velocity").value_or(f.velocity);
  return f;
}

SphereSpec read_sphere(const TableReader& r, const Materials& materials) {
  SphereSpec s;
  s.line = r.line();
  s.material = material_ref(r, materials);
  s.radius = r.number("radius", kPositive);
  s.position = r.vector("position");
  s.velocity = r.opt_vector("velocity").value_or(s.velocity);
  s.angular_velocity = r.opt_vector("angular_velocity").value_or(s.angular_velocity);
  s.fixed = r.opt_boolean("fixed").value_or(s.fixed);
  return s;
}

PlaneSpec read_plane(const TableReader& r, const Materials& materials) {
  PlaneSpec p;
  p.line = r.line();
  p.name = r.string("name");
  p.point = r.vector("point");
  p.normal = r.vector("normal");
  r.check(!is_zero(p.normal), "normal", "must not be the zero vector");
  p.material = material_ref(r, materials);
  p.mass = r.opt_number("mass", kPositive);
  return p;
}

CylinderSpec read_cylinder(const TableReader& r, const Materials& materials) {
  CylinderSpec c;
  c.line = r.line();
  c.name = r.string("name");
  c.point = r.vector("point");
  c.axis = r.vector("axis");
  r.check(!is_zero(c.axis), "axis", "must not be the zero vector");
  c.radius = r.number("radius", kPositive);
  c.material = material_ref(r, materials);
  return c;
}

LoadSpec read_load(const TableReader& r, std::size_t fiber_count) {
  LoadSpec l;
  l.line = r.line();
  l.fiber = r.integer("fiber", kNonNegative);
  r.check(static_cast<std::size_t>(l.fiber) < fiber_count, "fiber",
          fmt::format("no fiber {} (the case has {}, numbered from 0)", l.fiber, fiber_count));
  l.at = r.opt_choice<LoadPoint>("at", {{"end", LoadPoint::end}, {"start", LoadPoint::start}})
             .value_or(l.at);
  l.force = r.opt_vector("force").value_or(l.force);
  l.moment = r.opt_vector("moment").value_or(l.moment);
  l.ramp = r.opt_number("ramp", kNonNegative).value_or(l.ramp);
  return l;
}

PackingSpec read_packing(const TableReader& r, const Materials& materials) {
  PackingSpec p;
  p.line = r.line();
  p.container_radius = r.number("container_radius", kPositive);
  p.height = r.number("height", kPositive);
  p.aspect_ratio = r.number("aspect_ratio", kPositive);
  r.check(
      p.aspect_ratio >= 1.0, "aspect_ratio",
      fmt::format("must be >= 1 (length including the caps / diameter; got {})", p.aspect_ratio));
  p.fiber_diameter = r.number("fiber_diameter", kPositive);
  p.count = r.integer("count", kPositive);
  p.elements_per_fiber = r.integer("elements_per_fiber", kPositive);
  p.material = material_ref(r, materials);
  p.wall_material = r.opt_string("wall_material");
  if (p.wall_material && !materials.contains(*p.wall_material))
    r.fail("wall_material", fmt::format("unknown material '{}'", *p.wall_material));
  p.plate_mass = r.opt_number("plate_mass", kNonNegative).value_or(p.plate_mass);
  p.max_overlap = r.opt_number("max_overlap", kNonNegative).value_or(p.max_overlap);
  p.settle_damping = r.opt_number("settle_damping", kNonNegative).value_or(p.settle_damping);
  p.max_time = r.opt_number("max_time", kPositive).value_or(p.max_time);
  p.check_interval = r.opt_number("check_interval", kPositive).value_or(p.check_interval);
  p.rest_kinetic_fraction =
      r.opt_number("rest_kinetic_fraction", kPositive).value_or(p.rest_kinetic_fraction);
  p.rest_force_tolerance =
      r.opt_number("rest_force_tolerance", kPositive).value_or(p.rest_force_tolerance);
  p.contact_fraction = r.opt_number("contact_fraction", kFraction);
  r.check(p.container_radius > p.fiber_diameter, "container_radius",
          "must be larger than the fiber diameter");
  r.check(p.height > p.fiber_diameter, "height", "must be larger than the fiber diameter");
  return p;
}

/// [bed] file: relative to the case file's folder when written in the file, to the working
/// directory when given by --set.
BedSpec read_bed(const TableReader& r) {
  BedSpec b;
  b.line = r.line();
  b.file = r.string("file");
  const std::filesystem::path file(b.file);
  if (file.is_relative() && !from_override(*r.find("file")))
    b.file = (std::filesystem::path(r.context().source()).parent_path() / file).string();
  return b;
}

ImpactSpec read_impact(const TableReader& r, const Materials& materials) {
  ImpactSpec i;
  i.line = r.line();
  i.ball_diameter = r.opt_number("ball_diameter", kPositive).value_or(i.ball_diameter);
  i.ball_speed = r.opt_number("ball_speed", kNonNegative).value_or(i.ball_speed);
  i.ball_gap = r.opt_number("ball_gap", kNonNegative).value_or(i.ball_gap);
  i.layers = r.opt_int("layers", kPositive).value_or(i.layers);
  std::string name = r.string("ball_material");
  if (!materials.contains(name))
    r.fail("ball_material", fmt::format("unknown material '{}'", name));
  i.ball_material = name;
  return i;
}

OutputSpec read_output(const TableReader& r) {
  OutputSpec o;
  o.dir = r.opt_string("dir").value_or(o.dir);
  o.vtk = r.opt_boolean("vtk").value_or(o.vtk);
  return o;
}

/// The reader of element i of the array of tables at key (which the case has).
TableReader array_element(const TableReader& root, std::string_view key, std::size_t i) {
  const auto* element = root.find(key)->as_array()->get(i)->as_table();
  return TableReader(root.context(), *element, root.path(fmt::format("{}.{}", key, i)));
}

/// Checks that names within one kind of object are unique (in linear time: a hostile file may
/// have a hundred thousand planes).
template <class Spec>
void check_unique_names(const TableReader& root, std::string_view key,
                        const std::vector<Spec>& specs) {
  std::unordered_map<std::string_view, std::size_t> first;
  for (std::size_t i = 0; i < specs.size(); ++i) {
    const auto [it, added] = first.emplace(specs[i].name, i);
    if (added) continue;
    const std::size_t j = it->second;
    array_element(root, key, i)
        .fail("name", fmt::format("duplicate name '{}' (also {}.{}.name, line {})", specs[i].name,
                                  key, j, specs[j].line));
  }
}

// ---------------------------------------------------------------------------------------------
// Memory: a case whose model cannot fit in this machine is refused before anything allocates

/// Bytes that one body (a fiber element with its bond, a sphere, a plate) takes in a run: its
/// state and forces, the contact model's lists, the integrator's vectors and matrices. Measured
/// as the peak resident size (/usr/bin/time -v) of `fiberdem run` on two loose beds of
/// 10-element fibers above a floor, 1e4 and 1e5 elements, 1 thread: the difference over the
/// difference in bodies (the SUNDIALS methods hold KLU's sparse Jacobian and factors). A dense
/// bed has more contacts per body, so this is a lower bound: the check refuses only what cannot
/// run.
double bytes_per_body(std::string_view method) {
  if (method == "explicit") return 4.5e3;
  if (method == "imex") return 10.4e3;
  if (method == "cvode") return 37.5e3;
  if (method == "ida") return 30.9e3;
  return 38.5e3;  // arkode
}

double physical_memory_bytes() {
  const long pages = sysconf(_SC_PHYS_PAGES);
  const long page_size = sysconf(_SC_PAGE_SIZE);
  if (pages <= 0 || page_size <= 0) return std::numeric_limits<double>::infinity();
  return static_cast<double>(pages) * static_cast<double>(page_size);
}

std::string gib(double bytes) {
  return fmt::format("{:.3g} GiB", bytes / (1024.0 * 1024.0 * 1024.0));
}

/// Throws at the key that contributes most when the estimate exceeds physical memory.
void check_memory(const TableReader& root, const CaseSpec& spec) {
  struct Part {
    double bytes = 0.0;
    std::function<void(const std::string&)> fail;  // throws at the key that causes the part
  };
  std::vector<Part> parts;
  const double per_body = bytes_per_body(spec.integrator.method);
  double bodies = 0.0;
  for (std::size_t i = 0; i < spec.fibers.size(); ++i) {
    const double n = spec.fibers[i].elements;
    bodies += n;
    parts.push_back({n * per_body, [&root, i](const std::string& problem) {
                       array_element(root, "fibers", i).fail("elements", problem);
                     }});
  }
  bodies += static_cast<double>(spec.spheres.size() + spec.planes.size());
  if (spec.packing) {
    const PackingSpec& p = *spec.packing;
    const double n = static_cast<double>(p.count) * p.elements_per_fiber + 2.0;  // plate, ball
    bodies += n;
    const std::string key = p.count >= p.elements_per_fiber ? "count" : "elements_per_fiber";
    parts.push_back({n * per_body, [&root, key](const std::string& problem) {
                       root.table("packing").fail(key, problem);
                     }});
  }
  // The time series is held in memory (and copied into the final checkpoint): a vector of
  // doubles per sample, t, fiber tips, sphere states, plane forces, energies, recorder columns.
  const double samples = spec.run.duration / spec.run.output_interval + 1.0;
  const double columns = 1.0 + 3.0 * static_cast<double>(spec.fibers.size()) +
                         9.0 * static_cast<double>(spec.spheres.size()) +
                         static_cast<double>(spec.planes.size()) + 7.0 + 4.0;
  parts.push_back({2.0 * samples * (8.0 * columns + 48.0), [&root](const std::string& problem) {
                     root.table("run").fail("output_interval", problem);
                   }});
  if (spec.impact) {  // the impact recorder: three values per layer and sample
    parts.push_back(
        {samples * 3.0 * (8.0 * spec.impact->layers + 32.0),
         [&root](const std::string& problem) { root.table("impact").fail("layers", problem); }});
  }
  double total = 50e6;  // the program, its libraries, the case
  for (const Part& part : parts) total += part.bytes;
  const double available = physical_memory_bytes();
  if (total <= available) return;
  const Part& largest = *std::max_element(
      parts.begin(), parts.end(), [](const Part& a, const Part& b) { return a.bytes < b.bytes; });
  largest.fail(fmt::format(
      "the model would need about {} of memory ({:.3g} bodies at {:.3g} kB each with {}, and "
      "{:.3g} output samples), more than this machine's {} of physical memory",
      gib(total), bodies, per_body / 1e3, spec.integrator.method, samples, gib(available)));
}

CaseSpec read_case(const Context& ctx, const toml::table& document) {
  const TableReader root(ctx, document, "");
  CaseSpec spec;
  spec.source = ctx.source();
  spec.run = read_table(root, "run", read_run);
  spec.integrator = read_table(root, "integrator", [&](const TableReader& r) {
    return read_integrator(r, spec.run.duration);
  });
  spec.materials = read_materials(root);
  const Materials& m = spec.materials;
  const auto with_materials = [&m](auto read) {
    return [&m, read](const TableReader& r) { return read(r, m); };
  };
  spec.fibers = read_array(root, "fibers", with_materials(read_fiber));
  spec.spheres = read_array(root, "spheres", with_materials(read_sphere));
  spec.planes = read_array(root, "planes", with_materials(read_plane));
  spec.cylinders = read_array(root, "cylinders", with_materials(read_cylinder));
  spec.loads = read_array(root, "loads",
                          [&](const TableReader& r) { return read_load(r, spec.fibers.size()); });
  if (root.find("packing"))
    spec.packing = read_table(root, "packing", with_materials(read_packing));
  if (root.find("bed")) spec.bed = read_table(root, "bed", read_bed);
  if (root.find("impact")) spec.impact = read_table(root, "impact", with_materials(read_impact));
  spec.output = read_table(root, "output", read_output);
  root.finish();

  check_unique_names(root, "planes", spec.planes);
  check_unique_names(root, "cylinders", spec.cylinders);
  if (spec.impact) {
    if (!spec.packing && !spec.bed)
      root.fail("impact", "needs a bed: a [packing] section (packed first) or [bed] file");
    if (spec.packing && spec.packing->plate_mass <= 0.0)
      root.fail("packing", "plate_mass: must be > 0 for an [impact] case (the source plate)");
    if (!spec.fibers.empty() || !spec.planes.empty() || !spec.cylinders.empty() ||
        !spec.spheres.empty())
      root.fail("impact",
                "an [impact] case takes its fibers, plates, container and ball from the packing "
                "and [impact]; remove [[fibers]], [[planes]], [[cylinders]] and [[spheres]]");
  }
  check_memory(root, spec);
  return spec;
}

// ---------------------------------------------------------------------------------------------
// Overrides

std::string_view trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t");
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(" \t");
  return s.substr(first, last - first + 1);
}

std::optional<std::size_t> as_index(std::string_view segment) {
  if (segment.empty() ||
      !std::all_of(segment.begin(), segment.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return std::nullopt;
  std::size_t index = 0;
  for (char c : segment) {
    if (index > (std::numeric_limits<std::size_t>::max() - 9) / 10)
      return std::numeric_limits<std::size_t>::max();
    index = index * 10 + static_cast<std::size_t>(c - '0');
  }
  return index;
}

// ---------------------------------------------------------------------------------------------
// Bytes that toml++ 3.3 must not see

/// Where text has a non-ASCII character that toml++ 3.3.0 (Debian 12) would test for Unicode
/// whitespace: its is_non_ascii_horizontal_whitespace() reaches __builtin_unreachable for most
/// code points in U+00A1..U+0499 and near U+3000 and U+FEFF (undefined behaviour; upstream
/// issues marzer/tomlplusplus#190 and #295). It does so outside strings and comments, and after
/// a backslash in a multi-line basic string ("""), where such a character is never valid TOML
/// anyway. Also every control character but tab, line feed and carriage return, which TOML allows
/// nowhere unescaped, and a table header whose key does not start with a key character or a
/// quote (`[`run]`): toml++ 3.3 states as a precondition of parse_key that neither happens
/// (TOML_ASSERT_ASSUME: an assertion where its assertions are on, an optimiser assumption in a
/// clang build without them; found by fuzz_case_parser). Debian's compiled library goes on past
/// them to an error, but the reader does not rely on it. Returns the line (from 1) and the
/// problem of the first such character, or nothing.
std::optional<std::pair<int, std::string_view>> bytes_toml_cannot_take(std::string_view text) {
  enum class In { value, comment, basic, literal, multi_basic, multi_literal } in = In::value;
  int line = 1;
  const auto at = [&](std::size_t i, std::string_view s) { return text.substr(i, s.size()) == s; };
  const std::size_t start = at(0, "\xEF\xBB\xBF") ? 3 : 0;  // a UTF-8 byte-order mark
  // A quote opens a string only where a key or a value starts: at the start of a line or after
  // one of = [ , { . (spaces between). Elsewhere (`-"x"`) toml++ reads it as part of a bare
  // token, testing every character that follows.
  const auto token_starts = [&](std::size_t i) {
    while (i > start && (text[i - 1] == ' ' || text[i - 1] == '\t')) --i;
    return i == start || std::string_view("\n=[,{.").find(text[i - 1]) != std::string_view::npos;
  };
  // A '[' first on its line and outside an array value opens a table header.
  int array_depth = 0;
  bool line_blank = true;
  const auto key_start = [](char k) {
    return std::isalnum(static_cast<unsigned char>(k)) || k == '_' || k == '-' || k == '"' ||
           k == '\'';
  };
  for (std::size_t i = start; i < text.size(); ++i) {
    const char c = text[i];
    const auto byte = static_cast<unsigned char>(c);
    if ((byte < 0x20 && c != '\t' && c != '\n' && c != '\r') || byte == 0x7f)
      return std::pair(line,
                       "a control character (TOML allows only tab, line feed and carriage "
                       "return unescaped)");
    if (c == '\n') {
      ++line;
      line_blank = true;
      if (in == In::comment || in == In::basic || in == In::literal) in = In::value;
      continue;
    }
    switch (in) {
      case In::value:
        if (static_cast<unsigned char>(c) >= 0x80)
          return std::pair(line, "a non-ASCII character outside a string or comment");
        if (c == '[' && line_blank && array_depth == 0) {
          std::size_t k = i + 1;
          if (k < text.size() && text[k] == '[') ++k;
          while (k < text.size() && (text[k] == ' ' || text[k] == '\t')) ++k;
          const auto b = k < text.size() ? static_cast<unsigned char>(text[k]) : 0;
          const bool control = (b < 0x20 && b != '\t' && b != '\n' && b != '\r') || b == 0x7f;
          if (k < text.size() && text[k] != ']' && !key_start(text[k]) &&
              !control)  // (a control character is reported as one, below)
            return std::pair(line,
                             "a table header that does not start with a key (letters, "
                             "digits, _ and -, or a quoted key)");
          i = k - 1;  // the key itself is read on as a value
          line_blank = false;
          break;
        }
        if (c == '[') ++array_depth;
        if (c == ']' && array_depth > 0) --array_depth;
        if (c != ' ' && c != '\t' && c != '\r') line_blank = false;
        if (c == '#') in = In::comment;
        if (c == '"' && token_starts(i))
          in = at(i, "\"\"\"") ? (i += 2, In::multi_basic) : In::basic;
        if (c == '\'' && token_starts(i))
          in = at(i, "\'\'\'") ? (i += 2, In::multi_literal) : In::literal;
        break;
      case In::comment:
        break;
      case In::basic:
        if (c == '\\' && i + 1 < text.size() && text[i + 1] != '\n') ++i;
        if (c == '"') in = In::value;
        break;
      case In::literal:
        if (c == '\'') in = In::value;
        break;
      case In::multi_basic:
        if (c == '\\') {
          std::size_t j = i + 1;  // after a line-ending backslash, whitespace is trimmed
          for (; j < text.size() &&
                 std::string_view(" \t\r\n").find(text[j]) != std::string_view::npos;
               ++j)
            if (text[j] == '\n') ++line;
          if (j < text.size() && static_cast<unsigned char>(text[j]) >= 0x80)
            return std::pair(line,
                             "a non-ASCII character after a backslash in a multi-line string");
          i = j == i + 1 ? j : j - 1;  // an escape: skip the escaped character
        } else if (at(i, "\"\"\"")) {
          while (i + 1 < text.size() && text[i + 1] == '"') ++i;
          in = In::value;
        }
        break;
      case In::multi_literal:
        if (at(i, "\'\'\'")) {
          while (i + 1 < text.size() && text[i + 1] == '\'') ++i;
          in = In::value;
        }
        break;
    }
  }
  return std::nullopt;
}

/// The override's value as a TOML value ("v" in the returned table), else as a string.
toml::table override_value(std::string_view key, std::string_view value) {
  const std::string text = fmt::format("v = {}", value);
  if (!bytes_toml_cannot_take(text)) {
    try {
      toml::table parsed = toml::parse(text, fmt::format("{}{}", kSetPrefix, key));
      if (parsed.size() == 1 && parsed.contains("v")) return parsed;
    } catch (const toml::parse_error&) {
    }
  }
  toml::table as_string;
  as_string.insert("v", std::string(value));
  return as_string;
}

void apply_override(Context& ctx, toml::table& document, std::string_view text) {
  const auto equals = text.find('=');
  if (equals == std::string_view::npos) ctx.fail_override(text, "expected key=value");
  const std::string key(trim(text.substr(0, equals)));
  if (key.empty()) ctx.fail_override(text, "empty key");
  std::vector<std::string> segments;
  for (std::size_t begin = 0;;) {
    const std::size_t dot = key.find('.', begin);
    segments.emplace_back(key.substr(begin, dot - begin));
    if (segments.back().empty()) ctx.fail_override(key, "empty component in key");
    if (dot == std::string::npos) break;
    begin = dot + 1;
  }
  toml::table value = override_value(key, trim(text.substr(equals + 1)));
  ctx.add_override_key(key);

  toml::node* current = &document;
  std::string path;
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const std::string& segment = segments[i];
    const bool last = i + 1 == segments.size();
    const std::string parent = path.empty() ? "the case" : fmt::format("'{}'", path);
    path = join_key(path, segment);
    toml::node* next = nullptr;
    if (auto* table = current->as_table()) {
      next = table->get(segment);
      if (last) {
        value.get("v")->visit([&](auto& v) { table->insert_or_assign(segment, std::move(v)); });
        return;
      }
      if (!next) {
        if (as_index(segments[i + 1]))
          ctx.fail_override(key, fmt::format("there is no array '{}' to index", path));
        next = &table->insert(segment, toml::table{}).first->second;
      }
    } else if (auto* array = current->as_array()) {
      const auto index = as_index(segment);
      if (!index)
        ctx.fail_override(
            key, fmt::format("{} is an array; expected an index, got '{}'", parent, segment));
      if (*index >= array->size())
        ctx.fail_override(key, fmt::format("index {} is past the end of {} ({} elements)", *index,
                                           parent, array->size()));
      if (last) {
        value.get("v")->visit([&](auto& v) {
          array->replace(array->cbegin() + static_cast<std::ptrdiff_t>(*index), std::move(v));
        });
        return;
      }
      next = array->get(*index);
    } else {
      ctx.fail_override(key,
                        fmt::format("{} is {}, not a table or array", parent, type_name(*current)));
    }
    current = next;
  }
}

/// Applies the overrides to the document and reads it.
CaseSpec read_document(const std::string& source_name, toml::table& document,
                       const std::vector<std::string>& overrides,
                       std::vector<std::string>* keys_read) {
  Context ctx(source_name);
  for (const auto& text : overrides) apply_override(ctx, document, text);
  CaseSpec spec = read_case(ctx, document);
  if (keys_read) *keys_read = ctx.keys_read();
  return spec;
}

/// A JSON value as a TOML node: objects as tables, nulls left out (a value derived at run time).
std::optional<toml::table> toml_table_of(const nlohmann::json& object);

std::optional<toml::array> toml_array_of(const nlohmann::json& array) {
  toml::array out;
  for (const auto& v : array) {
    if (v.is_object()) {
      out.push_back(*toml_table_of(v));
    } else if (v.is_array()) {
      out.push_back(*toml_array_of(v));
    } else if (v.is_boolean()) {
      out.push_back(v.get<bool>());
    } else if (v.is_number_integer()) {
      out.push_back(v.get<std::int64_t>());
    } else if (v.is_number()) {
      out.push_back(v.get<double>());
    } else if (v.is_string()) {
      out.push_back(v.get<std::string>());
    } else {
      return std::nullopt;  // null inside an array: not a case value
    }
  }
  return out;
}

std::optional<toml::table> toml_table_of(const nlohmann::json& object) {
  toml::table out;
  for (const auto& [key, v] : object.items()) {
    if (v.is_null()) continue;
    if (v.is_object()) {
      out.insert(key, *toml_table_of(v));
    } else if (v.is_array()) {
      auto array = toml_array_of(v);
      if (!array) return std::nullopt;
      out.insert(key, *std::move(array));
    } else if (v.is_boolean()) {
      out.insert(key, v.get<bool>());
    } else if (v.is_number_unsigned() && v.get<std::uint64_t>() > INT64_MAX) {
      out.insert(key, v.get<double>());  // the reader will say that it is out of range
    } else if (v.is_number_integer()) {
      out.insert(key, v.get<std::int64_t>());
    } else if (v.is_number()) {
      out.insert(key, v.get<double>());
    } else {
      out.insert(key, v.get<std::string>());
    }
  }
  return out;
}

/// The case echoed in a summary.json or checkpoint ("inputs"), as a TOML document.
toml::table json_case_document(const std::string& text, const std::string& path) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw CaseError(fmt::format("{}: not valid JSON: {}", path, e.what()));
  }
  if (!j.is_object() || !j.contains("inputs") || !j["inputs"].is_object())
    throw CaseError(fmt::format(
        "{}: inputs: missing; a JSON case is the summary.json or checkpoint.json of a run, whose "
        "\"inputs\" object is the resolved case",
        path));
  nlohmann::json inputs = j["inputs"];
  inputs.erase("source");
  auto document = toml_table_of(inputs);
  if (!document) throw CaseError(fmt::format("{}: inputs: an array holds a null", path));
  return *std::move(document);
}

}  // namespace

CaseSpec parse_case(std::string_view toml_text, const std::string& source_name,
                    const std::vector<std::string>& overrides,
                    std::vector<std::string>* keys_read) {
  toml::table document;
  if (const auto bad = bytes_toml_cannot_take(toml_text))
    throw CaseError(fmt::format("{}:{}: syntax error: {}", source_name, bad->first, bad->second));
  try {
    document = toml::parse(toml_text, std::string_view(source_name));
  } catch (const toml::parse_error& e) {
    throw CaseError(fmt::format("{}:{}: syntax error: {}", source_name, e.source().begin.line,
                                e.description()));
  }
  return read_document(source_name, document, overrides, keys_read);
}

CaseSpec read_case_file(const std::string& path, const std::vector<std::string>& overrides) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw CaseError(fmt::format("{}: cannot open case file: is a directory", path));
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw CaseError(fmt::format("{}: cannot open case file: {}", path, std::strerror(errno)));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw CaseError(fmt::format("{}: cannot read case file", path));
  if (std::filesystem::path(path).extension() == ".json") {
    toml::table document = json_case_document(text.str(), path);
    return read_document(path, document, overrides, nullptr);
  }
  return parse_case(text.str(), path, overrides);
}

}  // namespace fiberdem
