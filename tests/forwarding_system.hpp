#pragma once
// A MechanicalSystem that forwards everything to a DemSystem, for tests that take one ability
// away (override it) and compare the integrators' fallback with the full path.
#include <utility>
#include <vector>

#include "model/dem_system.hpp"

namespace fiberdem::test {

class ForwardingSystem : public MechanicalSystem {
 public:
  explicit ForwardingSystem(DemSystem& s) : s_(s) {}
  std::size_t body_count() const override { return s_.body_count(); }
  const std::vector<BodyInertia>& inertia() const override { return s_.inertia(); }
  void implicit_forces(double t, const State& s, Forces& out) const override {
    s_.implicit_forces(t, s, out);
  }
  bool implicit_forces_of(double t, const State& s, std::size_t first, std::size_t last,
                          Forces& out, ForcePowers& powers) const override {
    return s_.implicit_forces_of(t, s, first, last, out, powers);
  }
  void explicit_forces(double t, const State& s, Forces& out) const override {
    s_.explicit_forces(t, s, out);
  }
  bool has_explicit_forces() const override { return s_.has_explicit_forces(); }
  void commit_explicit_step(double t, double dt, const State& s) override {
    s_.commit_explicit_step(t, dt, s);
  }
  void set_explicit_step_policy(const ExplicitStepPolicy& p) override {
    s_.set_explicit_step_policy(p);
  }
  double explicit_step_limit(const State& s) const override { return s_.explicit_step_limit(s); }
  std::vector<std::pair<std::size_t, std::size_t>> implicit_coupling() const override {
    return s_.implicit_coupling();
  }
  bool implicit_linearisation(double t, const State& s,
                              std::vector<LinearisationBlock>& out) const override {
    return s_.implicit_linearisation(t, s, out);
  }
  bool implicit_linearisation_of(double t, const State& s, std::size_t first, std::size_t last,
                                 std::vector<LinearisationBlock>& out) const override {
    return s_.implicit_linearisation_of(t, s, first, last, out);
  }
  PotentialEnergies potential_energies(double t, const State& s) const override {
    return s_.potential_energies(t, s);
  }
  CriticalSteps critical_steps() const override { return s_.critical_steps(); }
  double length_scale() const override { return s_.length_scale(); }
  double rate_scale() const override { return s_.rate_scale(); }

 private:
  DemSystem& s_;
};

}  // namespace fiberdem::test
