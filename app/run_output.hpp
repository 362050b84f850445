#pragma once
/// Result files of a run (README, Outputs): timeseries.csv, summary.json, checkpoint.json (state at
/// the last time reached, for failures and later restarts) and legacy-VTK frames for ParaView.

#include <filesystem>

#include <nlohmann/json.hpp>

#include "app/case_spec.hpp"
#include "app/simulation.hpp"

namespace fiberdem {

/// Every SolverStats counter, as summary.json's "solver_statistics" object.
nlohmann::json solver_statistics_json(const SolverStats& s);

void write_timeseries_csv(const std::filesystem::path& file, const SimulationResult& r);
/// `extra`: more top-level keys (an impact run's waves, chain, packing).
void write_summary_json(const std::filesystem::path& file, const CaseSpec& spec,
                        const DemSystem& system, const SimulationResult& r,
                        const nlohmann::json& extra = nlohmann::json::object());
void write_checkpoint_json(const std::filesystem::path& file, const SimulationResult& r);

/// One VTK polydata file per output frame (fibers as polylines through the joints, with the
/// radius as point data) and a ParaView collection `fibers.pvd` listing them with their times.
class VtkWriter {
 public:
  VtkWriter(std::filesystem::path dir, const DemSystem& system);
  void write_frame(const State& s, double t, int frame);
  void finish();

 private:
  std::filesystem::path dir_;
  const DemSystem& system_;
  std::vector<std::pair<double, std::string>> frames_;
};

}  // namespace fiberdem
