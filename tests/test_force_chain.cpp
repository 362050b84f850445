// Shortest percolating force chain (analysis/force_chain.hpp) on hand-made networks, and the
// closed-form chain estimates (analysis/chain_estimates.hpp) against hand-computed numbers.
#include "analysis/force_chain.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "analysis/chain_estimates.hpp"

namespace fiberdem {
namespace {

using Fibers = std::vector<int>;

TEST(ForceChain, WeakShortPathLosesToStrongLongPath) {
  ForceNetwork net{4, {}};
  const int S = net.source_plate(), R = net.receiver_plate();
  ASSERT_EQ(S, 4);
  ASSERT_EQ(R, 5);
  net.contacts = {{S, 0, 1},  {0, R, 1},                            // 1 fiber, weak
                  {S, 1, 10}, {1, 2, 10}, {2, 3, 10}, {3, R, 10}};  // 3 fibers, strong
  const ForceChain c = shortest_force_chain(net);
  EXPECT_TRUE(c.percolates);
  EXPECT_EQ(c.fibers, (Fibers{1, 2, 3}));
  EXPECT_EQ(c.length(), 3);
  EXPECT_DOUBLE_EQ(c.threshold, 7.0);  // mean of 1, 1, 10, 10, 10, 10
  EXPECT_EQ(c.threshold_halvings, 0);
}

TEST(ForceChain, PercolatesOnlyAfterHalvingTheThreshold) {
  ForceNetwork net{4, {}};
  const int S = net.source_plate(), R = net.receiver_plate();
  net.contacts = {{S, 0, 10}, {0, 1, 2}, {1, R, 10}, {2, 3, 30}};  // mean 13; weak link 2
  const ForceChain c = shortest_force_chain(net);
  EXPECT_TRUE(c.percolates);
  EXPECT_EQ(c.fibers, (Fibers{0, 1}));
  EXPECT_EQ(c.threshold_halvings, 3);  // 13 -> 6.5 -> 3.25 -> 1.625 <= 2
  EXPECT_DOUBLE_EQ(c.threshold, 1.625);
}

TEST(ForceChain, NonPercolatingNetworkStopsAtTheSmallestPositiveForce) {
  ForceNetwork net{4, {}};
  const int S = net.source_plate(), R = net.receiver_plate();
  // The zero-force contact 0-1 would close the chain but never counts.
  net.contacts = {{S, 0, 1}, {0, 1, 0}, {1, R, 1}, {2, 3, 98}};  // mean 25
  const ForceChain c = shortest_force_chain(net);
  EXPECT_FALSE(c.percolates);
  EXPECT_TRUE(c.fibers.empty());
  EXPECT_EQ(c.length(), 0);
  EXPECT_EQ(c.threshold_halvings, 5);  // 25 -> ... -> 0.78125 <= 1
  EXPECT_DOUBLE_EQ(c.threshold, 0.78125);
}

TEST(ForceChain, EmptyOrForcelessNetworkDoesNotPercolate) {
  EXPECT_FALSE(shortest_force_chain(ForceNetwork{3, {}}).percolates);
  const ForceChain c = shortest_force_chain(ForceNetwork{1, {{1, 0, 0}, {0, 2, 0}}});
  EXPECT_FALSE(c.percolates);
  EXPECT_EQ(c.threshold, 0.0);
  EXPECT_EQ(c.threshold_halvings, 0);
}

TEST(ForceChain, TiesGoToTheLexicographicallySmallestPath) {
  ForceNetwork net{5, {}};
  const int S = net.source_plate(), R = net.receiver_plate();
  // S-2-0-R and S-1-4-R are equally short: the first fiber decides (1 < 2), not the second.
  net.contacts = {{S, 2, 1}, {2, 0, 1}, {0, R, 1}, {4, R, 1}, {1, 4, 1}, {S, 1, 1}};
  EXPECT_EQ(shortest_force_chain(net).fibers, (Fibers{1, 4}));
  // Same first fiber: the second decides; contact order does not matter.
  net.contacts = {{3, R, 1}, {1, 3, 1}, {S, 1, 1}, {2, R, 1}, {1, 2, 1}};
  EXPECT_EQ(shortest_force_chain(net).fibers, (Fibers{1, 2}));
  net.contacts = {{1, 2, 1}, {2, R, 1}, {S, 1, 1}, {1, 3, 1}, {3, R, 1}};
  EXPECT_EQ(shortest_force_chain(net).fibers, (Fibers{1, 2}));
}

TEST(ForceChain, DuplicateContactsAreMergedBySummingForces) {
  ForceNetwork net{3, {}};
  const int S = net.source_plate(), R = net.receiver_plate();
  // Short path: three contacts of 1 N on each link (one given as R-0), merged to 3 N each.
  // Long path: 2.5 N links. Merged mean (3 + 3 + 2.5 * 3) / 5 = 2.7 keeps only the short path;
  // unmerged, the mean 1.5 would drop it and pick the long one.
  net.contacts = {{S, 0, 1}, {0, S, 1},   {S, 0, 1},   {0, R, 1},  {R, 0, 1},
                  {0, R, 1}, {S, 1, 2.5}, {1, 2, 2.5}, {2, R, 2.5}};
  const ForceChain c = shortest_force_chain(net);
  EXPECT_TRUE(c.percolates);
  EXPECT_EQ(c.fibers, (Fibers{0}));
  EXPECT_DOUBLE_EQ(c.threshold, 2.7);
}

TEST(ForceChain, PlatesTouchingDirectlyGiveAnEmptyChain) {
  const ForceChain c = shortest_force_chain(ForceNetwork{2, {{2, 3, 1}, {2, 0, 1}, {0, 3, 1}}});
  EXPECT_TRUE(c.percolates);
  EXPECT_EQ(c.length(), 0);
}

TEST(ForceChain, RejectsBadContacts) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(shortest_force_chain(ForceNetwork{2, {{0, 4, 1}}}), std::invalid_argument);
  EXPECT_THROW(shortest_force_chain(ForceNetwork{2, {{-1, 0, 1}}}), std::invalid_argument);
  EXPECT_THROW(shortest_force_chain(ForceNetwork{2, {{1, 1, 1}}}), std::invalid_argument);
  EXPECT_THROW(shortest_force_chain(ForceNetwork{2, {{0, 1, -1}}}), std::invalid_argument);
  EXPECT_THROW(shortest_force_chain(ForceNetwork{2, {{0, 1, nan}}}), std::invalid_argument);
  EXPECT_THROW(shortest_force_chain(ForceNetwork{-1, {}}), std::invalid_argument);
}

TEST(ChainEstimates, Eq5FiberCountByHand) {
  // 1e-5 / (1e-3 * 1e-3 * 7 * 0.2 * sin(30 deg) = 7e-7) = 14.285714...
  EXPECT_NEAR(chain_fiber_count(1e-5, 1e-3, 1e-3, 7, 0.2, std::numbers::pi / 6), 100.0 / 7.0,
              1e-12);
  // Vertical fibers: N = bed height / fiber length = (2e-5 / (0.5 * 1e-3)) / (24 * 1e-3).
  EXPECT_NEAR(chain_fiber_count(2e-5, 1e-3, 1e-3, 24, 0.5, std::numbers::pi / 2), 40.0 / 24.0,
              1e-12);
}

TEST(ChainEstimates, DispersiveDistanceByHand) {
  // 24 * 1e-3 * cos(60 deg) / (2 * 0.01) = 0.6
  EXPECT_NEAR(dispersive_distance_ratio(24, 1e-3, std::numbers::pi / 3, 0.01), 0.6, 1e-12);
  EXPECT_NEAR(dispersive_distance_ratio(3, 2e-3, 0.0, 0.01), 0.3, 1e-12);  // horizontal
}

TEST(ChainEstimates, RejectInvalidInputs) {
  const double pi = std::numbers::pi;
  EXPECT_THROW(chain_fiber_count(1e-5, 1e-3, 1e-3, 7, 0.2, 0.0), std::invalid_argument);
  EXPECT_THROW(chain_fiber_count(0, 1e-3, 1e-3, 7, 0.2, 1), std::invalid_argument);
  EXPECT_THROW(chain_fiber_count(1e-5, -1e-3, 1e-3, 7, 0.2, 1), std::invalid_argument);
  EXPECT_THROW(chain_fiber_count(1e-5, 1e-3, 0, 7, 0.2, 1), std::invalid_argument);
  EXPECT_THROW(chain_fiber_count(1e-5, 1e-3, 1e-3, 0, 0.2, 1), std::invalid_argument);
  EXPECT_THROW(chain_fiber_count(1e-5, 1e-3, 1e-3, 7, 0, 1), std::invalid_argument);
  EXPECT_THROW(chain_fiber_count(1e-5, 1e-3, 1e-3, 7, 1.5, 1), std::invalid_argument);
  EXPECT_THROW(chain_fiber_count(1e-5, 1e-3, 1e-3, 7, 0.2, pi), std::invalid_argument);
  EXPECT_THROW(dispersive_distance_ratio(24, 1e-3, 1, 0), std::invalid_argument);
  EXPECT_THROW(dispersive_distance_ratio(-24, 1e-3, 1, 0.01), std::invalid_argument);
  EXPECT_THROW(dispersive_distance_ratio(24, 1e-3, -0.1, 0.01), std::invalid_argument);
  EXPECT_THROW(dispersive_distance_ratio(24, 1e-3, std::nan(""), 0.01), std::invalid_argument);
}

}  // namespace
}  // namespace fiberdem
