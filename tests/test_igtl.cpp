// OpenIGTLink streaming: the names receivers expect, the messages as libopenigtlink reads
// them back, both roles over loopback, reconnection, bad endpoints, and what OpenIGTLink's
// own example programs (Debian's openigtlink-examples, built by tests/CMakeLists.txt) print
// for what otrack sends.
#include <catch2/catch.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iterator>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <netinet/in.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <igtlMessageHeader.h>
#include <igtlStatusMessage.h>

#include <otrack/igtl.hpp>

#include "test_support.hpp"

extern char** environ;

namespace {

using namespace std::chrono_literals;

// A tracked pose that differs from frame to frame in every matrix entry.
otrack::ToolPose pose_at(int i) {
  otrack::Stamp stamp;
  stamp.sequence = static_cast<std::uint64_t>(i);
  stamp.timestamp = 100.0 + 0.001 * i;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(0.3 + 0.01 * i, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(10.0 + i, -20.0 + 0.5 * i, 300.0 + 0.25 * i);
  return otrack::ToolPose::tracked_pose(stamp, T, Eigen::Vector3d(0, 0, 120), 4);
}

Eigen::Matrix4d tip_matrix(const otrack::ToolPose& p) {
  Eigen::Matrix4d m = p.T_camera_tool.matrix();
  m.block<3, 1>(0, 3) = p.tip_camera;
  return m;
}

// A port nobody listens on now (the kernel's pick for port 0).
int free_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  REQUIRE(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0);
  socklen_t len = sizeof a;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  ::close(fd);
  return ntohs(a.sin_port);
}

// Another program listening on the port.
int listening_socket(int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_ANY);
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  REQUIRE(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0);
  REQUIRE(::listen(fd, 4) == 0);
  return fd;
}

std::size_t open_descriptors() {
  return static_cast<std::size_t>(std::distance(std::filesystem::directory_iterator("/proc/self/fd"),
                                                std::filesystem::directory_iterator{}));
}

// The sink's connection news, collected across threads.
struct LogLines {
  std::mutex mutex;
  std::vector<std::string> lines;
  std::function<void(const std::string&)> sink() {
    return [this](const std::string& line) {
      std::lock_guard lock(mutex);
      lines.push_back(line);
    };
  }
  bool has(const std::string& part) {
    std::lock_guard lock(mutex);
    return std::any_of(lines.begin(), lines.end(), [&](const std::string& l) { return l.find(part) != std::string::npos; });
  }
  std::string all() {
    std::lock_guard lock(mutex);
    std::string s;
    for (const auto& l : lines) s += l + "\n";
    return s;
  }
};

template <class Condition>
bool wait_for(Condition done, std::chrono::milliseconds limit = 10s) {
  const auto end = std::chrono::steady_clock::now() + limit;
  while (!done()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(5ms);
  }
  return true;
}

otrack::IgtlOptions options(otrack::IgtlRole role, int port, LogLines& log) {
  otrack::IgtlOptions o;
  o.endpoint.role = role;
  o.endpoint.port = port;
  o.endpoint.retry = 50ms;
  o.endpoint.connect_timeout = 500ms;
  o.tool_frame = "Stylus";
  o.log = log.sink();
  return o;
}

// What a receiver got: one entry per message.
struct Received {
  std::string type, name;
  double timestamp = 0.0;
  std::vector<Eigen::Matrix4d> matrices;  // TRANSFORM: one; TDATA: one per element
  std::vector<std::string> element_names;
  int status_code = -1;
  std::string error_name;
};

// A receiver made of libopenigtlink's classes, connecting to the sink's server: reads every
// message until the stream ends (or `stop_after` messages, then hangs up).
struct LibraryReceiver {
  std::vector<Received> got;
  int bad_bodies = 0;  // CRC or size failures (counted here: Catch's assertions are for the main thread)
  std::atomic<bool> connected{false};
  std::thread thread;

