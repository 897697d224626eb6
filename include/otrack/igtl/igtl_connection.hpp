#pragma once
// The receivers of an OpenIGTLink stream, over libopenigtlink's sockets, in either role:
//
//   server  listens on a port (3D Slicer's and PLUS's usual setup: they connect to the
//           tracker); any number of receivers, each dropped when a send to it fails;
//   client  connects to a receiver's server (Slicer's connector in server mode), and
//           connects again when the connection is lost.
//
// A port in use or a host that does not answer is retried every `retry` period and said
// once; nothing here waits longer than `connect_timeout` or `send_timeout`. Used from one
// thread only (IgtlSink's sender thread).

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <igtlClientSocket.h>
#include <igtlServerSocket.h>

namespace otrack {

enum class IgtlRole { server, client };

struct IgtlEndpoint {
  IgtlRole role = IgtlRole::server;
  std::string host = "127.0.0.1";  // client: the receiver's server
  int port = 18944;                // OpenIGTLink's registered port
  std::chrono::milliseconds retry{1000};            // between attempts to listen or connect
  std::chrono::milliseconds connect_timeout{2000};  // client: a host that does not answer
  std::chrono::milliseconds send_timeout{1000};     // a receiver that stops reading is dropped
};

namespace detail {

// Closes a socket that could not be set up, keeping the errno of the call that failed; -1.
inline int fail_closing(int fd) {
  const int saved = errno;
  ::close(fd);
  errno = saved;
  return -1;
}

// libopenigtlink 1.11 ends a socket with shutdown() and never close(): every connection
// leaks a descriptor, and a server's port stays bound after CloseSocket(), so that no one
// can listen there again. otrack's sockets are these two subclasses, which close what they
// open and otherwise use the library's own calls.
class StreamSocket : public igtl::ClientSocket {
 public:
  using Pointer = igtl::SmartPointer<StreamSocket>;
  static Pointer New() {
    Pointer p = new StreamSocket;  // as igtlNewMacro does: the pointer holds the one reference
    p->UnRegister();
    return p;
  }

  // ConnectToServer blocks in connect() for as long as the kernel retries (about two minutes
  // for a host that drops the handshake). This is its socket creation and connect, with
  // SO_SNDTIMEO set first: Linux bounds connect() by it. 0 when connected, else -1 (errno).
  int connect_within(const char* host, int port, std::chrono::milliseconds timeout) {
    close();
    const int fd = CreateSocket();
    if (fd < 0) return -1;
    const auto us = std::chrono::duration_cast<std::chrono::microseconds>(timeout).count();
    timeval tv{};
    tv.tv_sec = static_cast<decltype(tv.tv_sec)>(us / 1000000);
    tv.tv_usec = static_cast<decltype(tv.tv_usec)>(us % 1000000);
    if (::setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv) != 0 || Connect(fd, host, port) != 0) {
      return fail_closing(fd);
    }
    m_SocketDescriptor = fd;
    return 0;
  }
  // "address:port" of the other end (the library's GetSocketAddressAndPort gives this end's).
  [[nodiscard]] std::string peer_name() const {
    sockaddr_in a{};
    socklen_t len = sizeof a;
    char text[INET_ADDRSTRLEN] = "?";
    if (::getpeername(m_SocketDescriptor, reinterpret_cast<sockaddr*>(&a), &len) != 0) return "?";
    ::inet_ntop(AF_INET, &a.sin_addr, text, sizeof text);
    return std::string(text) + ":" + std::to_string(ntohs(a.sin_port));
  }

  void adopt(int fd) {
    close();
    m_SocketDescriptor = fd;
  }
  void close() {
    const int fd = m_SocketDescriptor;
    if (fd < 0) return;
    CloseSocket();  // the library's shutdown(), so the peer sees the end at once
    ::close(fd);
  }

