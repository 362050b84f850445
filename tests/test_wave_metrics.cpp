// Wave metrics (analysis/wave_metrics.hpp) on synthetic load-cell records with known answers,
// the CSV reader behind `fiberdem waves`, and the command itself.
#include "analysis/wave_metrics.hpp"

#include <gtest/gtest.h>

#include <fmt/format.h>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <numbers>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "analysis/csv_table.hpp"
#include "analysis/waves_command.hpp"

namespace fiberdem {
namespace {

using std::numbers::pi;
using V = std::vector<double>;

/// A half-sine pulse of peak amplitude a starting at t0, lasting duration.
double half_sine(double t, double t0, double duration, double a) {
  if (t < t0 || t > t0 + duration) return 0.0;
  return a * std::sin(pi * (t - t0) / duration);
}

/// Exact first time a half-sine of peak a reaches level (< a).
double half_sine_crossing(double t0, double duration, double a, double level) {
  return t0 + duration / pi * std::asin(level / a);
}

/// Source = 3 N baseline + half-sine of 10 N at 0.5 ms; receiver = -1.5 N baseline + 4 N
/// half-sine at 2 ms; both 1 ms long; sampled every 50 us (coarse: 20 samples per pulse), so
/// linear interpolation of the arrival matters. Optionally a later, smaller source pulse.
struct Record {
  static constexpr double T = 1e-3, dt = 5e-5, t0_s = 0.5e-3, t0_r = 2.0e-3;
  static constexpr double a_s = 10.0, a_r = 4.0, base_s = 3.0, base_r = -1.5, H = 0.03;
  std::vector<double> t, source, receiver;

