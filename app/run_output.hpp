#pragma once
/// Result files of a run (README, Outputs): timeseries.csv, summary.json and legacy-VTK frames
/// for ParaView (checkpoint.json: app/checkpoint.hpp).

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/case_spec.hpp"
#include "app/model_builder.hpp"
#include "app/simulation.hpp"

namespace fiberdem {

/// Every SolverStats field, as summary.json's "solver_statistics" object (checkpoints too).
nlohmann::json solver_statistics_json(const SolverStats& s);

void write_timeseries_csv(const std::filesystem::path& file, const SimulationResult& r);
/// `extra`: more top-level keys (an impact run's waves, chain, packing).
void write_summary_json(const std::filesystem::path& file, const CaseSpec& spec,
                        const DemSystem& system, const SimulationResult& r,
                        const nlohmann::json& extra = nlohmann::json::object());

/// Legacy-VTK series for ParaView (ASCII polydata), one file of each kind per output frame
/// (NNNNN = the frame number):
///  - fibers_NNNNN.vtk: one LINE cell per fiber element, from its axis start to its axis end (two
///    points per element; neighbours' points coincide while the joint is unbent). Point data
///    `radius` (m) and `fiber` (index); cell data `fiber`, `element` (index from the fiber's
///    start), `contact_force` (N: the sum of the normal forces of all touching points on the
///    element, 0 without a contact model) and `speed` (m/s, of the element's centre of mass).
///    Tubes: the Tube filter with "Vary Radius: By Absolute Scalar" on `radius`.
///  - spheres_NNNNN.vtk, when there are spheres (the ball): one VERTEX per sphere at its centre,
///    point data `radius` (m), `speed` (m/s) and `contact_force` (N, as for elements). Show them
///    with the Glyph filter, glyph type Sphere, scale array `radius`, scale factor 2 (ParaView's
///    glyph sphere has radius 0.5).
///  - plates_NNNNN.vtk, when there are plates or fixed planes: one POLYGON per plane, a 32-gon
///    disc about the plate body's centre (a fixed plane: its point), in the plane; cell data
///    `plate` (index; legacy VTK has no string data, so plates.txt and the comment in plates.pvd
///    name them) and `normal_force` (N, the sum over the touching points on it).
/// finish() writes, per series, the frames with their times for ParaView's time controls:
/// <series>.vtk.series (ParaView's file-series JSON, >= 5.5: open this one, it works with any
/// reader) and <series>.pvd (a collection: ParaView reads those for XML datasets only, other
/// tools also for legacy ones); plus plates.txt, the names of the plate indices.
///
/// Cost per frame: one ContactModel::contact_forces() and O(bodies + touching points). The
/// writer keeps references: the system and contact model must outlive it.
class VtkWriter {
 public:
  /// Fibers only.
  VtkWriter(std::filesystem::path dir, const DemSystem& system,
            const ContactModel* contacts = nullptr);
  /// The whole scene of `model`, which build_model(spec) made: the sphere radii and the fixed
  /// [[planes]] come from spec (fixed planes are the first contact walls, in spec order).
  /// plate_radius: of the discs, m; 0: the radius of the first [[cylinders]] (the container),
  /// else 0.03 m. Throws std::invalid_argument when spec's spheres or plates are not model's.
  VtkWriter(std::filesystem::path dir, const BuiltModel& model, const CaseSpec& spec,
            double plate_radius = 0.0);
  void write_frame(const State& s, double t, int frame);
  /// A restarted run (app/restart.hpp): copies frames 0 ... times.size() - 1, which the run
  /// before the checkpoint wrote into `from` (its vtk/ folder), and lists them with their times;
  /// returns how many of them were missing there.
  int adopt_frames(const std::filesystem::path& from, const std::vector<double>& times);
  void finish();

 private:
  struct Sphere {
    int body = 0;
    double radius = 0.0;  ///< m
  };
  /// A plate (body >= 0) or a fixed plane (wall >= 0).
  struct Disc {
    std::string name;
    int body = -1;
    int wall = -1;
    Vec3 point = Vec3::Zero();    ///< fixed plane: a point on it, m
    Vec3 normal = Vec3::UnitZ();  ///< unit
  };

  /// Fills the body and wall lookups after spheres_ and discs_ are known.
  void index_bodies();
  void write_fibers(const State& s, double t, int frame,
                    const std::vector<double>& element_force) const;
  void write_spheres(const State& s, double t, int frame,
                     const std::vector<double>& sphere_force) const;
  void write_plates(const State& s, double t, int frame,
                    const std::vector<double>& disc_force) const;
  void write_collection(const std::string& series, const std::string& comment) const;

  std::filesystem::path dir_;
  const DemSystem& system_;
  const ContactModel* contacts_ = nullptr;
  std::vector<Sphere> spheres_;
  std::vector<Disc> discs_;
  double plate_radius_ = 0.03;
  std::size_t element_count_ = 0;
  /// per body: its element cell, sphere or disc index, -1 if none; per wall: its disc or -1
  std::vector<int> element_of_body_, sphere_of_body_, disc_of_body_, disc_of_wall_;
  std::vector<std::pair<double, int>> frames_;  ///< (t, frame number)
};

}  // namespace fiberdem
