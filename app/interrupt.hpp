#pragma once
/// SIGINT and SIGTERM during a run: the first one asks the run to stop at its next output
/// sample with a checkpoint (app/checkpoint.hpp); the handler then reverts to the default, so a
/// second signal ends the process at once.

namespace fiberdem {

/// Installs the handlers while it lives (the previous ones come back after).
class InterruptGuard {
 public:
  InterruptGuard();
  ~InterruptGuard();
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;

  /// True once a signal came.
  static bool requested();
  /// The signal that came (SIGINT or SIGTERM), 0 if none.
  static int signal_number();
};

}  // namespace fiberdem
