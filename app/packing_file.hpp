#pragma once
/// A settled fiber bed, as `fiberdem pack` writes it and a run starts from it (README, Packing
/// files): the fibers' rest geometry, the pose and velocity of every element (bent fibers stay
/// bent), the source plate, the contact history (tangential springs) and the packing report.
///
/// File format (JSON, "format": "fiberdem-packing", "version": 1):
///   inputs     what the bed was made from (the [packing] table, the fiber and wall materials,
///              gravity, seed, integrator): a run from the file checks them against its case
///   time       s, simulated settling time (both stages)
///   container  {radius, floor_z}: the container wall and the receiver plate (z = floor_z)
///   fibers     [{start, end, radius, elements, bodies: [[x, y, z, qw, qx, qy, qz, vx, vy, vz,
///              wx, wy, wz], ...]}]: the straight rest axis (cap centre to cap centre) and the
///              state of each element (SI units, unit quaternions body -> world)
///   plate      {mass, z, vz} of the source plate (its lower face at z), or null
///   contacts   [{a, b, slot, xi, sliding, v_rel, spin, t}]: the committed history of every
///              touching point; bodies are numbered fiber by fiber, element by element, then the
///              plate; b < 0 is a wall, -1 the receiver floor and -2 the container; t relative to
///              the end of settling (<= 0)
///   report     the packing report (app/packing_metrics.hpp)
/// Numbers are written with round-trip precision, so a run that starts from a packing starts
/// from exactly the settled state.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "contact/contact_model.hpp"
#include "model/state.hpp"

namespace fiberdem {

/// Pose and velocity of one rigid body.
struct BodyState {
  Vec3 x = Vec3::Zero();
  Quat q = Quat::Identity();
  Vec3 v = Vec3::Zero();
  Vec3 w = Vec3::Zero();
};

struct PackedFiber {
  Vec3 start = Vec3::Zero(), end = Vec3::Zero();  ///< rest axis, cap centre to cap centre, m
  double radius = 0.0;                            ///< m
  std::vector<BodyState> bodies;                  ///< one per element
};

struct PackedPlate {
  double mass = 0.0;  ///< kg
  double z = 0.0;     ///< m, height of the face that touches the bed
  double vz = 0.0;    ///< m/s
};

/// Walls of a packing, as numbered in PackedContacts (b = -1 - wall).
enum PackingWall : int { floor_wall = 0, container_wall = 1 };

struct Packing {
  nlohmann::json inputs;
  double time = 0.0;
  double container_radius = 0.0;
  double floor_z = 0.0;
  std::vector<PackedFiber> fibers;
  std::optional<PackedPlate> plate;
  std::vector<SavedContact> contacts;  ///< bodies in packing numbering (see above)
  nlohmann::json report;

  /// Elements of all fibers (the plate, if any, is body element_count()).
  std::size_t element_count() const;
};

/// The file's JSON document (also embedded in checkpoints).
nlohmann::json packing_document(const Packing& p);
/// Writes atomically; throws std::runtime_error naming the file and the reason.
void write_packing_file(const std::filesystem::path& file, const Packing& p);
/// Reads a document; errors name `source` (a file, or "checkpoint.json: packing") and the entry.
Packing read_packing_document(const nlohmann::json& j, const std::string& source);
/// Throws std::runtime_error naming the file and the entry on a bad or foreign file.
Packing read_packing_file(const std::filesystem::path& file);

}  // namespace fiberdem