  LibraryReceiver(int port, std::size_t stop_after = 0) {
    thread = std::thread([this, port, stop_after] {
      // otrack's socket, which closes its descriptor (libopenigtlink 1.11's only shuts it down).
      auto socket = otrack::detail::StreamSocket::New();
      for (int attempt = 0; attempt < 400 && socket->connect_within("127.0.0.1", port, 1s) != 0; ++attempt)
        std::this_thread::sleep_for(25ms);
      connected = true;
      auto header = igtl::MessageHeader::New();
      for (;;) {
        if (stop_after > 0 && got.size() >= stop_after) break;
        header->InitPack();
        if (socket->Receive(header->GetPackPointer(), header->GetPackSize()) != header->GetPackSize()) break;
        header->Unpack();
        Received r;
        r.type = header->GetDeviceType();
        r.name = header->GetDeviceName();
        auto ts = igtl::TimeStamp::New();
        header->GetTimeStamp(ts);
        r.timestamp = ts->GetTimeStamp();
        if (r.type == "TRANSFORM") {
          auto m = igtl::TransformMessage::New();
          m->SetMessageHeader(header);
          m->AllocatePack();
          socket->Receive(m->GetPackBodyPointer(), m->GetPackBodySize());
          if ((m->Unpack(1) & igtl::MessageHeader::UNPACK_BODY) == 0) ++bad_bodies;
          igtl::Matrix4x4 mm;
          m->GetMatrix(mm);
          r.matrices.push_back(to_eigen(mm));
        } else if (r.type == "TDATA") {
          auto m = igtl::TrackingDataMessage::New();
          m->SetMessageHeader(header);
          m->AllocatePack();
          socket->Receive(m->GetPackBodyPointer(), m->GetPackBodySize());
          if ((m->Unpack(1) & igtl::MessageHeader::UNPACK_BODY) == 0) ++bad_bodies;
          for (int i = 0; i < m->GetNumberOfTrackingDataElements(); ++i) {
            igtl::TrackingDataElement::Pointer e;
            m->GetTrackingDataElement(i, e);
            igtl::Matrix4x4 mm;
            e->GetMatrix(mm);
            r.matrices.push_back(to_eigen(mm));
            r.element_names.push_back(e->GetName());
          }
        } else {
          socket->Skip(header->GetBodySizeToRead(), 0);
        }
        got.push_back(std::move(r));
      }
      socket->close();
    });
  }
  ~LibraryReceiver() {
    if (thread.joinable()) thread.join();
  }
  void join() { thread.join(); }

  static Eigen::Matrix4d to_eigen(const igtl::Matrix4x4& m) {
    Eigen::Matrix4d e;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) e(r, c) = m[r][c];
    return e;
  }
};

// The sent matrices as the protocol carries them: float.
bool same_as_float(const Eigen::Matrix4d& got, const Eigen::Matrix4d& sent) {
  return (got - sent.cast<float>().cast<double>()).cwiseAbs().maxCoeff() == 0.0;
}

}  // namespace

TEST_CASE("OpenIGTLink names follow PLUS's <From>To<To> and fit the protocol's 20 characters") {
  CHECK(otrack::igtl_frame_name("sphere_pointer") == "SpherePointer");
  CHECK(otrack::igtl_frame_name("stylus") == "Stylus");
  const auto n = otrack::igtl_names("Stylus");
  CHECK(n.tool == "StylusToTracker");
  CHECK(n.tip == "StylusTipToTracker");
  CHECK(n.tdata == "Tracker");
  CHECK(otrack::igtl_names("Tool").tool == "ToolToTracker");  // "To" before a lower-case letter does not split

  CHECK_THROWS_WITH(otrack::igtl_names("SpherePoint"), Catch::Contains("'SpherePointTipToTracker' has 23 characters") &&
                                                          Catch::Contains("--igtl-name"));
  CHECK_NOTHROW(otrack::igtl_names("SpherePoint", "Tracker", /*with_tip=*/false));  // "SpherePointToTracker": 20
  CHECK_THROWS_WITH(otrack::igtl_names("stylus"), Catch::Contains("must start with a capital"));
  CHECK_THROWS_WITH(otrack::igtl_names("AutoTo"), Catch::Contains("does not split"));
  CHECK_THROWS_WITH(otrack::igtl_names("My Tool"), Catch::Contains("letters, digits"));
  CHECK_THROWS_WITH(otrack::igtl_names(""), Catch::Contains("is empty"));
  // The sink checks when it is made, before any socket is opened.
  CHECK_THROWS_AS(otrack::IgtlSink("sphere_pointer"), std::invalid_argument);
}

