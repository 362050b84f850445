#pragma once
/// Wave-crossing metrics of one impact (Wang et al., "Dispersive wave propagation in disordered
/// flexible fibers"): from the force records of the source load cell (hit by the ball, on top of
/// the bed) and of the receiver load cell (under the bed), the arrival times, the wave speeds and
/// the attenuation of the peak force.
///
/// Definitions, all on forces taken relative to their first sample (the record must start
/// before the impact, so the first sample is the load cell's baseline):
///  - F_S_peak, F_R_peak: the GLOBAL maximum of the relative source / receiver force over the
///    whole record; t_S_peak, t_R_peak: the time of the first sample attaining it (no
///    interpolation). A later, smaller source pulse (the post-shock expansion) therefore does
///    not move the peak; a later pulse that is larger would, by this definition.
///  - t_S, t_R: the FIRST time the relative source / receiver force reaches
///    threshold_fraction * F_R_peak. Both use the RECEIVER's peak, so that the same force level
///    is timed at both ends. Linear interpolation between sample k-1 (below the level) and
///    sample k (at or above it). Being the first crossing, it is not moved by later pulses.
///  - v_w = H / (t_R - t_S), v_pk = H / (t_R_peak - t_S_peak), alpha = (F_S_peak - F_R_peak) /
///    F_S_peak, with H the distance between the plates at impact.
///
/// Units: SI throughout (s, N, m, m/s); alpha is dimensionless.

#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <vector>

namespace fiberdem {

struct WaveMetrics {
  double t_S = 0;       ///< source arrival (first crossing of the level), s
  double t_R = 0;       ///< receiver arrival (first crossing of the level), s
  double t_S_peak = 0;  ///< time of the source peak, s
  double t_R_peak = 0;  ///< time of the receiver peak, s
  double F_S_peak = 0;  ///< source peak force above baseline, N
  double F_R_peak = 0;  ///< receiver peak force above baseline, N
  double H = 0;         ///< plate distance at impact, m
  double v_w = 0;       ///< wave-front speed H / (t_R - t_S), m/s
  double v_pk = 0;      ///< peak speed H / (t_R_peak - t_S_peak), m/s
  double alpha = 0;     ///< peak attenuation (F_S_peak - F_R_peak) / F_S_peak
  /// Why v_w or v_pk is NaN: one message per undefined speed, naming the two times.
  std::vector<std::string> undefined;
};

/// Computes the metrics above from samples t[i], source[i], receiver[i] (s, N, N; equal sizes).
/// threshold_fraction (0 < f <= 1) sets the arrival level f * F_R_peak.
/// Throws std::invalid_argument, with a message naming the cause, for: fewer than 2 samples,
/// unequal sizes, time not strictly increasing, a non-finite value, H <= 0 (or non-finite), a
/// bad threshold_fraction, a receiver peak <= 0 (no signal), a record that never reaches the
/// level (naming the signal and the level). t_R <= t_S or t_R_peak <= t_S_peak (in a bed only
/// a few fibers high, or a record that ends before the peaks) leave v_w or v_pk NaN, with the
/// reason in `undefined`; the other metrics stand.
WaveMetrics wave_metrics(std::span<const double> t, std::span<const double> source,
                         std::span<const double> receiver, double H,
                         double threshold_fraction = 0.2);

/// One JSON object with exactly the keys t_S, t_R, t_S_peak, t_R_peak, F_S_peak, F_R_peak, H,
/// v_w, v_pk, alpha (SI units as above; null for NaN) and undefined (the reasons, a list).
nlohmann::json to_json(const WaveMetrics& m);

}  // namespace fiberdem