  // Reads and drops what the receiver sent (STT_TDATA and the like: otrack streams without
  // being asked). Unread bytes would make close() reset the connection, and the receiver
  // lose the last messages. False when the receiver has closed its end.
  bool discard_incoming() {
    char buffer[4096];
    for (;;) {
      const auto n = ::recv(m_SocketDescriptor, buffer, sizeof buffer, MSG_DONTWAIT);
      if (n > 0) continue;
      if (n == 0) return false;
      return errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR;
    }
  }

  // Ends the stream so that the receiver gets every message sent: FIN first, then what it
  // still sends is read until it closes too (or `linger` passes), then close.
  void close_gracefully(std::chrono::milliseconds linger) {
    const int fd = m_SocketDescriptor;
    if (fd < 0) return;
    ::shutdown(fd, SHUT_WR);
    const auto end = std::chrono::steady_clock::now() + linger;
    pollfd p{fd, POLLIN, 0};
    while (std::chrono::steady_clock::now() < end) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - std::chrono::steady_clock::now());
      if (::poll(&p, 1, static_cast<int>(std::max<long long>(left.count(), 1))) <= 0) break;
      if (!discard_incoming()) break;
    }
    close();
  }

 protected:
  StreamSocket() = default;
  ~StreamSocket() override { close(); }
};

class Listener : public igtl::ServerSocket {
 public:
  using Pointer = igtl::SmartPointer<Listener>;
  static Pointer New() {
    Pointer p = new Listener;
    p->UnRegister();
    return p;
  }
  // 0 when listening on the port, else -1 (errno; nothing left open). CreateServer's own
  // steps, with SO_REUSEADDR, which 1.11 does not set: without it a restarted tracker could
  // not listen for a minute, while the last run's connections sit in TIME_WAIT.
  int listen_on(int port) {
    close();
    const int fd = CreateSocket();
    if (fd < 0) return -1;
    const int on = 1;
    if (::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &on, sizeof on) != 0 || BindSocket(fd, port) != 0 ||
        Listen(fd) != 0) {
      return fail_closing(fd);
    }
    m_SocketDescriptor = fd;
    return 0;
  }
  // A receiver waiting to connect, waiting at most `ms` (>= 1) for one; null if none.
  StreamSocket::Pointer accept_within(unsigned long ms) {
    if (m_SocketDescriptor < 0 || SelectSocket(m_SocketDescriptor, std::max(ms, 1UL)) <= 0) return nullptr;
    const int fd = Accept(m_SocketDescriptor);
    if (fd < 0) return nullptr;
    auto s = StreamSocket::New();
    s->adopt(fd);
    return s;
  }
  void close() {
    const int fd = m_SocketDescriptor;
    if (fd < 0) return;
    CloseSocket();
    ::close(fd);
  }

 protected:
  Listener() = default;
  ~Listener() override { close(); }
};

}  // namespace detail

class IgtlConnection {
 public:
  using Log = std::function<void(const std::string&)>;
  using Clock = std::chrono::steady_clock;

  IgtlConnection(IgtlEndpoint endpoint, Log log) : endpoint_(std::move(endpoint)), log_(std::move(log)) {}

  // Listens or connects if it is time to try, and (server) takes in waiting receivers.
  void service(Clock::time_point now) {
    if (now >= next_read_) {
      next_read_ = now + std::chrono::milliseconds(20);
      for (auto it = receivers_.begin(); it != receivers_.end();) {
        if (it->socket->discard_incoming()) {
          ++it;
          continue;
        }
        it = drop(it, "closed the connection");
      }
    }
    if (endpoint_.role == IgtlRole::server)
      service_server(now);
    else
      service_client(now);
  }

  // Sends one message to every receiver; drops those it cannot reach. False if it reached none.
  bool send(const void* data, int size) {
    bool any = false;
    for (auto it = receivers_.begin(); it != receivers_.end();) {
      if (it->socket->Send(data, size) == 1) {
        any = true;
        ++it;
        continue;
      }
      it = drop(it, std::strerror(errno));
    }
    return any;
  }