  explicit Record(bool second_source_pulse = false) {
    for (int k = 0; k <= 120; ++k) {
      const double tk = k * dt;
      t.push_back(tk);
      double s = base_s + half_sine(tk, t0_s, T, a_s);
      if (second_source_pulse) s += half_sine(tk, 4.0e-3, T, 0.5 * a_s);
      source.push_back(s);
      receiver.push_back(base_r + half_sine(tk, t0_r, T, a_r));
    }
  }
  WaveMetrics metrics() const { return wave_metrics(t, source, receiver, H); }
};

/// Upper bound on how late linear interpolation puts the crossing of a half-sine (concave on
/// its rise, so the chord lies below it and the interpolated crossing is late): the chord's
/// value error is at most dt^2/8 max|f''| = dt^2/8 a (pi/T)^2, and the slope between the exact
/// crossing and the next sample is at least f'(t_exact + dt).
double interpolation_bound(double t0, double a, double t_exact) {
  const double w = pi / Record::T;
  const double value_error = Record::dt * Record::dt / 8 * a * w * w;
  const double min_slope = a * w * std::cos(w * (t_exact + Record::dt - t0));
  return value_error / min_slope;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no std::invalid_argument thrown)";
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

TEST(WaveMetrics, HalfSinePulsesMatchAnalyticArrivalsPeaksAndAttenuation) {
  const Record r;
  const WaveMetrics m = r.metrics();
  const double level = 0.2 * Record::a_r;  // both arrivals use the receiver's peak
  const double t_s = half_sine_crossing(Record::t0_s, Record::T, Record::a_s, level);
  const double t_r = half_sine_crossing(Record::t0_r, Record::T, Record::a_r, level);
  const double bound_s = interpolation_bound(Record::t0_s, Record::a_s, t_s);
  const double bound_r = interpolation_bound(Record::t0_r, Record::a_r, t_r);

  // Interpolation matters: snapping to the first sample above the level would be off by far
  // more than the interpolation bound.
  ASSERT_LT(bound_s, 0.05 * Record::dt);
  ASSERT_LT(bound_r, 0.05 * Record::dt);
  EXPECT_GT(std::ceil(t_s / Record::dt) * Record::dt - t_s, 10 * bound_s);
  EXPECT_GT(std::ceil(t_r / Record::dt) * Record::dt - t_r, 10 * bound_r);

  constexpr double eps = 1e-15;  // round-off in the sample times
  EXPECT_GE(m.t_S - t_s, -eps);
  EXPECT_LE(m.t_S - t_s, bound_s);
  EXPECT_GE(m.t_R - t_r, -eps);
  EXPECT_LE(m.t_R - t_r, bound_r);

  // Peaks fall on samples (1.0 ms and 2.5 ms); baselines are removed.
  EXPECT_NEAR(m.t_S_peak, 1.0e-3, 1e-15);
  EXPECT_NEAR(m.t_R_peak, 2.5e-3, 1e-15);
  EXPECT_NEAR(m.F_S_peak, Record::a_s, 1e-12);
  EXPECT_NEAR(m.F_R_peak, Record::a_r, 1e-12);
  EXPECT_EQ(m.H, Record::H);

  const double v_w = Record::H / (t_r - t_s);
  const double dv_w = v_w * (bound_s + bound_r) / (t_r - t_s) * 1.01;
  EXPECT_NEAR(m.v_w, v_w, dv_w);
  EXPECT_DOUBLE_EQ(m.v_w, Record::H / (m.t_R - m.t_S));
  EXPECT_NEAR(m.v_pk, 20.0, 1e-9);   // 0.03 m / 1.5 ms
  EXPECT_NEAR(m.alpha, 0.6, 1e-12);  // (10 - 4) / 10
}

TEST(WaveMetrics, LaterSmallerSourcePulseChangesNothing) {
  const WaveMetrics a = Record(false).metrics();
  const WaveMetrics b = Record(true).metrics();
  EXPECT_EQ(a.t_S, b.t_S);
  EXPECT_EQ(a.t_R, b.t_R);
  EXPECT_EQ(a.t_S_peak, b.t_S_peak);
  EXPECT_EQ(a.t_R_peak, b.t_R_peak);
  EXPECT_EQ(a.F_S_peak, b.F_S_peak);
  EXPECT_EQ(a.F_R_peak, b.F_R_peak);
  EXPECT_EQ(a.v_w, b.v_w);
  EXPECT_EQ(a.v_pk, b.v_pk);
  EXPECT_EQ(a.alpha, b.alpha);
}

TEST(WaveMetrics, HandComputedSamplesPlateauPeakTakesFirstSample) {
  const std::vector<double> t = {0, 1, 2, 3, 4, 5};
  const std::vector<double> s = {7, 8, 10, 10, 9, 7};  // peak 3 on a plateau at t = 2, 3
  const std::vector<double> r = {1, 1, 1, 2, 3, 2};    // peak 2 at t = 4; level 0.4
  const WaveMetrics m = wave_metrics(t, s, r, 2.0);
  EXPECT_DOUBLE_EQ(m.F_S_peak, 3.0);
  EXPECT_DOUBLE_EQ(m.F_R_peak, 2.0);
  EXPECT_DOUBLE_EQ(m.t_S_peak, 2.0);
  EXPECT_DOUBLE_EQ(m.t_R_peak, 4.0);
  EXPECT_DOUBLE_EQ(m.t_S, 0.4);
  EXPECT_DOUBLE_EQ(m.t_R, 2.4);
  EXPECT_DOUBLE_EQ(m.v_w, 1.0);
  EXPECT_DOUBLE_EQ(m.v_pk, 1.0);
  EXPECT_DOUBLE_EQ(m.alpha, 1.0 / 3.0);
}

TEST(WaveMetrics, JsonHasExactlyTheDocumentedKeys) {
  const WaveMetrics m = Record().metrics();
  const nlohmann::json j = to_json(m);
  std::set<std::string> keys;
  for (const auto& [key, value] : j.items()) keys.insert(key);
  EXPECT_EQ(keys, (std::set<std::string>{"t_S", "t_R", "t_S_peak", "t_R_peak", "F_S_peak",
                                         "F_R_peak", "H", "v_w", "v_pk", "alpha", "undefined"}));
  EXPECT_EQ(j["v_w"].get<double>(), m.v_w);
  EXPECT_EQ(j["alpha"].get<double>(), m.alpha);
}

TEST(WaveMetrics, RejectsBadRecordsWithClearMessages) {
  const std::vector<double> t = {0, 1, 2, 3};
  const std::vector<double> s = {0, 5, 1, 0};
  const std::vector<double> r = {0, 0, 2, 0};
  EXPECT_TRUE(contains(error_of([] {
                         const std::vector<double> one = {0};
                         wave_metrics(one, one, one, 1);
                       }),
                       "at least 2 samples"));
  EXPECT_TRUE(contains(error_of([&] { wave_metrics(t, s, V{0, 0, 2}, 1); }), "sample counts"));
  EXPECT_TRUE(contains(error_of([&] {
                         wave_metrics(V{0, 1, 1, 3}, s, r, 1);
                       }),
                       "not strictly increasing at sample 2"));
  EXPECT_TRUE(contains(error_of([&] {
                         wave_metrics(V{0, 2, 1, 3}, s, r, 1);
                       }),
                       "not strictly increasing"));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(contains(error_of([&] {
                         wave_metrics(t, s, V{0, nan, 2, 0}, 1);
                       }),
                       "receiver force sample 1 is not finite"));
  EXPECT_TRUE(contains(error_of([&] { wave_metrics(t, s, r, 0); }), "H must be positive"));
  EXPECT_TRUE(contains(error_of([&] { wave_metrics(t, s, r, -0.03); }), "H must be positive"));
  EXPECT_TRUE(contains(error_of([&] {
                         wave_metrics(t, s, V{2, 2, 2, 2}, 1);
                       }),
                       "no receiver signal"));
  EXPECT_TRUE(contains(error_of([&] {
                         wave_metrics(t, s, V{2, 1, 0, 1}, 1);
                       }),
                       "no receiver signal"));
  EXPECT_TRUE(contains(error_of([&] { wave_metrics(t, s, r, 1, 0); }), "threshold fraction"));
}

TEST(WaveMetrics, SourceNeverReachingTheLevelNamesSignalAndLevel) {
  const std::vector<double> t = {0, 1, 2, 3};
  const std::vector<double> s = {1, 1.3, 1, 1};  // peak 0.3 N < level 0.2 * 4 N
  const std::vector<double> r = {0, 0, 4, 0};
  const std::string what = error_of([&] { wave_metrics(t, s, r, 1); });
  EXPECT_TRUE(contains(what, "source force never reaches the arrival level 0.8 N")) << what;
}

TEST(WaveMetrics, ReceiverBeforeSourceLeavesVwUndefinedAndNamesTheTimes) {
  const Record rec;
  // Swapped roles: the "receiver" pulse comes first.
  const WaveMetrics m = wave_metrics(rec.t, rec.receiver, rec.source, Record::H);
  EXPECT_TRUE(std::isnan(m.v_w));
  EXPECT_TRUE(std::isnan(m.v_pk));
  ASSERT_EQ(m.undefined.size(), 2u);
  EXPECT_TRUE(contains(m.undefined[0], "t_R =") && contains(m.undefined[0], "t_S =") &&
              contains(m.undefined[0], "v_w is undefined"))
      << m.undefined[0];
  EXPECT_TRUE(std::isfinite(m.alpha));
  const nlohmann::json j = to_json(m);
  EXPECT_TRUE(j.at("v_w").is_null());
  EXPECT_EQ(j.at("undefined").size(), 2u);
}

TEST(WaveMetrics, ReceiverPeakBeforeSourcePeakLeavesOnlyVpkUndefined) {
  const std::vector<double> t = {0, 1, 2, 3, 4, 5, 6};
  const std::vector<double> s = {0, 1, 1, 1, 1, 5, 0};  // arrives at 0.4, peaks at 5
  const std::vector<double> r = {0, 0, 2, 0, 0, 0, 0};  // arrives at 1.2, peaks at 2
  const WaveMetrics m = wave_metrics(t, s, r, 1);
  EXPECT_TRUE(std::isnan(m.v_pk));
  EXPECT_NEAR(m.v_w, 1.0 / (1.2 - 0.4), 1e-12);
  EXPECT_NEAR(m.alpha, (5.0 - 2.0) / 5.0, 1e-12);
  ASSERT_EQ(m.undefined.size(), 1u);
  EXPECT_TRUE(contains(m.undefined[0], "t_R_peak = 2 s") &&
              contains(m.undefined[0], "t_S_peak = 5 s") &&
              contains(m.undefined[0], "v_pk is undefined"))
      << m.undefined[0];
}

/// A fresh folder under the system temp directory per test, removed afterwards.
class TempDir : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = std::filesystem::temp_directory_path() /
           fmt::format("fiberdem_{}_{}", info->test_suite_name(), info->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& text) const {
    const std::filesystem::path p = dir_ / name;
    std::ofstream(p) << text;
    return p.string();
  }