TEST_CASE("A tracked frame is TRANSFORM tool, TRANSFORM tip and TDATA, as libopenigtlink unpacks them") {
  otrack::IgtlMessages messages(otrack::igtl_names("Stylus"), {});
  const otrack::ToolPose pose = pose_at(7);
  const auto& packed = messages.pack(pose);
  REQUIRE(packed.size() == 3);

  const char* types[] = {"TRANSFORM", "TRANSFORM", "TDATA"};
  const char* names[] = {"StylusToTracker", "StylusTipToTracker", "Tracker"};
  for (std::size_t i = 0; i < 3; ++i) {
    auto header = igtl::MessageHeader::New();
    header->InitPack();
    std::memcpy(header->GetPackPointer(), packed[i].data, static_cast<std::size_t>(header->GetPackSize()));
    header->Unpack();
    CHECK(std::string(header->GetDeviceType()) == types[i]);
    CHECK(std::string(header->GetDeviceName()) == names[i]);
    CHECK(header->GetBodySizeToRead() + header->GetPackSize() == packed[i].size);
    auto ts = igtl::TimeStamp::New();
    header->GetTimeStamp(ts);
    CHECK(ts->GetTimeStamp() == Approx(pose.stamp.timestamp).margin(1e-6));
  }
}

TEST_CASE("A lost tool sends nothing, or a STATUS by option, never a TRANSFORM") {
  otrack::ToolPose lost = otrack::ToolPose::lost(pose_at(1).stamp, otrack::LostReason::too_few_markers, 2);
  otrack::IgtlMessages valid_only(otrack::igtl_names("Stylus"), {});
  CHECK(valid_only.pack(lost).empty());

  otrack::IgtlMessages with_status(otrack::igtl_names("Stylus"), {.status_when_lost = true});
  auto status_of = [](const otrack::IgtlMessages::Packed& p) {
    auto header = igtl::MessageHeader::New();
    header->InitPack();
    std::memcpy(header->GetPackPointer(), p.data, static_cast<std::size_t>(header->GetPackSize()));
    header->Unpack();
    REQUIRE(std::string(header->GetDeviceType()) == "STATUS");
    CHECK(std::string(header->GetDeviceName()) == "StylusToTracker");
    auto status = igtl::StatusMessage::New();
    status->SetMessageHeader(header);
    status->AllocatePack();
    std::memcpy(status->GetPackBodyPointer(), static_cast<const char*>(p.data) + header->GetPackSize(),
                static_cast<std::size_t>(status->GetPackBodySize()));
    REQUIRE((status->Unpack(1) & igtl::MessageHeader::UNPACK_BODY) != 0);
    return std::make_pair(status->GetCode(), std::string(status->GetErrorName()));
  };
  const auto& first = with_status.pack(lost);
  REQUIRE(first.size() == 1);
  CHECK(status_of(first[0]) == std::make_pair(int{igtl::StatusMessage::STATUS_NOT_FOUND}, std::string("too_few_markers")));
  const auto& back = with_status.pack(pose_at(2));  // tracked again: STATUS OK, then the three
  REQUIRE(back.size() == 4);
  CHECK(status_of(back[0]).first == igtl::StatusMessage::STATUS_OK);
  CHECK(with_status.pack(pose_at(3)).size() == 3);  // OK is said once
}

