#include "integrators/rank_group.hpp"

#include <algorithm>
#include <stdexcept>

namespace fiberdem {

namespace {
std::shared_ptr<const RankGroup>& installed() {
  static std::shared_ptr<const RankGroup> ranks;
  return ranks;
}
}  // namespace

std::shared_ptr<const RankGroup> process_ranks() {
  return installed();
}

void set_process_ranks(std::shared_ptr<const RankGroup> ranks) {
  installed() = std::move(ranks);
}

std::vector<std::size_t> balanced_run_partition(
    const std::vector<std::pair<std::size_t, std::size_t>>& runs, int parts) {
  if (parts < 1) throw std::invalid_argument("balanced_run_partition: parts < 1");
  const std::size_t bodies = runs.empty() ? 0 : runs.back().second;
  std::vector<std::size_t> starts(static_cast<std::size_t>(parts) + 1, bodies);
  starts[0] = 0;
  // Part p ends at the first run end at or past p/parts of the bodies, nearest to it.
  std::size_t r = 0;
  for (int p = 1; p < parts; ++p) {
    const double target = static_cast<double>(bodies) * p / parts;
    std::size_t end = starts[static_cast<std::size_t>(p) - 1];
    while (r < runs.size() && static_cast<double>(runs[r].second) <= target) end = runs[r++].second;
    if (r < runs.size() &&
        static_cast<double>(runs[r].second) - target < target - static_cast<double>(end))
      end = runs[r++].second;
    starts[static_cast<std::size_t>(p)] = end;
  }
  return starts;
}

}  // namespace fiberdem
