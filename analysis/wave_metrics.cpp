#include "analysis/wave_metrics.hpp"

#include <fmt/format.h>

#include <limits>

#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string_view>
#include <vector>

namespace fiberdem {
namespace {

void check_finite(std::span<const double> x, std::string_view name) {
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!std::isfinite(x[i])) {
      throw std::invalid_argument(
          fmt::format("wave metrics: {} sample {} is not finite ({})", name, i, x[i]));
    }
  }
}

std::vector<double> relative(std::span<const double> x) {
  std::vector<double> r(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) r[i] = x[i] - x[0];
  return r;
}

/// Index of the first sample attaining the global maximum.
std::size_t first_max(const std::vector<double>& x) {
  std::size_t k = 0;
  for (std::size_t i = 1; i < x.size(); ++i)
    if (x[i] > x[k]) k = i;
  return k;
}

/// First time x reaches level (> 0 = x[0]), interpolated linearly between the last sample below
/// and the first at or above it.
double first_crossing(std::span<const double> t, const std::vector<double>& x, double level,
                      std::string_view name) {
  for (std::size_t k = 1; k < x.size(); ++k) {
    if (x[k] >= level) {
      const double s = (level - x[k - 1]) / (x[k] - x[k - 1]);
      return t[k - 1] + s * (t[k] - t[k - 1]);
    }
  }
  throw std::invalid_argument(
      fmt::format("wave metrics: the {} force never reaches the arrival level {:.6g} N "
                  "(its peak above baseline is {:.6g} N)",
                  name, level, x[first_max(x)]));
}

}  // namespace

WaveMetrics wave_metrics(std::span<const double> t, std::span<const double> source,
                         std::span<const double> receiver, double H, double threshold_fraction) {
  if (t.size() < 2) {
    throw std::invalid_argument(
        fmt::format("wave metrics: need at least 2 samples, got {}", t.size()));
  }
  if (source.size() != t.size() || receiver.size() != t.size()) {
    throw std::invalid_argument(
        fmt::format("wave metrics: sample counts differ (time {}, source {}, receiver {})",
                    t.size(), source.size(), receiver.size()));
  }
  check_finite(t, "time");
  check_finite(source, "source force");
  check_finite(receiver, "receiver force");
  for (std::size_t i = 1; i < t.size(); ++i) {
    if (!(t[i] > t[i - 1])) {
      throw std::invalid_argument(fmt::format(
          "wave metrics: time is not strictly increasing at sample {} ({} s after {} s)", i, t[i],
          t[i - 1]));
    }
  }
  if (!(H > 0) || !std::isfinite(H)) {
    throw std::invalid_argument(
        fmt::format("wave metrics: plate distance H must be positive and finite, got {} m", H));
  }
  if (!(threshold_fraction > 0 && threshold_fraction <= 1)) {
    throw std::invalid_argument(fmt::format(
        "wave metrics: threshold fraction must be in (0, 1], got {}", threshold_fraction));
  }

  const std::vector<double> fs = relative(source);
  const std::vector<double> fr = relative(receiver);
  const std::size_t ks = first_max(fs);
  const std::size_t kr = first_max(fr);

  WaveMetrics m;
  m.H = H;
  m.F_S_peak = fs[ks];
  m.F_R_peak = fr[kr];
  m.t_S_peak = t[ks];
  m.t_R_peak = t[kr];
  if (!(m.F_R_peak > 0)) {
    throw std::invalid_argument(fmt::format(
        "wave metrics: no receiver signal (peak above the first sample is {:.6g} N)", m.F_R_peak));
  }
  const double level = threshold_fraction * m.F_R_peak;
  m.t_S = first_crossing(t, fs, level, "source");
  m.t_R = first_crossing(t, fr, level, "receiver");
  // A speed whose two times are out of order is undefined (NaN, with the reason); the peaks,
  // arrival times and alpha stand regardless.
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  m.v_w = m.t_R > m.t_S ? H / (m.t_R - m.t_S) : nan;
  if (!(m.t_R > m.t_S))
    m.undefined.push_back(fmt::format(
        "receiver arrival t_R = {:.9g} s is not after source arrival t_S = {:.9g} s; v_w is "
        "undefined",
        m.t_R, m.t_S));
  m.v_pk = m.t_R_peak > m.t_S_peak ? H / (m.t_R_peak - m.t_S_peak) : nan;
  if (!(m.t_R_peak > m.t_S_peak))
    m.undefined.push_back(
        fmt::format("receiver peak time t_R_peak = {:.9g} s is not after source peak time "
                    "t_S_peak = {:.9g} s; v_pk is undefined",
                    m.t_R_peak, m.t_S_peak));
  m.alpha = (m.F_S_peak - m.F_R_peak) / m.F_S_peak;
  return m;
}

nlohmann::json to_json(const WaveMetrics& m) {
  const auto number = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nullptr; };
  return {{"t_S", number(m.t_S)},
          {"t_R", number(m.t_R)},
          {"t_S_peak", number(m.t_S_peak)},
          {"t_R_peak", number(m.t_R_peak)},
          {"F_S_peak", number(m.F_S_peak)},
          {"F_R_peak", number(m.F_R_peak)},
          {"H", number(m.H)},
          {"v_w", number(m.v_w)},
          {"v_pk", number(m.v_pk)},
          {"alpha", number(m.alpha)},
          {"undefined", m.undefined}};
}

}  // namespace fiberdem
