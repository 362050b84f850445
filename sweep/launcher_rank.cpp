#include "sweep/launcher_rank.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <utility>

namespace fiberdem {

LauncherRank launcher_rank() {
  // Open MPI's mpirun (Debian's), MPICH's Hydra and Slurm's srun with PMI-1.
  static constexpr std::pair<const char*, const char*> kVariables[] = {
      {"OMPI_COMM_WORLD_RANK", "OMPI_COMM_WORLD_SIZE"}, {"PMI_RANK", "PMI_SIZE"}};
  for (const auto& [rank_name, size_name] : kVariables) {
    const char* rank = std::getenv(rank_name);
    const char* size = std::getenv(size_name);
    if (!rank || !size) continue;
    LauncherRank r;
    try {
      r = {std::stoi(rank), std::stoi(size)};
    } catch (const std::exception&) {
      r = {-1, 0};
    }
    if (r.size < 1 || r.rank < 0 || r.rank >= r.size)
      throw std::runtime_error(
          fmt::format("the launcher's {} = {} and {} = {} are not a rank and size", rank_name, rank,
                      size_name, size));
    for (const char* local : {"OMPI_COMM_WORLD_LOCAL_SIZE", "MPI_LOCALNRANKS"})
      if (const char* v = std::getenv(local)) r.local_size = std::max(1, std::atoi(v));
    return r;
  }
  return {};
}

}  // namespace fiberdem
