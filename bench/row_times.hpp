#pragma once
// The rows of a benchmark run, kept by name as the console prints them, so that a program
// can print ratios between rows of the same run (these machines are noisy: absolute times
// do not compare across runs).
#include <map>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

class RowTimes : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    // With --benchmark_repetitions, a row's median stands for it (after its repetitions).
    for (const auto& r : runs)
      if (r.run_type == Run::RT_Iteration || (r.run_type == Run::RT_Aggregate && r.aggregate_name == "median")) {
        cpu_[r.run_name.str()] = r.GetAdjustedCPUTime();
        real_[r.run_name.str()] = r.GetAdjustedRealTime();
      }
    ConsoleReporter::ReportRuns(runs);
  }

  // CPU or wall time per iteration, in the row's unit, of the row named `name` exactly or
  // followed by "/..." (its arguments, "/min_time:1.000", "/real_time"); 0 if it did not run.
  [[nodiscard]] double cpu(const std::string& name) const { return find(cpu_, name); }
  [[nodiscard]] double real(const std::string& name) const { return find(real_, name); }

 private:
  static double find(const std::map<std::string, double>& rows, const std::string& name) {
    for (auto it = rows.lower_bound(name); it != rows.end() && it->first.compare(0, name.size(), name) == 0; ++it)
      if (it->first.size() == name.size() || it->first[name.size()] == '/') return it->second;
    return 0.0;
  }
  std::map<std::string, double> cpu_, real_;
};
