#include "bench/summary.hpp"

#include <cmath>
#include <iostream>
#include <limits>
#include <string>
#include <vector>

#include <unistd.h>

namespace fbpf::bench {

namespace {

double to_ns(double value, benchmark::TimeUnit unit) {
  switch (unit) {
    case benchmark::kNanosecond:
      return value;
    case benchmark::kMicrosecond:
      return value * 1e3;
    case benchmark::kMillisecond:
      return value * 1e6;
    case benchmark::kSecond:
      return value * 1e9;
  }
  return value;
}

class RecordingReporter : public benchmark::ConsoleReporter {
 public:
  // Colour only on a terminal: piped output must keep `summary:` at the start of its line.
  explicit RecordingReporter(Figures& figures)
      : ConsoleReporter(isatty(STDOUT_FILENO) != 0 ? OO_ColorTabular : OO_Tabular),
        figures_(figures) {}

  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& run : runs) {
      const bool median = run.run_type == Run::RT_Aggregate && run.aggregate_name == "median";
      const bool single = run.run_type == Run::RT_Iteration;
      if (!median && !single) {
        continue;
      }
      std::string name = run.run_name.str();
      if (const auto at = name.find("/repeats:"); at != std::string::npos) {
        name.erase(at, name.find('/', at + 1) - at);  // "BM_x/100/repeats:5" -> "BM_x/100"
      }
      if (median || !medians_[name]) {
        Figure& f = figures_[name];
        f.real_ns = to_ns(run.GetAdjustedRealTime(), run.time_unit);
        f.cpu_ns = to_ns(run.GetAdjustedCPUTime(), run.time_unit);
        for (const auto& [key, c] : run.counters) {
          f.counters[key] = c.value;
        }
        medians_[name] = medians_[name] || median;
      }
    }
  }

 private:
  Figures& figures_;
  std::map<std::string, bool> medians_;
};

}  // namespace

double real_ns(const Figures& figures, const std::string& name) {
  const auto it = figures.find(name);
  return it == figures.end() ? std::numeric_limits<double>::quiet_NaN() : it->second.real_ns;
}

double cpu_ns(const Figures& figures, const std::string& name) {
  const auto it = figures.find(name);
  return it == figures.end() ? std::numeric_limits<double>::quiet_NaN() : it->second.cpu_ns;
}

double counter(const Figures& figures, const std::string& name, const std::string& key) {
  const auto it = figures.find(name);
  if (it == figures.end()) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  const auto c = it->second.counters.find(key);
  return c == it->second.counters.end() ? std::numeric_limits<double>::quiet_NaN() : c->second;
}

int run_with_summary(int argc, char** argv,
                     const std::function<std::string(const Figures&)>& summarize) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) {
    return 1;
  }
  Figures figures;
  RecordingReporter reporter(figures);
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  std::cout << "summary: " << summarize(figures) << std::endl;
  return 0;
}

int run_interleaved_with_summary(int argc, char** argv,
                                 const std::function<std::string(const Figures&)>& summarize) {
  std::vector<char*> args(argv, argv + argc);
  std::string interleave = "--benchmark_enable_random_interleaving=true";
  bool given = false;
  for (int i = 1; i < argc; ++i) {
    given |= std::string(argv[i]).rfind("--benchmark_enable_random_interleaving", 0) == 0;
  }
  if (!given) {
    args.insert(args.begin() + 1, interleave.data());
  }
  return run_with_summary(static_cast<int>(args.size()), args.data(), summarize);
}

}  // namespace fbpf::bench
