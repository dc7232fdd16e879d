// Every fbpf benchmark program ends its output with one line `summary: key=value ...`, so that
// results can be compared run to run. This runs the registered benchmarks with Google
// Benchmark's console output, records each benchmark's median (or its single run), and prints
// the summary built by the caller from those figures.
#pragma once

#include <functional>
#include <map>
#include <string>

#include <benchmark/benchmark.h>

namespace fbpf::bench {

struct Figure {
  double real_ns = 0.0;  // real time per iteration, nanoseconds
  double cpu_ns = 0.0;
  std::map<std::string, double> counters;
};

// Keyed by the benchmark's name without the aggregate suffix ("BM_vbar/100").
using Figures = std::map<std::string, Figure>;

// Parses Google Benchmark's flags, runs every registered benchmark, then prints
// "summary: " + summarize(figures). Returns the process exit code.
int run_with_summary(int argc, char** argv,
                     const std::function<std::string(const Figures&)>& summarize);

// run_with_summary() with the repetitions interleaved at random unless the command line says
// otherwise: a shared machine's load then falls on every contender alike.
int run_interleaved_with_summary(int argc, char** argv,
                                 const std::function<std::string(const Figures&)>& summarize);

// How fbpf benchmarks report, for Apply(): the median (and spread) of `Repetitions` runs in
// `Unit`, without the single runs; the summary reads the median.
template <int Repetitions, benchmark::TimeUnit Unit>
void median_of(benchmark::internal::Benchmark* b) {
  b->Unit(Unit)->Repetitions(Repetitions)->ReportAggregatesOnly(true);
}

// A figure by name, or NaN when that benchmark did not run (filtered out).
double real_ns(const Figures& figures, const std::string& name);
double cpu_ns(const Figures& figures, const std::string& name);
double counter(const Figures& figures, const std::string& name, const std::string& counter);

}  // namespace fbpf::bench