TEST_CASE("As a server, every pose reaches a receiver that keeps up, in order, to float precision") {
  LogLines log;
  const int port = free_port();
  auto o = options(otrack::IgtlRole::server, port, log);
  // Room for every pose: on a loaded test machine the sender may be kept off the CPU longer
  // than the default queue's 128 ms; bench_igtl measures the default queue at 1 kHz for 10 s.
  o.max_queued = 1000;
  otrack::IgtlSink sink("stylus", o);
  CHECK(log.has("listening on port " + std::to_string(port)));
  LibraryReceiver receiver(port);
  REQUIRE(wait_for([&] { return sink.stats().connections == 1; }));

  // 1,000 poses at 1 kHz, the tracker's rate: the receiver is expected to keep up.
  const int n = 1000;
  auto next = std::chrono::steady_clock::now();
  for (int i = 0; i < n; ++i) {
    sink.consume(pose_at(i));
    next += 1ms;
    std::this_thread::sleep_until(next);
  }
  sink.finalize();  // sends what is queued, then closes: the receiver sees the stream end
  receiver.join();

  const auto st = sink.stats();
  CHECK(receiver.bad_bodies == 0);
  CHECK(st.frames == n);
  CHECK(st.dropped == 0);
  CHECK(st.sent == n);
  REQUIRE(receiver.got.size() == 3 * n);
  for (int i = 0; i < n; ++i) {
    const otrack::ToolPose p = pose_at(i);
    const Received& tool = receiver.got[static_cast<std::size_t>(3 * i)];
    const Received& tip = receiver.got[static_cast<std::size_t>(3 * i + 1)];
    const Received& tdata = receiver.got[static_cast<std::size_t>(3 * i + 2)];
    INFO("pose " << i);
    REQUIRE(tool.name == "StylusToTracker");
    REQUIRE(tip.name == "StylusTipToTracker");
    REQUIRE(tdata.type == "TDATA");
    REQUIRE(tdata.element_names == std::vector<std::string>{"StylusToTracker", "StylusTipToTracker"});
    REQUIRE(same_as_float(tool.matrices.at(0), p.T_camera_tool.matrix()));
    REQUIRE(same_as_float(tip.matrices.at(0), tip_matrix(p)));
    REQUIRE(same_as_float(tdata.matrices.at(0), p.T_camera_tool.matrix()));
    REQUIRE(same_as_float(tdata.matrices.at(1), tip_matrix(p)));
    REQUIRE(tool.timestamp == Approx(p.stamp.timestamp).margin(1e-6));
  }
}

TEST_CASE("A receiver that goes away mid-run is dropped, tracking goes on, the next one gets the stream") {
  LogLines log;
  const int port = free_port();
  otrack::IgtlSink sink("stylus", options(otrack::IgtlRole::server, port, log));
  {
    LibraryReceiver first(port, /*stop_after=*/30);  // hangs up after 10 poses
    REQUIRE(wait_for([&] { return sink.stats().connections == 1; }));
    int i = 0;
    // Keep sending until the sink notices the hang-up (a send after the peer's close fails).
    REQUIRE(wait_for([&] {
      sink.consume(pose_at(i++));
      std::this_thread::sleep_for(1ms);
      return sink.stats().disconnects == 1;
    }));
  }
  CHECK(log.has("went away"));
  LibraryReceiver second(port);
  REQUIRE(wait_for([&] { return sink.stats().connections == 2; }));
  for (int i = 0; i < 50; ++i) sink.consume(pose_at(5000 + i));
  sink.finalize();
  second.join();
  REQUIRE(second.got.size() >= 150);
  CHECK(same_as_float(second.got.back().matrices.at(0), pose_at(5049).T_camera_tool.matrix()));
}

TEST_CASE("Receivers that come and go leave no descriptor open (libopenigtlink 1.11 leaks one each)") {
  LogLines log;
  const int port = free_port();
  otrack::IgtlSink sink("stylus", options(otrack::IgtlRole::server, port, log));
  const auto cycle = [&](std::size_t k) {
    LibraryReceiver r(port, /*stop_after=*/3);
    REQUIRE(wait_for([&] { return sink.stats().connections == k; }));
    int i = 0;
    REQUIRE(wait_for([&] {
      sink.consume(pose_at(i++));
      std::this_thread::sleep_for(1ms);
      return sink.stats().disconnects == k;
    }));
  };
  cycle(1);
  const std::size_t before = open_descriptors();
  for (std::size_t k = 2; k <= 11; ++k) cycle(k);
  CHECK(open_descriptors() == before);
  sink.finalize();
}

TEST_CASE("A server restarted on its port listens at once, though the last run's connections wait in TIME_WAIT") {
  const int port = free_port();
  for (int run = 0; run < 2; ++run) {
    LogLines log;
    otrack::IgtlSink sink("stylus", options(otrack::IgtlRole::server, port, log));
    INFO(log.all());
    REQUIRE(log.has("listening on port " + std::to_string(port)));
    LibraryReceiver r(port);
    REQUIRE(wait_for([&] { return sink.stats().connections == 1; }));
    sink.consume(pose_at(run));
    sink.finalize();  // otrack closes first: its side of the connection goes to TIME_WAIT
  }
}