  [[nodiscard]] std::size_t receivers() const noexcept { return receivers_.size(); }
  [[nodiscard]] bool listening() const noexcept { return server_.IsNotNull(); }
  [[nodiscard]] std::size_t connections() const noexcept { return connections_; }
  [[nodiscard]] std::size_t disconnects() const noexcept { return disconnects_; }
  [[nodiscard]] const IgtlEndpoint& endpoint() const noexcept { return endpoint_; }

  // Closes every socket (the receivers see the stream end).
  void close() {
    for (auto& r : receivers_) r.socket->close_gracefully(std::chrono::milliseconds(200));
    receivers_.clear();
    if (server_.IsNotNull()) server_->close();
    server_ = nullptr;
  }

 private:
  struct Receiver {
    detail::StreamSocket::Pointer socket;
    std::string name;  // "127.0.0.1:40312", for messages
  };

  std::vector<Receiver>::iterator drop(std::vector<Receiver>::iterator it, const std::string& why) {
    log_(endpoint_.role == IgtlRole::server
             ? "receiver " + it->name + " went away (" + why + "); still listening on port " +
                   std::to_string(endpoint_.port)
             : "lost the connection to " + it->name + " (" + why + "); reconnecting");
    it->socket->close();
    ++disconnects_;
    next_try_ = Clock::now();  // a client connects again at once; `retry` paces failed attempts
    return receivers_.erase(it);
  }

  void add(detail::StreamSocket::Pointer socket, std::string name) {
    socket->SetSendTimeout(static_cast<int>(endpoint_.send_timeout.count()));
    receivers_.push_back({std::move(socket), std::move(name)});
    ++connections_;
  }

  void service_server(Clock::time_point now) {
    if (server_.IsNull()) {
      if (now < next_try_) return;
      next_try_ = now + endpoint_.retry;
      auto server = detail::Listener::New();
      if (server->listen_on(endpoint_.port) != 0) {
        const int error = errno;
        if (!said_failure_)
          log_("cannot listen on port " + std::to_string(endpoint_.port) + " (" + std::strerror(error) +
               "); tracking goes on, retrying every " + std::to_string(endpoint_.retry.count()) + " ms");
        said_failure_ = true;
        return;
      }
      server_ = server;
      log_("listening on port " + std::to_string(endpoint_.port));
      said_failure_ = false;
    }
    if (now < next_accept_) return;
    next_accept_ = now + std::chrono::milliseconds(50);
    for (;;) {
      detail::StreamSocket::Pointer client = server_->accept_within(1);
      if (client.IsNull()) break;
      std::string name = client->peer_name();
      log_("receiver " + name + " connected");
      add(client, std::move(name));
    }
  }

  void service_client(Clock::time_point now) {
    if (!receivers_.empty() || now < next_try_) return;
    next_try_ = now + endpoint_.retry;
    auto socket = detail::StreamSocket::New();
    const std::string name = endpoint_.host + ":" + std::to_string(endpoint_.port);
    errno = 0;
    if (socket->connect_within(endpoint_.host.c_str(), endpoint_.port, endpoint_.connect_timeout) != 0) {
      const int error = errno;
      if (!said_failure_)
        log_("cannot connect to " + name + " (" +
             (error == EINPROGRESS || error == EAGAIN ? std::string("no answer")
              : error != 0                            ? std::string(std::strerror(error))
                                                      : std::string("unknown host")) +
             "); tracking goes on, retrying every " + std::to_string(endpoint_.retry.count()) + " ms");
      said_failure_ = true;
      return;
    }
    log_("connected to " + name);
    said_failure_ = false;
    add(socket, name);
  }

  IgtlEndpoint endpoint_;
  Log log_;
  detail::Listener::Pointer server_;
  std::vector<Receiver> receivers_;
  Clock::time_point next_try_{};
  Clock::time_point next_accept_{};
  Clock::time_point next_read_{};
  bool said_failure_ = false;
  std::size_t connections_ = 0;
  std::size_t disconnects_ = 0;
};

}  // namespace otrack
