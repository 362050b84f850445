// Sweep files: expansion (crossed and zipped keys, decade ranges, point names), errors that
// name file, line and key, and the split of points over launcher ranks.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "sweep/sweep_plan.hpp"
#include "sweep/sweep_runner.hpp"

namespace fiberdem {
namespace {

const std::filesystem::path kSweepFile =
    std::filesystem::path(FIBERDEM_SOURCE_DIR) / "cases" / "t.toml";

std::string error_of(std::string_view text) {
  try {
    parse_sweep(text, kSweepFile);
  } catch (const SweepError& e) {
    return e.what();
  }
  return "";
}

TEST(SweepPlan, CrossesTablesAndZipsKeysWithinOne) {
  const SweepPlan plan = parse_sweep(R"(
[sweep]
base = "impact.toml"
dir = "out/x"
[set]
"run.duration" = 1e-3
[[vary]]
"packing.aspect_ratio" = [3, 7]
"packing.count" = [200, 100]
[[vary]]
"run.seed" = [1, 2, 3]
)",
                                     kSweepFile);
  EXPECT_EQ(plan.base, std::filesystem::path(FIBERDEM_SOURCE_DIR) / "cases" / "impact.toml");
  ASSERT_EQ(plan.points.size(), 6u);
  EXPECT_EQ(plan.varied_keys,
            (std::vector<std::string>{"packing.aspect_ratio", "packing.count", "run.seed"}));
  EXPECT_EQ(plan.points[0].name, "aspect_ratio=3_count=200_seed=1");
  EXPECT_EQ(plan.points[2].name, "aspect_ratio=3_count=200_seed=3");
  EXPECT_EQ(plan.points[3].name, "aspect_ratio=7_count=100_seed=1");  // first table slowest
  EXPECT_EQ(plan.points[5].overrides(),
            (std::vector<std::string>{"run.duration=0.001", "packing.aspect_ratio=7",
                                      "packing.count=100", "run.seed=3"}));
}

TEST(SweepPlan, DecadeRangeHitsTheDecadesExactly) {
  const std::vector<double> v = decade_range(10.0, 1e10, 1);
  ASSERT_EQ(v.size(), 10u);
  for (int k = 0; k < 10; ++k) EXPECT_EQ(v[static_cast<std::size_t>(k)], std::pow(10.0, k + 1));
  const std::vector<double> half = decade_range(1.0, 100.0, 2);
  ASSERT_EQ(half.size(), 5u);
  EXPECT_NEAR(half[1], std::sqrt(10.0), 1e-11);
  EXPECT_EQ(half[4], 100.0);
}

TEST(SweepPlan, RangeTableAndStringValuesBecomeOverrides) {
  const SweepPlan plan = parse_sweep(R"(
[sweep]
base = "impact.toml"
[[vary]]
"materials.resin.bond_modulus" = { from = 1e2, to = 1e4, per_decade = 1 }
"integrator.method" = ["explicit", "imex", "cvode"]
)",
                                     kSweepFile);
  ASSERT_EQ(plan.points.size(), 3u);
  EXPECT_EQ(plan.points[1].name, "bond_modulus=1000_method=imex");
  EXPECT_EQ(plan.points[1].overrides(),
            (std::vector<std::string>{"materials.resin.bond_modulus=1000.0",
                                      "integrator.method='imex'"}));
  EXPECT_EQ(plan.dir, std::filesystem::absolute("out/t"));  // default: out/<sweep file stem>
}

TEST(SweepPlan, NamesKeepKeysWithTheSameLastPartApart) {
  const SweepPlan plan = parse_sweep(R"(
[sweep]
base = "impact.toml"
[[vary]]
"materials.resin.friction" = [0.1]
"materials.steel.friction" = [0.5]
)",
                                     kSweepFile);
  EXPECT_EQ(plan.points.at(0).name, "resin.friction=0.1_steel.friction=0.5");
}

TEST(SweepPlan, ErrorsNameFileLineAndKey) {
  const std::string file = kSweepFile.string();
  EXPECT_EQ(
      error_of("[sweep]\nbase = \"impact.toml\"\n[[vary]]\n\"a.b\" = [1, 2]\n\"a.c\" = [1]\n"),
      file + ":5: vary.\"a.c\": 1 values, but a.b has 2: keys in one [[vary]] change together");
  EXPECT_EQ(error_of("[sweep]\nbase = \"impact.toml\"\nthreds = 2\n"),
            file + ":3: sweep.threds: unknown key (base, dir, packings, jobs, threads)");
  EXPECT_EQ(error_of("[sweep]\nbase = \"nothere.toml\"\n")
                .rfind(file + ":2: sweep.base: no such case file", 0),
            0u);
  EXPECT_EQ(error_of("[sweep]\nbase = \"impact.toml\"\n[[vary]]\n\"x\" = { from = 1.0, to = 10.0, "
                     "per_decade = 0.5 }\n"),
            file + ":4: x.per_decade: expected an integer");
  EXPECT_EQ(error_of("[sweep]\nbase = \"impact.toml\"\n[set]\n\"run.seed\" = "
                     "1\n[[vary]]\n\"run.seed\" = [2]\n"),
            file + ":6: vary.\"run.seed\": set or varied twice");
  EXPECT_EQ(error_of("[sweep]\nbase = \"impact.toml\"\n[[vary]]\n\"run.seed\" = [2, 2]\n"),
            file + ": vary: two points are both named seed=2 (a value repeats)");
  EXPECT_EQ(
      error_of("[sweep]\nbase = \"impact.toml\"\n[set]\n\"output.dir\" = \"x\"\n"),
      file +
          ":4: set.\"output.dir\": the sweep sets each point's output.dir; set sweep.dir instead");
  EXPECT_EQ(error_of("base = 1\n"), file + ":1: base: unknown table (sweep, set, vary, compare)");
  EXPECT_NE(error_of("[sweep\n").find(file + ":1:"), std::string::npos);
}

TEST(SweepRanks, EveryPointOnExactlyOneRankAndPackingsStayTogether) {
  std::vector<PointTask> tasks(9);
  const char* ids[] = {"a", "a", "a", "", "", "b", "b", "", "c"};
  for (std::size_t i = 0; i < tasks.size(); ++i) tasks[i].packing_id = ids[i];
  for (int size = 1; size <= 4; ++size) {
    std::vector<int> owner(tasks.size(), -1);
    for (int r = 0; r < size; ++r)
      for (const std::size_t i : assign_ranks(tasks, {r, size})) {
        EXPECT_EQ(owner[i], -1) << "point " << i << " on two ranks";
        owner[i] = r;
      }
    for (std::size_t i = 0; i < tasks.size(); ++i) {
      EXPECT_GE(owner[i], 0) << "point " << i << " on no rank, size " << size;
      for (std::size_t j = 0; j < tasks.size(); ++j)
        if (!tasks[i].packing_id.empty() && tasks[i].packing_id == tasks[j].packing_id) {
          EXPECT_EQ(owner[i], owner[j]) << "packing " << tasks[i].packing_id << " split";
        }
    }
    if (size == 2) {  // loads 5 and 4: the three "a" points and their packing on one rank
      const auto r0 = assign_ranks(tasks, {0, 2}).size(), r1 = assign_ranks(tasks, {1, 2}).size();
      EXPECT_EQ(std::max(r0, r1) - std::min(r0, r1), 1u);
    }
  }
}

}  // namespace
}  // namespace fiberdem
