#pragma once
/// A sweep file (README, Sweeps) expanded into its points: a base case plus, per point, the
/// `--set` overrides that make it. The vocabulary:
///
///   [sweep]   base (case file, relative to the sweep file), dir (default out/<sweep name>),
///             packings (where packings made for the points go, default <dir>/packings; sweeps
///             that name the same folder share packings made from equal inputs),
///             jobs (concurrent runs per rank; 0: cores / threads), threads (per run, 1)
///   [set]     "dotted.key" = value      applied to every point, before the varied keys
///   [[vary]]  "dotted.key" = [v0, v1, ...] | { from = a, to = b, per_decade = n }
///             keys in one [[vary]] table change together (equal lengths); tables are crossed,
///             the first one varying slowest.
///
///   [compare] (read by `fiberdem compare` only) group = a varied key, one comparison per value;
///             reference, check, default = { "varied.key" = value, ... }: the points that are
///             the converged reference, the second reference it must agree with, and the
///             default method whose accuracy is judged.
///
/// Values are TOML values, passed on as `--set key=value` exactly as on the command line.

#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace fiberdem {

/// Error in a sweep file: `<file>:<line>: <key>: <problem>`.
struct SweepError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct SweepValue {
  std::string key;    ///< dotted case key
  std::string toml;   ///< the value as TOML text, e.g. 1e+06 or "cvode"
  std::string label;  ///< the value in a point's name and in sweep.csv, e.g. 1e+06 or cvode
};

struct SweepPoint {
  std::string name;                ///< directory name under <dir>/points, from the varied values
  std::vector<SweepValue> varied;  ///< one per varied key, in the sweep file's order
  /// "key=value" overrides for read_case_file: [set], then the varied ones (no output.dir).
  std::vector<std::string> overrides() const;
  std::vector<std::string> fixed;  ///< [set] as "key=value"
};

/// [compare]: which point plays which part, per value of `group`.
struct CompareSpec {
  std::string group;
  std::vector<std::pair<std::string, std::vector<SweepValue>>> roles;  ///< role -> key values
};

struct SweepPlan {
  std::filesystem::path file;      ///< the sweep file
  std::filesystem::path base;      ///< base case, absolute
  std::filesystem::path dir;       ///< output root, absolute
  std::filesystem::path packings;  ///< packing store, absolute
  int jobs = 0;                    ///< concurrent runs per rank; 0: hardware threads / threads
  int threads = 1;                 ///< OMP_NUM_THREADS of each run
  std::vector<std::string> varied_keys;
  std::vector<SweepPoint> points;
  std::optional<CompareSpec> compare;
};

/// Reads and expands a sweep file; relative `dir` is taken from the working directory, like a
/// case's output.dir. Throws SweepError.
SweepPlan read_sweep_file(const std::filesystem::path& file);

/// Same, from TOML text; `file` names it in messages and anchors `base`.
SweepPlan parse_sweep(std::string_view text, const std::filesystem::path& file);

/// The values of { from, to, per_decade }: from * 10^(k / per_decade) up to to, 12 digits.
std::vector<double> decade_range(double from, double to, int per_decade);

}  // namespace fiberdem