TEST_CASE("A port in use is said, tracking goes on, and the sink listens once the port is free") {
  LogLines log;
  const int port = free_port();
  const int blocker = listening_socket(port);
  otrack::IgtlSink sink("stylus", options(otrack::IgtlRole::server, port, log));
  CHECK(log.has("cannot listen on port " + std::to_string(port) + " (Address already in use)"));
  for (int i = 0; i < 20; ++i) sink.consume(pose_at(i));
  ::close(blocker);
  CHECK(wait_for([&] { return log.has("listening on port"); }));
  sink.finalize();
  const auto st = sink.stats();
  CHECK(st.frames == 20);
  CHECK(st.sent == 0);
  CHECK(st.no_receiver == 20);
}

TEST_CASE("As a client, a server that is not there is said and retried, and nothing waits for it") {
  LogLines log;
  const int port = free_port();  // nobody listens: the connection is refused
  otrack::IgtlSink sink("stylus", options(otrack::IgtlRole::client, port, log));
  for (int i = 0; i < 100; ++i) sink.consume(pose_at(i));
  REQUIRE(wait_for([&] { return log.has("cannot connect to 127.0.0.1:" + std::to_string(port)); }));
  CHECK(log.has("Connection refused"));
  sink.finalize();
  CHECK(sink.stats().sent == 0);
  CHECK(sink.stats().no_receiver + sink.stats().dropped == 100);

  // A receiver's server that comes up later gets the stream.
  LogLines log2;
  otrack::IgtlSink late("stylus", options(otrack::IgtlRole::client, port, log2));
  auto server = igtl::ServerSocket::New();
  REQUIRE(server->CreateServer(port) == 0);
  igtl::ClientSocket::Pointer accepted;
  REQUIRE(wait_for([&] { return (accepted = server->WaitForConnection(10)).IsNotNull(); }));
  REQUIRE(wait_for([&] { return late.stats().connections == 1; }));
  late.consume(pose_at(3));
  late.finalize();
  auto header = igtl::MessageHeader::New();
  header->InitPack();
  REQUIRE(accepted->Receive(header->GetPackPointer(), header->GetPackSize()) == header->GetPackSize());
  header->Unpack();
  CHECK(std::string(header->GetDeviceName()) == "StylusToTracker");
}

