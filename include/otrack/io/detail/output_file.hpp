#pragma once
// A text file that sink stages write into with std::fprintf: no std::string is built per
// line, so that a sink costs no heap allocation per frame (only the C stream's one buffer).
//
// What was written is handed to the operating system at least once a second (after_write,
// fflush), so that a run killed outright (SIGKILL, a crash) leaves its log up to the last
// second. (Not fsync: a power cut may still lose what the kernel had not yet written.)
//
// Owns the FILE*, so a stage holding one is movable (pipelines move their stages) and not
// copyable (two owners would close the file twice).

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <system_error>
#include <utility>

#include <otrack/io/errors.hpp>

namespace otrack::detail {

class OutputFile {
 public:
  // Opens (truncates) the file; throws FileError saying why it cannot.
  explicit OutputFile(std::filesystem::path path) : path_(std::move(path)) {
    file_.reset(std::fopen(path_.c_str(), "w"));
    if (!file_) throw FileError(path_, concat("cannot open for writing: ", std::generic_category().message(errno)));
  }

  // The stream to write into; throws if this object was moved from (writing to nullptr
  // would crash far from the cause).
  [[nodiscard]] std::FILE* get(const char* who) const {
    if (!file_) throw std::logic_error(std::string(who) + ": used after it was moved from or closed");
    return file_.get();
  }

  // A negative fprintf/fputs result is a failed write (disk full, ...): throw, so that a log
  // never ends early without anyone noticing.
  void check(int result) const {
    if (result < 0) throw FileError(path_, concat("write failed: ", std::generic_category().message(errno)));
  }

  // Call after each record: flushes when the last flush is a second old.
  void after_write(std::chrono::steady_clock::time_point now) {
    if (now - last_flush_ < std::chrono::seconds(1)) return;
    flush();
    last_flush_ = now;
  }

  void flush() const {
    if (file_ && std::fflush(file_.get()) != 0)
      throw FileError(path_, concat("write failed: ", std::generic_category().message(errno)));
  }
  // For finalize() and destructors, which must not throw.
  void flush_noexcept() const noexcept {
    if (file_) std::fflush(file_.get());
  }

  // Flushes and closes; throws FileError if the data did not reach the file.
  void close() {
    if (!file_) return;
    std::FILE* f = file_.release();
    const bool failed = std::ferror(f) != 0;
    if (std::fclose(f) != 0 || failed)
      throw FileError(path_, concat("write failed: ", std::generic_category().message(errno)));
  }

  [[nodiscard]] bool is_open() const noexcept { return file_ != nullptr; }
  [[nodiscard]] const std::filesystem::path& path() const noexcept { return path_; }

 private:
  struct Close {
    void operator()(std::FILE* f) const noexcept { std::fclose(f); }
  };
  std::filesystem::path path_;
  std::unique_ptr<std::FILE, Close> file_;
  std::chrono::steady_clock::time_point last_flush_ = std::chrono::steady_clock::now();
};

}  // namespace otrack::detail
