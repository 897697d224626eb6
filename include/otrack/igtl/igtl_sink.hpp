#pragma once
// A sink stage that streams a tool's poses over OpenIGTLink to navigation software (3D Slicer,
// PLUS): TRANSFORM <Tool>To<Reference>, the tip's TRANSFORM and a TDATA message every frame,
// at the tracker's rate (receivers interpolate). Link the otrack::igtl CMake target.
//
//   auto tracker = otrack::sphere_tracker(source, camera, tool)
//                | otrack::IgtlSink(tool.name, {.endpoint = {.role = otrack::IgtlRole::server}});
//
// The frame loop only copies the pose into a bounded queue under a mutex (no allocation,
// and no system call unless the sender holds the mutex that instant: the sender looks every
// millisecond rather than being woken, since a wake-up per frame cost
// a few percent of a 0.4 ms frame on this project's VMs); a sender thread of its own packs
// and sends, so that a slow, absent or vanishing receiver never stalls tracking. A pose
// leaves at most about a millisecond after the frame. When the queue is full the oldest pose is
// dropped and counted: a navigation display wants the newest pose, not a backlog. (The
// thread is for blocking socket I/O, which must not hold one of oneTBB's workers.)
// docs/igtl.md: names, protocol version, what receivers get when the tool is lost.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>
#include <type_traits>
#include <utility>
#include <vector>

#include <otrack/core/concepts.hpp>
#include <otrack/core/pose.hpp>
#include <otrack/igtl/device_names.hpp>
#include <otrack/igtl/igtl_connection.hpp>
#include <otrack/igtl/igtl_messages.hpp>

namespace otrack {

struct IgtlOptions {
  IgtlEndpoint endpoint;                     // server on 18944, or client of host:port
  std::string tool_frame;                    // the tool's frame name; empty: igtl_frame_name(tool name)
  std::string reference_frame = "Tracker";   // the camera's frame name, as PLUS calls it
  IgtlContent content;                       // tip, TDATA, STATUS for a lost tool
  std::size_t max_queued = 128;              // poses waiting for the sender; beyond, the oldest is dropped
  // Connection news ("receiver 127.0.0.1:40312 connected", "cannot listen on port 18944 ...").
  // Called from the sender thread. Default: one line on stderr.
  std::function<void(const std::string&)> log;
};

struct IgtlStats {
  std::uint64_t frames = 0;       // poses handed to the sink
  std::uint64_t sent = 0;         // poses whose messages reached at least one receiver
  std::uint64_t no_receiver = 0;  // poses sent to nobody: no receiver was connected
  std::uint64_t dropped = 0;      // poses dropped from a full queue (the receivers fell behind)
  std::uint64_t lost_not_sent = 0;  // lost poses with nothing to send (status_when_lost off)
  std::size_t connections = 0;    // receivers that connected (a client's reconnections count)
  std::size_t disconnects = 0;    // receivers that went away
};

class IgtlSink {
 public:
  // Checks the names (throws std::invalid_argument naming the rule a name breaks), starts
  // listening (server: a port in use is said here, and retried) and the sender thread.
  explicit IgtlSink(std::string_view tool_name, IgtlOptions options = {})
      : state_(std::make_unique<State>(tool_name, std::move(options))) {
    state_->sender = std::thread([s = state_.get()] { s->run(); });
  }
  IgtlSink(IgtlSink&&) noexcept = default;
  IgtlSink& operator=(IgtlSink&& other) noexcept {
    if (this != &other) {
      finalize();
      state_ = std::move(other.state_);
    }
    return *this;
  }
  ~IgtlSink() { finalize(); }

