// What streaming over OpenIGTLink costs the frame loop, and whether a receiver that keeps up
// gets every pose:
//   BM_Plain / BM_WithIgtlSink   the sphere method on 1080p frames, without and with an
//                                IgtlSink (server) streaming to a receiver on loopback;
//   BM_Stream1kHz                10,000 poses paced at 1 kHz (10 s) to a receiver that reads
//                                each message with libopenigtlink: poses received and lost.
// Rows of one run, the ratio printed.
#include <benchmark/benchmark.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include <igtlMessageHeader.h>

#include <otrack/igtl.hpp>

#include "row_times.hpp"
#include "sphere_frames.hpp"

namespace {

// A receiver on loopback that reads every message with libopenigtlink and counts the tool's
// TRANSFORMs, until the stream ends.
class Receiver {
 public:
  explicit Receiver(int port) {
    thread_ = std::thread([this, port] {
      auto socket = otrack::detail::StreamSocket::New();
      while (socket->connect_within("127.0.0.1", port, std::chrono::seconds(1)) != 0)
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      auto header = igtl::MessageHeader::New();
      for (;;) {
        header->InitPack();
        if (socket->Receive(header->GetPackPointer(), header->GetPackSize()) != header->GetPackSize()) break;
        header->Unpack();
        if (std::string(header->GetDeviceName()) == "StylusToTracker") poses_.fetch_add(1);
        socket->Skip(header->GetBodySizeToRead(), 1);
      }
      socket->close();
    });
  }
  ~Receiver() { join(); }
  // Waits for the stream's end; the poses received.
  std::uint64_t join() {
    if (thread_.joinable()) thread_.join();
    return poses_.load();
  }

 private:
  std::atomic<std::uint64_t> poses_{0};
  std::thread thread_;
};

otrack::IgtlOptions server_on(int port) {
  otrack::IgtlOptions o;
  o.endpoint.port = port;
  o.tool_frame = "Stylus";
  o.log = [](const std::string& line) { std::fprintf(stderr, "igtl: %s\n", line.c_str()); };
  return o;
}

void wait_connected(const otrack::IgtlSink& sink) {
  while (sink.stats().connections == 0) std::this_thread::sleep_for(std::chrono::milliseconds(5));
}

void BM_Plain(benchmark::State& state) {
  auto p = otrack_bench::sphere_method();
  otrack_bench::run_sphere_frames(state, p);
}

void BM_WithIgtlSink(benchmark::State& state) {
  const int port = 18944 + 7;
  otrack::IgtlSink sink("stylus", server_on(port));
  Receiver receiver(port);
  wait_connected(sink);
  auto p = otrack_bench::sphere_method() | std::move(sink);
  otrack_bench::run_sphere_frames(state, p);
  const auto st = p.template stage<otrack::IgtlSink>().stats();
  p.template stage<otrack::IgtlSink>().finalize();
  state.counters["sent_%"] = 100.0 * static_cast<double>(st.sent) / static_cast<double>(std::max<std::uint64_t>(st.frames, 1));
  state.counters["dropped"] = static_cast<double>(st.dropped);
}

// The sink's own part: queue and sender thread, nobody connected (nothing sent).
void BM_WithIgtlSinkNoReceiver(benchmark::State& state) {
  auto p = otrack_bench::sphere_method() | otrack::IgtlSink("stylus", server_on(18944 + 9));
  otrack_bench::run_sphere_frames(state, p);
}

void BM_Stream1kHz(benchmark::State& state) {
  const int port = 18944 + 8;
  const int n = 10000;
  for (auto _ : state) {
    otrack::IgtlSink sink("stylus", server_on(port));
    Receiver receiver(port);
    wait_connected(sink);
    otrack::ToolPose pose = otrack::ToolPose::tracked_pose({}, Eigen::Isometry3d::Identity(), Eigen::Vector3d(0, 0, 100), 4);
    auto next = std::chrono::steady_clock::now();
    for (int i = 0; i < n; ++i) {
      pose.stamp.sequence = static_cast<std::uint64_t>(i);
      pose.stamp.timestamp = 0.001 * i;
      pose.T_camera_tool.translation().x() = i;
      sink.consume(pose);
      next += std::chrono::milliseconds(1);
      std::this_thread::sleep_until(next);
    }
    sink.finalize();  // sends what is queued and ends the stream
    const auto received = receiver.join();
    state.counters["poses"] = n;
    state.counters["received"] = static_cast<double>(received);
    state.counters["lost"] = static_cast<double>(n) - static_cast<double>(received);
    state.counters["dropped"] = static_cast<double>(sink.stats().dropped);
  }
}

void print_ratios(const RowTimes& rows) {
  const double plain = rows.cpu("BM_Plain"), streamed = rows.cpu("BM_WithIgtlSink");
  if (plain > 0)
    std::printf("\nwith IgtlSink / plain, CPU time per 1080p frame of the tracking loop: %.3f (%.4f ms against %.4f ms)\n",
                streamed / plain, streamed, plain);
}

}  // namespace

BENCHMARK(BM_Plain)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_WithIgtlSink)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_WithIgtlSinkNoReceiver)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Stream1kHz)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  RowTimes rows;
  benchmark::RunSpecifiedBenchmarks(&rows);
  print_ratios(rows);
  benchmark::Shutdown();
}
