#pragma once
/// What an impact run records besides the standard time series (README, Impact study):
///
/// - time-series columns plane.source.force and plane.receiver.force (the normal force of the
///   fibers on the source plate and on the receiver floor: the ball's push on the plate is not
///   in it), ball.force (ball on the source plate) and plate.source.z (m);
/// - per layer and sample (layers.csv): the bed between the floor and the source plate's face
///   at t = 0, z in [floor, floor + H], cut into n equal horizontal layers. In each layer: F_c,
///   the sum of the normal forces of the fiber-fiber touching points whose contact point lies
///   in it; K, the kinetic energy of the fiber elements whose centre of mass lies in it; U, the
///   elastic energy of the bonds whose joint lies in it. Points below the floor or above the
///   top count in the bottom and top layer, so the layer sums are the bed's totals. The
///   increments dF_c, dK, dU are taken against the first sample (t = 0, before the impact);
/// - the force network (fibers and the two plates as nodes, touching fiber pairs with the sum of
///   their normal forces as edges) at the first sample and at the sample where the source force
///   peaks (the first sample attaining the largest relative source force).

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "analysis/force_chain.hpp"
#include "app/model_builder.hpp"

namespace fiberdem {

/// The force network at one sample: nodes are fibers 0 ... n-1, the source plate n and the
/// receiver plate n + 1 (analysis/force_chain.hpp); one contact per touching pair, with the sum
/// of the normal forces of its touching points (N).
struct NetworkSnapshot {
  double t = 0.0;
  ForceNetwork network;
  State state;  ///< the bodies at t
};

class ImpactRecorder {
 public:
  /// model: built from bed_case(..., with_ball = true); floor_z and the state at t = 0 set the
  /// layers.
  ImpactRecorder(const BuiltModel& model, double floor_z, int layers);

  std::vector<std::string> columns() const;
  /// The columns' values at (t, s); also records the layer sums and the force networks.
  std::vector<double> sample(const State& s, double t);

  double height() const { return height_; }  ///< H at t = 0, m
  const NetworkSnapshot& pre_impact() const { return pre_impact_; }
  const NetworkSnapshot& at_source_peak() const { return at_peak_; }

  /// layers.csv: t, layer, z_bottom, z_top, F_c, K, U, dF_c, dK, dU (SI units).
  void write_layers_csv(const std::filesystem::path& file) const;
  /// Largest |sum over layers - total| of F_c, K and U over all samples, relative to the
  /// largest total: the layer bookkeeping's check (round-off).
  double layer_sum_mismatch() const { return mismatch_; }

  /// Everything recorded so far, for a checkpoint (app/checkpoint.hpp), and its restore into a
  /// recorder of the same model: the restored one goes on exactly as this one would. restore()
  /// throws std::runtime_error naming `file` and the entry when `saved` does not fit.
  nlohmann::json save() const;
  void restore(const nlohmann::json& saved, const std::string& file);

 private:
  int layer_of(double z) const;

  const BuiltModel& model_;
  std::vector<int> fiber_of_body_;
  int ball_ = -1, plate_ = -1;
  double floor_z_ = 0.0, height_ = 0.0;
  int layers_ = 20;
  struct Row {
    double t;
    std::vector<double> force, kinetic, potential;
  };
  std::vector<Row> rows_;
  double source0_ = 0.0, source_peak_ = -1.0;
  bool first_ = true;
  double mismatch_ = 0.0;
  NetworkSnapshot pre_impact_, at_peak_;
};

}  // namespace fiberdem
