// imex over several ranks (integrators/rank_group.hpp) without MPI: each rank is a thread with
// its own copy of the bed, and the group's collectives meet at a barrier. The ranks share out
// the fibers' bond solve and must reach the 1-rank run bit for bit, and agree on failures (a
// failure on one rank stops every rank, with no rank left waiting).
#include <gtest/gtest.h>

#include <barrier>
#include <cmath>
#include <exception>
#include <limits>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "app/case_file.hpp"
#include "app/model_builder.hpp"
#include "falling_fibers.hpp"
#include "forwarding_system.hpp"
#include "integrators/bond_newton_matrix.hpp"
#include "integrators/integrator.hpp"
#include "integrators/rank_group.hpp"

namespace fiberdem {
namespace {

using Runs = std::vector<std::pair<std::size_t, std::size_t>>;

/// The ranks of one process's threads: every collective publishes the caller's span, meets the
/// others at a barrier, reads theirs, and meets them again before anyone writes.
class ThreadRanks final : public RankGroup {
 public:
  struct Shared {
    explicit Shared(int n) : size(n), barrier(n), spans(static_cast<std::size_t>(n)) {}
    int size;
    std::barrier<> barrier;
    std::vector<std::span<double>> spans;
  };
  ThreadRanks(std::shared_ptr<Shared> shared, int rank) : shared_(std::move(shared)), rank_(rank) {}
  int rank() const override { return rank_; }
  int size() const override { return shared_->size; }
  void max(std::span<double> x) const override {
    reduce(x, [](double a, double b) { return std::max(a, b); });
  }
  void sum(std::span<double> x) const override {
    reduce(x, [](double a, double b) { return a + b; });
  }
  void share(std::span<double> x, std::span<const std::size_t> starts) const override {
    publish(x);
    for (int r = 0; r < size(); ++r)
      if (r != rank_)
        for (std::size_t k = starts[static_cast<std::size_t>(r)];
             k < starts[static_cast<std::size_t>(r) + 1]; ++k)
          x[k] = shared_->spans[static_cast<std::size_t>(r)][k];
    shared_->barrier.arrive_and_wait();
  }

 private:
  void publish(std::span<double> x) const {
    shared_->spans[static_cast<std::size_t>(rank_)] = x;
    shared_->barrier.arrive_and_wait();
  }
  template <class Op>
  void reduce(std::span<double> x, Op op) const {
    publish(x);
    std::vector<double> result(shared_->spans[0].begin(), shared_->spans[0].end());
    for (int r = 1; r < size(); ++r)
      for (std::size_t k = 0; k < x.size(); ++k)
        result[k] = op(result[k], shared_->spans[static_cast<std::size_t>(r)][k]);
    shared_->barrier.arrive_and_wait();
    std::copy(result.begin(), result.end(), x.begin());
  }
  std::shared_ptr<Shared> shared_;
  int rank_;
};

struct RankResult {
  State state;
  SolverStats stats;
  EnergyLedger ledger;
  std::string error;  ///< the IntegrationError's message, or empty
};

/// A system that gives a non-finite bond force on body `body` after time `from`, on one rank.
class PoisonedSystem final : public test::ForwardingSystem {
 public:
  PoisonedSystem(DemSystem& s, std::size_t body, double from)
      : ForwardingSystem(s), body_(body), from_(from) {}
  bool implicit_forces_of(double t, const State& s, std::size_t first, std::size_t last,
                          Forces& out, ForcePowers& powers) const override {
    const bool ok = ForwardingSystem::implicit_forces_of(t, s, first, last, out, powers);
    if (t > from_ && body_ >= first && body_ < last)
      out.force[body_].x() = std::numeric_limits<double>::quiet_NaN();
    return ok;
  }

