#pragma once
// Progress of a long run: a bar redrawn in place on a terminal, plain lines otherwise (a
// log file or a CI job has no use for carriage returns).
//
//   otrack::Progress progress(std::cout, "fused", frames, otrack::stdout_is_terminal());
//   ... progress.update(done);  // cheap when nothing is to be shown: two compares
//   progress.finish();

#include <cstdint>
#include <cstdio>
#include <ostream>
#include <string>
#include <utility>

#if defined(__unix__) || defined(__APPLE__)
#include <unistd.h>
#endif

namespace otrack {

inline bool stdout_is_terminal() {
#if defined(__unix__) || defined(__APPLE__)
  return ::isatty(STDOUT_FILENO) == 1;
#else
  return false;
#endif
}

class Progress {
 public:
  static constexpr int kBarWidth = 30;
  static constexpr std::uint64_t kUnknownTotalStep = 100;  // frames between lines without a total

  // total 0: unknown (a recording of unknown length): a line every kUnknownTotalStep frames.
  Progress(std::ostream& out, std::string label, std::uint64_t total, bool terminal)
      : out_(&out), label_(std::move(label)), total_(total), terminal_(terminal) {
    const std::uint64_t step = terminal_ ? 100 : 10;
    next_ = total_ == 0 ? kUnknownTotalStep : (total_ + step - 1) / step;
  }

  [[nodiscard]] bool terminal() const { return terminal_; }
  [[nodiscard]] std::uint64_t total() const { return total_; }

  // `done` frames so far. A terminal bar is redrawn at each whole percent, a plain line is
  // written at each tenth (or every kUnknownTotalStep frames without a total).
  void update(std::uint64_t done) {
    done_ = done;
    if (done < next_) return;
    if (total_ == 0) {
      next_ = (done / kUnknownTotalStep + 1) * kUnknownTotalStep;
      show(-1);
      return;
    }
    const int percent = percent_of(done);
    const std::uint64_t step = terminal_ ? 100 : 10;
    const auto k = static_cast<std::uint64_t>(percent) * step / 100 + 1;  // the next step to reach
    next_ = k > step ? ~std::uint64_t{0} : (total_ * k + step - 1) / step;
    show(percent);
  }

  // The last state, and a newline after a bar.
  void finish() {
    if (finished_) return;
    finished_ = true;
    if (total_ != 0 && done_ < total_ && !terminal_) show(percent_of(done_));
    if (terminal_) {
      show(total_ == 0 ? -1 : percent_of(done_));
      *out_ << '\n';
    } else if (total_ == 0) {
      *out_ << label_ << ": " << done_ << " frames, done\n";
    }
    out_->flush();
  }

 private:
  [[nodiscard]] int percent_of(std::uint64_t done) const {
    if (total_ == 0) return 0;
    const std::uint64_t d = done > total_ ? total_ : done;
    return static_cast<int>(d * 100 / total_);
  }

  void show(int percent) {
    if (terminal_) {
      std::string bar;
      if (percent >= 0) {
        const int filled = percent * kBarWidth / 100;
        bar = "[" + std::string(static_cast<std::size_t>(filled), '#') +
              std::string(static_cast<std::size_t>(kBarWidth - filled), ' ') + "] ";
      }
      *out_ << '\r' << label_ << ' ' << bar << (percent >= 0 ? std::to_string(percent) + " % " : std::string())
            << done_ << (total_ ? "/" + std::to_string(total_) : std::string()) << " frames" << std::flush;
    } else if (percent >= 0) {
      *out_ << label_ << ": " << done_ << '/' << total_ << " frames (" << percent << " %)\n";
    } else {
      *out_ << label_ << ": " << done_ << " frames\n";
    }
  }

  std::ostream* out_;
  std::string label_;
  std::uint64_t total_ = 0;
  bool terminal_ = false;
  std::uint64_t done_ = 0;
  std::uint64_t next_ = 1;  // the next count worth showing
  bool finished_ = false;
};

}  // namespace otrack
