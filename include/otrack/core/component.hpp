#pragma once
// A part of a tracker that runs on its own thread at its own rate, as in the Fraunhofer
// architecture: an inertial sensor's reader at 200 Hz beside a camera's pipeline at 30, a
// filter at the sensor's rate. Components hand each other the newest stamped value through
// otrack::Latest (core/latest.hpp), so no frame loop takes a lock.
//
//   otrack::Component imu("imu", [&] { return read_one_sample(); });   // paces itself
//   otrack::Component beat("beat", [&] { ping(); return true; }, {.rate_hz = 100});
//   imu.start(); ...; if (imu.status().state == otrack::ComponentState::failed) imu.restart();
//
// Its step is called over and over: it paces itself (a sensor read that waits for the next
// sample) or rate_hz does (steps at fixed instants on otrack's clock; a late step does not
// make the next ones early). A step that returns false has ended (a recording ran out); one
// that throws has failed (a sensor unplugged), and the message is kept. Either way only this
// component stops: the others go on, status() says what is missing, and restart() runs it
// again without touching the rest.
//
// Its threads are its own (one, while it runs), not a pool: parallel work inside a stage
// runs on oneTBB (core/branches.hpp).

#include <atomic>
#include <chrono>
#include <concepts>
#include <cstdint>
#include <exception>
#include <string>
#include <string_view>
#include <thread>
#include <utility>
#include <vector>

#include <otrack/core/clock.hpp>

namespace otrack {

enum class ComponentState : std::uint8_t {
  stopped,  // not started, or stopped by stop()
  running,
  ended,    // its step returned false
  failed,   // its step threw: error says what
};

constexpr std::string_view to_string(ComponentState s) {
  switch (s) {
    case ComponentState::stopped: return "stopped";
    case ComponentState::running: return "running";
    case ComponentState::ended: return "ended";
    case ComponentState::failed: return "failed";
  }
  return "unknown";
}

struct ComponentStatus {
  std::string name;
  ComponentState state = ComponentState::stopped;
  std::string error;               // why it failed
  std::uint64_t steps = 0;         // since it was last started
  double last_step_s = -1.0;       // otrack's clock (core/clock.hpp); -1: none yet
  std::uint64_t starts = 0;        // how often it was started (restarts + 1)
  [[nodiscard]] bool missing() const { return state != ComponentState::running; }
};

struct ComponentOptions {
  double rate_hz = 0.0;  // 0: the step paces itself
};

template <class Step>
  requires std::invocable<Step&> && std::convertible_to<std::invoke_result_t<Step&>, bool>
class Component {
 public:
  Component(std::string name, Step step, ComponentOptions options = {})
      : name_(std::move(name)), step_(std::move(step)), options_(options) {}
  Component(const Component&) = delete;
  Component& operator=(const Component&) = delete;
  ~Component() { stop(); }

  // Runs it on its own thread; nothing if it runs already.
  void start() {
    if (thread_.joinable()) {
      if (state_.load(std::memory_order_acquire) == ComponentState::running) return;
      thread_.join();  // it ended or failed: its thread has returned
    }
    steps_.store(0, std::memory_order_relaxed);
    error_.clear();
    ++starts_;
    stop_.store(false, std::memory_order_relaxed);
    state_.store(ComponentState::running, std::memory_order_release);
    thread_ = std::thread([this] { loop(); });
  }

  // Asks it to stop after the current step and waits for that.
  void stop() {
    stop_.store(true, std::memory_order_relaxed);
    if (thread_.joinable()) thread_.join();
    ComponentState running = ComponentState::running;
    state_.compare_exchange_strong(running, ComponentState::stopped, std::memory_order_acq_rel);
  }

  // Stops it if it runs, and starts it again: the same step object, a new thread.
  void restart() {
    stop();
    start();
  }

  // Any thread, any time.
  [[nodiscard]] ComponentStatus status() const {
    ComponentStatus s;
    s.name = name_;
    s.state = state_.load(std::memory_order_acquire);
    if (s.state == ComponentState::failed) s.error = error_;  // written before the state, read after it
    s.steps = steps_.load(std::memory_order_relaxed);
    s.last_step_s = last_step_s_.load(std::memory_order_relaxed);
    s.starts = starts_;
    return s;
  }
  [[nodiscard]] bool running() const { return state_.load(std::memory_order_acquire) == ComponentState::running; }
  [[nodiscard]] const std::string& name() const { return name_; }

  // The step itself: only while it does not run.
  Step& step() { return step_; }

 private:
  void loop() {
    using clock = std::chrono::steady_clock;
    const auto period = options_.rate_hz > 0.0
                            ? std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>(1.0 / options_.rate_hz))
                            : clock::duration::zero();
    auto next = clock::now();
    try {
      while (!stop_.load(std::memory_order_relaxed)) {
        const bool more = static_cast<bool>(step_());
        steps_.fetch_add(1, std::memory_order_relaxed);
        last_step_s_.store(clock_seconds(), std::memory_order_relaxed);
        if (!more) {
          state_.store(ComponentState::ended, std::memory_order_release);
          return;
        }
        if (period > clock::duration::zero()) {
          next += period;
          const auto now = clock::now();
          if (next < now) next = now;  // behind: carry on from now, no burst to catch up
          std::this_thread::sleep_until(next);
        }
      }
    } catch (const std::exception& e) {
      error_ = e.what();
      state_.store(ComponentState::failed, std::memory_order_release);
      return;
    } catch (...) {
      error_ = "an exception that is not a std::exception";
      state_.store(ComponentState::failed, std::memory_order_release);
      return;
    }
  }

  std::string name_;
  Step step_;
  ComponentOptions options_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<ComponentState> state_{ComponentState::stopped};
  std::atomic<std::uint64_t> steps_{0};
  std::atomic<double> last_step_s_{-1.0};
  std::uint64_t starts_ = 0;  // start() and status() from the owner's thread
  std::string error_;
};

// What is missing of a set of components, one line each ("imu: failed: device unplugged"),
// empty when all run.
template <class... C>
std::vector<std::string> missing_components(const C&... components) {
  std::vector<std::string> out;
  const auto check = [&](const auto& c) {
    const ComponentStatus s = c.status();
    if (!s.missing()) return;
    std::string line = s.name + ": " + std::string(to_string(s.state));
    if (!s.error.empty()) line += ": " + s.error;
    out.push_back(std::move(line));
  };
  (check(components), ...);
  return out;
}

}  // namespace otrack
