#pragma once
/// The energy ledger of an integrator, J, since the start of the run: what damping and friction
/// dissipated (with the part that bond damping dissipated kept apart, for the split between
/// contacts and bonds), and the work of external forces. Each accepted step adds the
/// trapezoidal rule over the powers (W) at its two ends.

#include "model/mechanical_system.hpp"

namespace fiberdem {

/// The ledger's powers at one state, W.
struct LedgerPowers {
  double dissipation = 0.0;       ///< all damping and friction, >= 0
  double bond_dissipation = 0.0;  ///< the part of `dissipation` in bond damping
  double external = 0.0;          ///< loads and gravity

  static LedgerPowers of(const Forces& f) {
    return {f.dissipation_power, f.bond_dissipation_power, f.external_power};
  }
  LedgerPowers operator+(const LedgerPowers& o) const {
    return {dissipation + o.dissipation, bond_dissipation + o.bond_dissipation,
            external + o.external};
  }
};

struct EnergyLedger {
  double dissipated = 0.0;       ///< J
  double bond_dissipated = 0.0;  ///< J, part of `dissipated`
  double external_work = 0.0;    ///< J

  /// Adds a step of length h (s) from powers `start` to powers `end`.
  void add_step(double h, const LedgerPowers& start, const LedgerPowers& end) {
    dissipated += 0.5 * h * (start.dissipation + end.dissipation);
    bond_dissipated += 0.5 * h * (start.bond_dissipation + end.bond_dissipation);
    external_work += 0.5 * h * (start.external + end.external);
  }
  /// a + f (b - a), component by component (the ledger inside a step).
  static EnergyLedger interpolate(const EnergyLedger& a, const EnergyLedger& b, double f) {
    return {a.dissipated + f * (b.dissipated - a.dissipated),
            a.bond_dissipated + f * (b.bond_dissipated - a.bond_dissipated),
            a.external_work + f * (b.external_work - a.external_work)};
  }
};

}  // namespace fiberdem
