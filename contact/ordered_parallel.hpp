#pragma once
/// Ordered parallel loops: OpenMP loops over pairs, contact points or bodies whose results are bit
/// for bit those of the plain serial loop, whatever the thread count.
///
/// The rules every parallel loop of contact/ keeps:
/// - a team splits the items into contiguous, equal, ordered parts (part_range), one per
///   thread, or into fixed chunks (chunk_range) taken in contiguous blocks;
/// - what a thread finds is kept per item (an array indexed by the item) or in a list per part
///   or chunk (ThreadList, in item order); the lists in order are the serial loop's list, read
///   in that order or through the chunk that holds an item (chunk_of);
/// - a sum over items per body is formed by the thread that owns the body, over the items in
///   item order (a gather through the body's incident pairs, VerletList::incident_begin), never as
///   a sum of per-thread partial sums; a sum over all items (dissipation, energy) stays serial;
/// - only min and max are combined across threads (exact, in any order).
/// So the results do not depend on the number of threads, and runs are reproducible across
/// OMP_NUM_THREADS.

#include <omp.h>

#include <algorithm>
#include <cstddef>
#include <utility>
#include <vector>

namespace fiberdem {

/// Work below which a loop stays serial (a fork-join costs a few microseconds).
inline constexpr std::size_t parallel_pairs = 1000;
inline constexpr std::size_t parallel_bodies = 5000;

/// Threads for a loop of `work` items: all of omp_get_max_threads() above `threshold`, else 1.
inline int team_for(std::size_t work, std::size_t threshold) {
  return work > threshold ? omp_get_max_threads() : 1;
}

/// Range [first, second) of part `part` of `parts` equal, contiguous, ordered parts of 0..n-1.
inline std::pair<std::size_t, std::size_t> part_range(std::size_t n, int part, int parts) {
  const std::size_t p = static_cast<std::size_t>(part), ps = static_cast<std::size_t>(parts);
  return {n * p / ps, n * (p + 1) / ps};
}

/// Loops over pairs run over fixed chunks of this many pairs, each chunk keeping what it finds in
/// a list of its own, so the chunks' lists in chunk order are the serial loop's list whichever
/// thread made them. The threads take contiguous blocks of chunks (schedule(static)): the same
/// ones from call to call, so a chunk's data stays in one core's cache (dynamic scheduling
/// moved them between cores and lost the speed-up on the colliding bed).
inline constexpr std::size_t chunk_items = 256;
inline std::size_t chunk_count(std::size_t n) {
  return (n + chunk_items - 1) / chunk_items;
}
inline std::size_t chunk_of(std::size_t k) {
  return k / chunk_items;
}
/// Items [first, second) of chunk c of 0..n-1.
inline std::pair<std::size_t, std::size_t> chunk_range(std::size_t n, std::size_t c) {
  return {c * chunk_items, std::min(n, (c + 1) * chunk_items)};
}

/// A result list (per thread or per chunk), on its own cache lines.
template <class T>
struct alignas(64) ThreadList {
  std::vector<T> items;
};

/// A per-thread value on its own cache line (flags, partial min/max).
template <class T>
struct alignas(64) ThreadValue {
  T value{};
};

}  // namespace fiberdem
