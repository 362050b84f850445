#pragma once
/// The shortest percolating force chain of a contact network: the chain of fibers, carrying
/// more than a force threshold, that links the source plate (hit by the ball) to the receiver
/// plate with the fewest contacts (Wang et al., "Dispersive wave propagation in disordered
/// flexible fibers"). Pure graph post-processing: the caller extracts the contacts.
///
/// Node ids: fibers are 0 .. node_count-1; the source plate is node_count and the receiver
/// plate node_count+1 (ForceNetwork::source_plate(), receiver_plate()).
///
/// Rules, in order:
///  1. Merging: contacts between the same unordered pair {a, b} (several contact points between
///     two fibers, or a fiber and a plate) are merged into one edge whose force is the SUM of
///     their magnitudes.
///  2. Threshold: the mean force of the merged edges (all of them, zero-force ones included).
///     An edge is kept when its force >= threshold and > 0.
///  3. Search: breadth-first on hop count from the source plate to the receiver plate over the
///     kept edges.
///  4. No path: the threshold is halved (threshold *= 0.5, counted in threshold_halvings) and
///     the search repeated, until a path is found or the threshold has fallen to or below the
///     smallest positive edge force (every edge with force > 0 was kept): then the network does
///     not percolate (percolates = false, fibers empty, threshold = the last one tried).
///  5. Tie-break among equally short paths: neighbours are visited in ascending node id and a
///     node keeps the parent that discovered it first; this yields the lexicographically
///     smallest path when paths are compared as node-id sequences from the source plate (e.g.
///     S-1-4-R is chosen over S-2-0-R).
///
/// A contact directly between the two plates gives a percolating chain of zero fibers.

#include <vector>

namespace fiberdem {

/// One contact: the nodes it joins and the magnitude of its force (N, finite, >= 0).
struct ForceContact {
  int a = 0;
  int b = 0;
  double force = 0;
};

struct ForceNetwork {
  int node_count = 0;  ///< number of fibers (the two plates are not counted)
  std::vector<ForceContact> contacts;

  int source_plate() const { return node_count; }
  int receiver_plate() const { return node_count + 1; }
};

struct ForceChain {
  bool percolates = false;
  double threshold = 0;        ///< force threshold at which the chain was found (or last tried), N
  int threshold_halvings = 0;  ///< how often the initial (mean) threshold was halved
  std::vector<int> fibers;     ///< fiber ids along the chain, source to receiver, plates excluded

  int length() const { return static_cast<int>(fibers.size()); }
};

/// Applies the rules above. Throws std::invalid_argument for node_count < 0, a node id outside
/// [0, node_count + 1], a contact of a node with itself, or a force that is negative or not
/// finite (the message names the contact's index).
ForceChain shortest_force_chain(const ForceNetwork& network);

}  // namespace fiberdem
