#pragma once
// Ctrl-C (SIGINT) and SIGTERM end a run cleanly: the handler only sets a flag that the
// pipeline reads before each frame (RunLimits::stop), so the run finalizes its stages and
// the outputs are complete up to the last frame. A second signal ends the program at once,
// for a run stuck in a stage. SIGPIPE and SIGXFSZ are ignored, so that a reader closing a
// pipe we write into, or a file reaching the size limit, is a failed write (reported, the
// other outputs finalized) rather than a silent death.
#include <atomic>
#include <csignal>
#include <unistd.h>

namespace otrack_examples {

inline std::atomic<bool> stop_signal{false};
static_assert(std::atomic<bool>::is_always_lock_free);

inline void install_stop_on_signal() {
  struct sigaction action {};
  action.sa_handler = [](int sig) {
    if (stop_signal.exchange(true)) _exit(128 + sig);
  };
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;  // a write blocked on a pipe goes on, rather than failing with EINTR
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  std::signal(SIGPIPE, SIG_IGN);
  std::signal(SIGXFSZ, SIG_IGN);
}

}  // namespace otrack_examples
