#include "analysis/force_chain.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <map>
#include <queue>
#include <stdexcept>
#include <utility>

namespace fiberdem {
namespace {

struct Edge {
  int a;  ///< a < b
  int b;
  double force;
};

std::vector<Edge> merged_edges(const ForceNetwork& network) {
  if (network.node_count < 0) {
    throw std::invalid_argument(
        fmt::format("force chain: node_count must be >= 0, got {}", network.node_count));
  }
  const int nodes = network.node_count + 2;
  std::map<std::pair<int, int>, double> sum;  // ordered: deterministic edge order
  for (std::size_t i = 0; i < network.contacts.size(); ++i) {
    const ForceContact& c = network.contacts[i];
    if (c.a < 0 || c.a >= nodes || c.b < 0 || c.b >= nodes) {
      throw std::invalid_argument(fmt::format(
          "force chain: contact {} joins nodes {} and {}, outside [0, {}] (fibers 0..{}, "
          "source plate {}, receiver plate {})",
          i, c.a, c.b, nodes - 1, network.node_count - 1, network.source_plate(),
          network.receiver_plate()));
    }
    if (c.a == c.b) {
      throw std::invalid_argument(
          fmt::format("force chain: contact {} joins node {} with itself", i, c.a));
    }
    if (!std::isfinite(c.force) || c.force < 0) {
      throw std::invalid_argument(
          fmt::format("force chain: contact {} has force {}, must be finite and >= 0", i, c.force));
    }
    sum[{std::min(c.a, c.b), std::max(c.a, c.b)}] += c.force;
  }
  std::vector<Edge> edges;
  edges.reserve(sum.size());
  for (const auto& [pair, force] : sum) edges.push_back({pair.first, pair.second, force});
  return edges;
}

/// Hop-count BFS from source to target over edges with force >= threshold and > 0, neighbours
/// in ascending id. Returns the node path source..target, or empty if there is none.
std::vector<int> bfs_path(int nodes, const std::vector<Edge>& edges, double threshold, int source,
                          int target) {
  std::vector<std::vector<int>> adjacent(static_cast<std::size_t>(nodes));
  for (const Edge& e : edges) {
    if (e.force > 0 && e.force >= threshold) {
      adjacent[static_cast<std::size_t>(e.a)].push_back(e.b);
      adjacent[static_cast<std::size_t>(e.b)].push_back(e.a);
    }
  }
  for (auto& list : adjacent) std::sort(list.begin(), list.end());

  std::vector<int> parent(static_cast<std::size_t>(nodes), -1);
  std::vector<bool> seen(static_cast<std::size_t>(nodes), false);
  std::queue<int> queue;
  seen[static_cast<std::size_t>(source)] = true;
  queue.push(source);
  while (!queue.empty() && !seen[static_cast<std::size_t>(target)]) {
    const int u = queue.front();
    queue.pop();
    for (const int v : adjacent[static_cast<std::size_t>(u)]) {
      if (seen[static_cast<std::size_t>(v)]) continue;
      seen[static_cast<std::size_t>(v)] = true;
      parent[static_cast<std::size_t>(v)] = u;
      if (v == target) break;
      queue.push(v);
    }
  }
  if (!seen[static_cast<std::size_t>(target)]) return {};
  std::vector<int> path;
  for (int v = target; v != -1; v = parent[static_cast<std::size_t>(v)]) path.push_back(v);
  std::reverse(path.begin(), path.end());
  return path;
}

}  // namespace

ForceChain shortest_force_chain(const ForceNetwork& network) {
  const std::vector<Edge> edges = merged_edges(network);
  ForceChain chain;
  if (edges.empty()) return chain;

  double total = 0;
  double min_positive = std::numeric_limits<double>::infinity();
  for (const Edge& e : edges) {
    total += e.force;
    if (e.force > 0) min_positive = std::min(min_positive, e.force);
  }
  chain.threshold = total / static_cast<double>(edges.size());
  if (!(chain.threshold > 0)) return chain;  // no edge carries force

  const int nodes = network.node_count + 2;
  for (;;) {
    const std::vector<int> path =
        bfs_path(nodes, edges, chain.threshold, network.source_plate(), network.receiver_plate());
    if (!path.empty()) {
      chain.percolates = true;
      chain.fibers.assign(path.begin() + 1, path.end() - 1);
      return chain;
    }
    if (chain.threshold <= min_positive) return chain;  // every positive edge was kept
    chain.threshold *= 0.5;
    ++chain.threshold_halvings;
  }
}

}  // namespace fiberdem