  // The frame loop's part: queue the pose for the sender. Never blocks on the network.
  void consume(const ToolPose& pose) {
    State& s = *state_;
    s.frames.fetch_add(1, std::memory_order_relaxed);
    if (!pose.tracked() && !s.options.content.status_when_lost) {
      s.lost_not_sent.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    std::lock_guard lock(s.mutex);
    if (s.count == s.queue.size()) {  // the receivers fell behind: the oldest pose goes
      s.head = (s.head + 1) % s.queue.size();
      --s.count;
      s.dropped.fetch_add(1, std::memory_order_relaxed);
    }
    s.queue[(s.head + s.count) % s.queue.size()] = pose;
    ++s.count;
  }

  // Sends what is queued to the receivers connected now (each send bounded by the
  // endpoint's send_timeout), closes the connections and stops the sender. Idempotent.
  void finalize() noexcept {
    if (!state_ || !state_->sender.joinable()) return;
    {
      std::lock_guard lock(state_->mutex);
      state_->stopping = true;
    }
    state_->ready.notify_one();
    state_->sender.join();
  }

  [[nodiscard]] IgtlStats stats() const {
    const State& s = *state_;
    IgtlStats st;
    st.frames = s.frames.load();
    st.sent = s.sent.load();
    st.no_receiver = s.no_receiver.load();
    st.dropped = s.dropped.load();
    st.lost_not_sent = s.lost_not_sent.load();
    st.connections = s.connections.load();
    st.disconnects = s.disconnects.load();
    return st;
  }
  [[nodiscard]] const IgtlNames& names() const noexcept { return state_->messages.names(); }

 private:
  struct State {
    State(std::string_view tool_name, IgtlOptions opts)
        : options(std::move(opts)),
          messages(igtl_names(options.tool_frame.empty() ? igtl_frame_name(tool_name) : options.tool_frame,
                              options.reference_frame, options.content.tip),
                   options.content),
          connection(options.endpoint, options.log ? options.log : default_log()),
          queue(std::max<std::size_t>(options.max_queued, 1)) {
      connection.service(IgtlConnection::Clock::now());  // a server listens from here on
    }

    static std::function<void(const std::string&)> default_log() {
      return [](const std::string& line) { std::fprintf(stderr, "otrack::IgtlSink: %s\n", line.c_str()); };
    }

    void run() {
      for (;;) {
        ToolPose pose;
        bool have = false;
        bool stop = false;
        {
          std::unique_lock lock(mutex);
          // Looks every millisecond (consume() does not wake it); finalize() does wake it.
          ready.wait_for(lock, std::chrono::milliseconds(1), [&] { return count > 0 || stopping; });
          stop = stopping;
          if (count > 0) {
            pose = queue[head];
            head = (head + 1) % queue.size();
            --count;
            have = true;
          }
        }
        if (!stop) connection.service(IgtlConnection::Clock::now());  // no new connection while stopping
        if (have) {
          bool reached = false;
          for (const auto& m : messages.pack(pose)) reached = connection.send(m.data, m.size) || reached;
          (reached ? sent : no_receiver).fetch_add(1, std::memory_order_relaxed);
        } else if (stop) {
          break;
        }
        connections.store(connection.connections(), std::memory_order_relaxed);
        disconnects.store(connection.disconnects(), std::memory_order_relaxed);
      }
      connection.close();
      disconnects.store(connection.disconnects(), std::memory_order_relaxed);
    }

    IgtlOptions options;
    IgtlMessages messages;      // sender thread only
    IgtlConnection connection;  // sender thread only (and the constructor, before it starts)
    std::mutex mutex;
    std::condition_variable ready;
    std::vector<ToolPose> queue;  // a ring of max_queued poses: head, count
    std::size_t head = 0;
    std::size_t count = 0;
    bool stopping = false;
    std::atomic<std::uint64_t> frames{0}, sent{0}, no_receiver{0}, dropped{0}, lost_not_sent{0};
    std::atomic<std::size_t> connections{0}, disconnects{0};
    std::thread sender;
  };

  std::unique_ptr<State> state_;
};
static_assert(Sink<IgtlSink, ToolPose>);
static_assert(std::is_nothrow_move_constructible_v<IgtlSink> && !std::is_copy_constructible_v<IgtlSink>);

}  // namespace otrack