 private:
  std::size_t body_;
  double from_;
};

/// Runs the falling fibers to `until` on `ranks` threads (each its own model); rank `poisoned`
/// (if >= 0) gets a non-finite force on body 7 from t = 2 ms on.
std::vector<RankResult> run_on(int ranks, const std::vector<std::string>& sets, double until,
                               int poisoned = -1) {
  const CaseSpec spec = parse_case(test::kFallingFibers, "falling.toml", sets);
  auto shared = std::make_shared<ThreadRanks::Shared>(ranks);
  std::vector<RankResult> results(static_cast<std::size_t>(ranks));
  std::vector<std::thread> threads;
  for (int r = 0; r < ranks; ++r)
    threads.emplace_back([&, r] {
      BuiltModel model = build_model(spec);
      if (ranks > 1) model.integrator.ranks = std::make_shared<ThreadRanks>(shared, r);
      PoisonedSystem poison(*model.system, 7, r == poisoned ? 2e-3 : 1e9);
      auto integrator = make_integrator(model.integrator, poison, model.system->initial_state());
      RankResult& out = results[static_cast<std::size_t>(r)];
      try {
        integrator->advance_to(until);
      } catch (const IntegrationError& e) {
        out.error = e.what();
      }
      out.state = integrator->state();
      out.stats = integrator->stats();
      out.ledger = integrator->ledger();
    });
  for (std::thread& t : threads) t.join();
  return results;
}

void expect_same_bits(const RankResult& a, const RankResult& b, const std::string& what) {
  ASSERT_EQ(a.state.size(), b.state.size());
  for (std::size_t i = 0; i < a.state.size(); ++i) {
    EXPECT_EQ(a.state.x[i], b.state.x[i]) << what << ", body " << i;
    EXPECT_EQ(a.state.q[i].coeffs(), b.state.q[i].coeffs()) << what << ", body " << i;
    EXPECT_EQ(a.state.v[i], b.state.v[i]) << what << ", body " << i;
    EXPECT_EQ(a.state.w[i], b.state.w[i]) << what << ", body " << i;
  }
  EXPECT_EQ(a.stats.steps, b.stats.steps) << what;
  EXPECT_EQ(a.stats.newton_iterations, b.stats.newton_iterations) << what;
  EXPECT_EQ(a.stats.newton_run_iterations, b.stats.newton_run_iterations) << what;
  EXPECT_EQ(a.stats.explicit_bond_steps, b.stats.explicit_bond_steps) << what;
  EXPECT_NEAR(a.ledger.dissipated, b.ledger.dissipated, 1e-14 * std::abs(a.ledger.dissipated))
      << what;
}

TEST(DistributedImex, PartitionsTakeWholeRunsBalancedByBodies) {
  const Runs runs{{0, 5}, {5, 10}, {10, 11}, {11, 30}, {30, 31}, {31, 40}};
  EXPECT_EQ(balanced_run_partition(runs, 1), (std::vector<std::size_t>{0, 40}));
  EXPECT_EQ(balanced_run_partition(runs, 2), (std::vector<std::size_t>{0, 11, 40}));
  EXPECT_EQ(balanced_run_partition(runs, 3), (std::vector<std::size_t>{0, 11, 30, 40}));
  // More parts than runs: some are empty, and every body still has one part.
  const Runs two{{0, 3}, {3, 6}};
  EXPECT_EQ(balanced_run_partition(two, 4), (std::vector<std::size_t>{0, 0, 3, 3, 6}));
  EXPECT_THROW(balanced_run_partition(two, 0), std::invalid_argument);
  EXPECT_EQ(balanced_run_partition({}, 2), (std::vector<std::size_t>{0, 0, 0}));
}

TEST(DistributedImex, ChainRunsAreTheFibers) {
  BuiltModel model = build_model(parse_case(test::kFallingFibers, "falling.toml", {}));
  EXPECT_EQ(chain_runs(*model.system), (Runs{{0, 5}, {5, 10}, {10, 15}}));
}

// Stiff fibers, the bond solve in every step: over 2, 3 (a fiber each) and 4 ranks (one with no
// bodies), every rank ends with the 1-rank state, bit for bit.
TEST(DistributedImex, RanksReachTheOneRankRunBitForBit) {
  const std::vector<std::string> sets{"materials.fiber.bond_modulus=1e10",
                                      "integrator.implicit_bonds=\"always\""};
  const RankResult one = run_on(1, sets, 6e-3)[0];
  ASSERT_TRUE(one.error.empty()) << one.error;
  EXPECT_GT(one.stats.newton_iterations, one.stats.steps);
  for (const int ranks : {2, 3, 4}) {
    const auto results = run_on(ranks, sets, 6e-3);
    for (int r = 0; r < ranks; ++r) {
      ASSERT_TRUE(results[static_cast<std::size_t>(r)].error.empty());
      expect_same_bits(one, results[static_cast<std::size_t>(r)],
                       std::to_string(ranks) + " ranks, rank " + std::to_string(r));
    }
  }
}

// The default: soft bonds taken explicitly within their stable step, forces exchanged.
TEST(DistributedImex, ExplicitBondStepsShareTheBondForces) {
  const RankResult one = run_on(1, {}, 6e-3)[0];
  ASSERT_TRUE(one.error.empty()) << one.error;
  EXPECT_GT(one.stats.explicit_bond_steps, 0);
  const auto results = run_on(2, {}, 6e-3);
  for (const RankResult& r : results) expect_same_bits(one, r, "2 ranks, explicit bonds");
}

// A non-finite bond force on one rank's body: every rank halves its steps together and stops
// with the same solver failure at the same time (none is left waiting in a collective).
TEST(DistributedImex, AFailureOnOneRankStopsEveryRank) {
  const std::vector<std::string> sets{"materials.fiber.bond_modulus=1e10",
                                      "integrator.implicit_bonds=\"always\""};
  const auto results = run_on(3, sets, 6e-3, /*poisoned=*/1);
  for (const RankResult& r : results) {
    EXPECT_NE(r.error.find("non-finite bond force on body 7"), std::string::npos) << r.error;
    EXPECT_EQ(r.state.x[0], results[0].state.x[0]);
    EXPECT_EQ(r.stats.failed_steps, results[0].stats.failed_steps);
  }
  EXPECT_GT(results[0].stats.failed_steps, 0);
}

}  // namespace
}  // namespace fiberdem