TEST_CASE("As a client, a server that does not answer is given up after connect_timeout, and retried") {
  // A listening socket whose accept queue is full drops the handshake, as a host that is
  // switched off or behind a firewall does: connect() would wait about two minutes.
  const int port = free_port();
  const int silent = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  REQUIRE(::bind(silent, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0);
  REQUIRE(::listen(silent, 0) == 0);
  std::vector<int> queued;
  for (int i = 0; i < 4; ++i) {
    queued.push_back(::socket(AF_INET, SOCK_STREAM, 0));
    ::fcntl(queued.back(), F_SETFL, O_NONBLOCK);
    ::connect(queued.back(), reinterpret_cast<sockaddr*>(&a), sizeof a);
  }
  LogLines log;
  const auto start = std::chrono::steady_clock::now();
  otrack::IgtlSink sink("stylus", options(otrack::IgtlRole::client, port, log));  // connect_timeout 500 ms
  // Not a speed check: the kernel's own limit is about 127 s; 30 s tells the bound is there.
  CHECK(std::chrono::steady_clock::now() - start < 30s);
  CHECK(log.has("cannot connect to 127.0.0.1:" + std::to_string(port) + " (no answer)"));
  for (int i = 0; i < 50; ++i) sink.consume(pose_at(i));
  sink.finalize();
  CHECK(sink.stats().sent == 0);
  for (const int fd : queued) ::close(fd);
  ::close(silent);
}

#if defined(OTRACK_IGTL_RECEIVE_SERVER) && defined(OTRACK_IGTL_TRACKING_DATA_CLIENT)
namespace {

// One of OpenIGTLink's example programs, run under `timeout` (they loop forever), its
// output (they print to stderr) in a file.
struct Peer {
  pid_t pid = -1;
  otrack_test::TempDir dir;
  std::string out;
  explicit Peer(std::vector<std::string> args) {
    out = (dir.dir / "out.txt").string();
    args.insert(args.begin(), {"timeout", "30"});
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&actions, 1, 2);
    REQUIRE(posix_spawnp(&pid, "timeout", &actions, nullptr, argv.data(), environ) == 0);
    posix_spawn_file_actions_destroy(&actions);
  }
  ~Peer() { stop(); }
  void stop() {
    if (pid <= 0) return;
    ::kill(pid, SIGTERM);
    int status = 0;
    ::waitpid(pid, &status, 0);
    pid = -1;
  }
  bool exited_within(std::chrono::milliseconds limit) {
    int status = 0;
    const bool done = wait_for([&] { return ::waitpid(pid, &status, WNOHANG) == pid; }, limit);
    if (done) pid = -1;
    return done;
  }
  std::vector<std::string> lines() const {
    std::istringstream in(otrack_test::read_text(out));
    std::vector<std::string> v;
    for (std::string l; std::getline(in, l);) v.push_back(l);
    return v;
  }
};

// igtl::PrintMatrix's four rows "a, b, c, d" after a line of '='; NaNs while the peer has
// not written them all yet.
Eigen::Matrix4d read_matrix(const std::vector<std::string>& lines, std::size_t& i) {
  while (i < lines.size() && lines[i].rfind("=============", 0) != 0) ++i;
  ++i;
  Eigen::Matrix4d m = Eigen::Matrix4d::Constant(std::nan(""));
  for (int r = 0; r < 4 && i < lines.size(); ++r, ++i) {
    std::string row = lines[i];
    std::replace(row.begin(), row.end(), ',', ' ');
    std::istringstream in(row);
    for (int c = 0; c < 4; ++c) in >> m(r, c);
  }
  return m;
}

// The example programs print with the stream's 6 significant digits.
bool same_as_printed(const Eigen::Matrix4d& printed, const Eigen::Matrix4d& sent) {
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c)
      if (!(std::abs(printed(r, c) - sent(r, c)) <= 5e-6 * std::max(1.0, std::abs(sent(r, c))))) return false;
  return true;
}

}  // namespace

TEST_CASE("OpenIGTLink's ReceiveServer prints the timestamps and matrices otrack sends, and drops nothing while connected") {
  LogLines log;
  const int port = free_port();
  Peer peer({OTRACK_IGTL_RECEIVE_SERVER, std::to_string(port)});
  otrack::IgtlSink sink("stylus", options(otrack::IgtlRole::client, port, log));
  REQUIRE(wait_for([&] { return sink.stats().connections == 1; }));
  const int n = 30;  // 90 messages: ReceiveServer hangs up after 100 on one connection
  for (int i = 0; i < n; ++i) sink.consume(pose_at(i));
  REQUIRE(wait_for([&] {
    const auto l = peer.lines();
    return std::count(l.begin(), l.end(), "Receiving TRANSFORM data type.") == 2 * n;
  }));
  sink.finalize();
  peer.stop();

  const auto lines = peer.lines();
  std::vector<double> stamps;
  std::vector<Eigen::Matrix4d> matrices;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (lines[i].rfind("Time stamp: ", 0) == 0) stamps.push_back(std::stod(lines[i].substr(12)));
    if (lines[i] == "Receiving TRANSFORM data type.") matrices.push_back(read_matrix(lines, i));
  }
  REQUIRE(matrices.size() == 2 * n);
  REQUIRE(stamps.size() == 3 * n);  // TDATA too: ReceiveServer skips its body, after the stamp
  for (int i = 0; i < n; ++i) {
    INFO("pose " << i);
    CHECK(same_as_printed(matrices[static_cast<std::size_t>(2 * i)], pose_at(i).T_camera_tool.matrix()));
    CHECK(same_as_printed(matrices[static_cast<std::size_t>(2 * i + 1)], tip_matrix(pose_at(i))));
    CHECK(stamps[static_cast<std::size_t>(3 * i)] == Approx(pose_at(i).stamp.timestamp).margin(1e-6));
  }
}