  std::filesystem::path dir_;
};

std::string csv_error(const std::string& file) {
  try {
    CsvTable::read(file);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "(no std::runtime_error thrown)";
}

using CsvTableTest = TempDir;

TEST_F(CsvTableTest, ReadsCommentsWhitespaceAndCrLf) {
  const std::string file = write("a.csv",
                                 "# written by a test\n"
                                 "\n"
                                 "#another comment\n"
                                 " t , x,y \r\n"
                                 "0, 1.5 ,-2e-3\r\n"
                                 "\n"
                                 "1e-3,+4,  nan\n");
  const CsvTable table = CsvTable::read(file);
  EXPECT_EQ(table.names(), (std::vector<std::string>{"t", "x", "y"}));
  ASSERT_EQ(table.rows(), 2u);
  EXPECT_EQ(table.column("t"), (std::vector<double>{0, 1e-3}));
  EXPECT_EQ(table.column("x"), (std::vector<double>{1.5, 4}));
  EXPECT_EQ(table.column("y")[0], -2e-3);
  EXPECT_TRUE(std::isnan(table.column("y")[1]));
  EXPECT_TRUE(table.has_column("x"));
  EXPECT_FALSE(table.has_column("z"));
}

TEST_F(CsvTableTest, MissingColumnNamesFileColumnAndAvailableOnes) {
  const std::string file = write("a.csv", "t,plane.source.force\n0,1\n");
  const CsvTable table = CsvTable::read(file);
  try {
    table.column("plane.receiver.force");
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_TRUE(contains(what, file)) << what;
    EXPECT_TRUE(contains(what, "no column 'plane.receiver.force'")) << what;
    EXPECT_TRUE(contains(what, "available: t, plane.source.force")) << what;
  }
}

TEST_F(CsvTableTest, MalformedNumberNamesFileLineAndColumn) {
  const std::string file = write("a.csv", "# c\nt,x\n0,1\n1,1.2.3\n");
  const std::string what = csv_error(file);
  EXPECT_TRUE(contains(what, file + ":4: column 2 ('x'): malformed number '1.2.3'")) << what;
  EXPECT_TRUE(contains(csv_error(write("b.csv", "t,x\n0,\n")), "malformed number ''"));
  EXPECT_TRUE(contains(csv_error(write("c.csv", "t,x\n0,1 2\n")), "malformed number '1 2'"));
}

TEST_F(CsvTableTest, StructuralErrorsNameTheFile) {
  const std::string rows = write("rows.csv", "t,x\n0,1\n1,2,3\n");
  EXPECT_TRUE(contains(csv_error(rows), rows + ":3: 3 fields, but the header has 2 columns"));
  const std::string empty = write("empty.csv", "# only a comment\n\n");
  EXPECT_TRUE(contains(csv_error(empty), empty + ": no header line"));
  const std::string dup = write("dup.csv", "t,x,t\n");
  EXPECT_TRUE(contains(csv_error(dup), dup + ":1: duplicate column name 't'"));
  const std::string blank = write("blank.csv", "t,,x\n");
  EXPECT_TRUE(contains(csv_error(blank), "empty column name"));
  const std::string missing = (dir_ / "missing.csv").string();
  EXPECT_TRUE(contains(csv_error(missing), missing + ": cannot open CSV file"));
}

using WavesCommandTest = TempDir;

std::string record_csv(const Record& r, const std::string& header) {
  std::string text = "# synthetic impact\n" + header + "\n";
  for (std::size_t i = 0; i < r.t.size(); ++i) {
    text += fmt::format("{:.17g},{:.17g},{:.17g},{:.17g}\n", r.t[i], 0.1 * i, r.source[i],
                        r.receiver[i]);
  }
  return text;
}

TEST_F(WavesCommandTest, PrintsOneJsonObjectMatchingTheMetrics) {
  const Record r(true);
  WavesOptions options;
  options.file = write("run.csv", record_csv(r, "t,other,plane.source.force,plane.receiver.force"));
  options.height = Record::H;
  testing::internal::CaptureStdout();
  const int rc = waves_command(options);
  const std::string out = testing::internal::GetCapturedStdout();
  ASSERT_EQ(rc, 0) << out;
  const nlohmann::json j = nlohmann::json::parse(out);  // throws unless exactly one JSON value
  ASSERT_TRUE(j.is_object());
  EXPECT_EQ(j, to_json(r.metrics()));
}

TEST_F(WavesCommandTest, CustomColumnNames) {
  const Record r;
  WavesOptions options;
  options.file = write("run.csv", record_csv(r, "time,other,top,bottom"));
  options.height = Record::H;
  options.time = "time";
  options.source = "top";
  options.receiver = "bottom";
  testing::internal::CaptureStdout();
  const int rc = waves_command(options);
  const std::string out = testing::internal::GetCapturedStdout();
  ASSERT_EQ(rc, 0) << out;
  EXPECT_EQ(nlohmann::json::parse(out), to_json(r.metrics()));
}

TEST_F(WavesCommandTest, ErrorsGoToStderrWithExitCode1) {
  const auto run = [](const WavesOptions& options, std::string& err) {
    testing::internal::CaptureStdout();
    testing::internal::CaptureStderr();
    const int rc = waves_command(options);
    err = testing::internal::GetCapturedStderr();
    EXPECT_EQ(testing::internal::GetCapturedStdout(), "");
    return rc;
  };
  std::string err;
  WavesOptions missing_file;
  missing_file.file = (dir_ / "nope.csv").string();
  missing_file.height = 0.03;
  EXPECT_EQ(run(missing_file, err), 1);
  EXPECT_EQ(err, "fiberdem: error: " + missing_file.file + ": cannot open CSV file\n");

  WavesOptions missing_column;
  missing_column.file = write("run.csv", record_csv(Record(), "t,other,plane.source.force,x"));
  missing_column.height = 0.03;
  EXPECT_EQ(run(missing_column, err), 1);
  EXPECT_TRUE(contains(
      err, "fiberdem: error: " + missing_column.file + ": no column 'plane.receiver.force'"))
      << err;

  WavesOptions no_height;
  no_height.file = write("ok.csv", record_csv(Record(),
                                              "t,o,plane.source.force,"
                                              "plane.receiver.force"));
  EXPECT_EQ(run(no_height, err), 1);
  EXPECT_TRUE(contains(err, no_height.file + ": wave metrics: plate distance H")) << err;
}

}  // namespace
}  // namespace fiberdem