TEST_CASE("When ReceiveServer hangs up (it does after 100 messages), otrack reconnects and goes on") {
  LogLines log;
  const int port = free_port();
  Peer peer({OTRACK_IGTL_RECEIVE_SERVER, std::to_string(port)});
  otrack::IgtlSink sink("stylus", options(otrack::IgtlRole::client, port, log));
  REQUIRE(wait_for([&] { return sink.stats().connections == 1; }));
  int i = 0;
  REQUIRE(wait_for([&] {
    sink.consume(pose_at(i++));
    std::this_thread::sleep_for(2ms);
    return sink.stats().connections >= 2;
  }));
  CHECK(log.has("lost the connection to 127.0.0.1:" + std::to_string(port)));
  const int last = i + 10;
  for (; i < last; ++i) sink.consume(pose_at(i));
  const auto reached_last = [&] {
    const auto l = peer.lines();
    std::size_t k = 0;
    Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
    for (; k < l.size(); ++k)
      if (l[k] == "Receiving TRANSFORM data type.") m = read_matrix(l, k);
    return same_as_printed(m, tip_matrix(pose_at(last - 1)));
  };
  CHECK(wait_for(reached_last));
  sink.finalize();
}

TEST_CASE("OpenIGTLink's TrackingDataClient, connected to otrack's server, prints the TDATA names and matrices") {
  LogLines log;
  const int port = free_port();
  otrack::IgtlSink sink("stylus", options(otrack::IgtlRole::server, port, log));
  Peer peer({OTRACK_IGTL_TRACKING_DATA_CLIENT, "127.0.0.1", std::to_string(port), "10"});
  REQUIRE(wait_for([&] { return sink.stats().connections == 1; }));
  const int n = 20;
  for (int i = 0; i < n; ++i) sink.consume(pose_at(i));
  sink.finalize();  // closes the connection: the client prints "Connection closed." and exits
  REQUIRE(peer.exited_within(10s));

  const auto lines = peer.lines();
  std::vector<std::string> names;
  std::vector<Eigen::Matrix4d> matrices;
  int transforms = 0;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (lines[i] == "Receiving : TRANSFORM") ++transforms;
    if (lines[i].rfind(" Name       : ", 0) == 0) {
      names.push_back(lines[i].substr(14));
      matrices.push_back(read_matrix(lines, i));
    }
  }
  CHECK(transforms == 2 * n);
  REQUIRE(names.size() == 2 * n);
  for (int i = 0; i < n; ++i) {
    INFO("pose " << i);
    CHECK(names[static_cast<std::size_t>(2 * i)] == "StylusToTracker");
    CHECK(names[static_cast<std::size_t>(2 * i + 1)] == "StylusTipToTracker");
    CHECK(same_as_printed(matrices[static_cast<std::size_t>(2 * i)], pose_at(i).T_camera_tool.matrix()));
    CHECK(same_as_printed(matrices[static_cast<std::size_t>(2 * i + 1)], tip_matrix(pose_at(i))));
  }
  CHECK(lines.back() == "Connection closed.");
}

TEST_CASE("ReceiveServer prints the STATUS otrack sends for a lost tool, and OK when it is back") {
  LogLines log;
  const int port = free_port();
  Peer peer({OTRACK_IGTL_RECEIVE_SERVER, std::to_string(port)});
  auto o = options(otrack::IgtlRole::client, port, log);
  o.content.status_when_lost = true;
  otrack::IgtlSink sink("stylus", o);
  REQUIRE(wait_for([&] { return sink.stats().connections == 1; }));
  sink.consume(otrack::ToolPose::lost(pose_at(0).stamp, otrack::LostReason::no_consistent_match, 3));
  sink.consume(pose_at(1));
  REQUIRE(wait_for([&] {
    const auto l = peer.lines();
    return std::count(l.begin(), l.end(), "Receiving TRANSFORM data type.") == 2;
  }));
  sink.finalize();
  peer.stop();
  const std::string out = otrack_test::read_text(peer.out);
  CHECK(out.find(" Code      : 4\n") != std::string::npos);  // NOT_FOUND
  CHECK(out.find(" Error Name: no_consistent_match\n") != std::string::npos);
  CHECK(out.find(" Status    : StylusToTracker lost: no_consistent_match") != std::string::npos);
  CHECK(out.find(" Code      : 1\n") != std::string::npos);  // OK
}
#endif
