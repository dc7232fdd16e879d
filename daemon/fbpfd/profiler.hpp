// fbpfd's latency profile (docs/profiling.md): per-stage latency histograms stamped by the RT
// threads all the time (a few histogram records per frame and per tick), and, while a profile
// session runs, a trace of every frame through the threads (Chrome trace-event JSON, which
// ui.perfetto.dev opens) with flows following each frame from its capture to the radio packet of
// the first setpoint computed from it.
//
// A session is `fbpfd --profile DIR` (the whole run) or `fbpfctl profile start` ... `stop`.
// Starting one moves the session counter: each histogram's owner empties it at its next record
// (core/rt/session_histogram.hpp), so a session's histograms hold that session's records only.
// The trace rings are per writer thread and preallocated; the log thread drains them into its
// own memory every turn, so a session may outlast the rings; report and stop write the files.
//
// Thread context: the stage histograms and trace buffers from their owner threads (noted per
// stage; RT: no allocation, lock or system call); start(), stop(), report(), drain() from the
// normal threads (command, log, main), serialized by a mutex of their own.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <mutex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/common/expected.hpp"
#include "core/rt/session_histogram.hpp"
#include "core/rt/trace_buffer.hpp"
#include "drivers/radio/radio_worker.hpp"

namespace fbpf::daemon {

// The stages, in the order the table lists them.
enum class Stage : int {
  kCaptureKernel,  // vision thread: a frame's kernel buffer stamp → dequeued by the capture thread
  kCaptureQueue,   // vision thread: dequeued → taken by the vision thread
  kVision,         // vision thread: taken → result published
  kVisionTrack,    // vision thread: the tracker's pyramid and LK (part of vision)
  kVisionModel,    // vision thread: undistortion and the inlier test (part of vision)
  kVisionDetect,   // vision thread: Shi-Tomasi detection (part of vision)
  kControlWake,    // control thread: wake-up latency (woke − deadline)
  kControlStep,    // control thread: woke → setpoint published (the whole tick)
  kFrameToSetpoint,  // control thread: frame stamp → the first setpoint computed from it published
  kRadioPublish,     // radio thread: setpoint published → its exchange done
  kRadioExchange,    // radio thread: one setpoint exchange (bulk OUT and ack, or the UDP send)
  kMocapSystem,      // control thread: Motive's reported system latency (exposure → transmit)
  kMocapSoftware,    // control thread: Motive's reported software latency
  kMocapArrival,     // control thread: the datagram's arrival → taken by the control tick
  kE2eFrame,         // radio thread: frame stamp → first setpoint computed from it sent
  kE2eMocap,         // radio thread: mocap mid-exposure → first setpoint that used it sent
};
inline constexpr int kStageCount = 16;

struct StageInfo {
  const char* name;    // "capture.kernel"
  const char* thread;  // the thread that records it
  const char* what;    // from → to
};
[[nodiscard]] const StageInfo& stage_info(Stage stage);

class Profiler {
 public:
  // Allocates the trace rings (trace_capacity events each); traces start disabled.
  explicit Profiler(std::size_t trace_capacity = 16384);
  Profiler(const Profiler&) = delete;
  Profiler& operator=(const Profiler&) = delete;

  // ---- RT side ----
  // The histogram of `stage`: record() only on the stage's thread (stage_info().thread).
  [[nodiscard]] core::rt::SessionHistogram& at(Stage stage);
  [[nodiscard]] const core::rt::SessionHistogram& at(Stage stage) const;
  // Each writer thread's trace rings. The vision thread writes `capture` and `vision`, the
  // control thread `control` and `mocap`, the radio thread the radio profile's.
  core::rt::TraceBuffer capture_trace, vision_trace, control_trace, mocap_trace, radio_trace;
  // Handed to the radio worker (WorkerOptions::profile); its trace is radio_trace.
  drivers::radio::RadioProfile radio;
  // Any thread: whether a session is recording traces (the RT threads record flows only then).
  [[nodiscard]] bool tracing() const noexcept { return tracing_.load(std::memory_order_relaxed); }

  // ---- normal threads ----
  // Starts a session writing into `dir` (created when missing; the error names it).
  // `overruns_now`: the control loop's overrun count, the session's baseline.
  Expected<nlohmann::json> start(const std::filesystem::path& dir, std::uint64_t overruns_now,
                                 std::int64_t now_ns);
  // Ends the session and writes its files; the reply object names them and carries the table.
  Expected<nlohmann::json> stop(std::uint64_t overruns_now, std::int64_t now_ns);
  // The table of the session running (or of the last one, or of the run so far when none ran)
  // and its files written now, the session going on.
  Expected<nlohmann::json> report(std::uint64_t overruns_now, std::int64_t now_ns);
  // Log thread: moves the events recorded since the last drain into the session's memory.
  void drain();
  [[nodiscard]] bool active() const;

 private:
  nlohmann::json table(std::uint64_t overruns_now, std::int64_t now_ns) const;
  Expected<nlohmann::json> write_files(std::uint64_t overruns_now, std::int64_t now_ns);
  void drain_locked();
  // at()'s body for both constnesses.
  template <class Self>
  static auto& stage_of(Self& self, Stage stage);

  std::atomic<std::uint64_t> session_{0};
  std::atomic<bool> tracing_{false};
  std::array<core::rt::SessionHistogram, kStageCount> stages_;

  mutable std::mutex mutex_;  // normal threads only
  bool active_ = false;
  std::filesystem::path dir_;
  std::int64_t start_ns_ = 0;
  std::int64_t end_ns_ = 0;
  std::uint64_t overruns_start_ = 0;
  std::uint64_t overruns_end_ = 0;
  struct Drained {
    core::rt::TraceBuffer* buffer = nullptr;
    const char* thread = "";
    std::uint64_t next_index = 0;  // the first event index not drained yet
    std::uint64_t lost = 0;        // overwritten before a drain took them
    std::vector<core::rt::TraceEvent> events;
  };
  std::array<Drained, 5> drained_;
  std::uint64_t trace_dropped_ = 0;  // beyond kMaxDrainedEvents
};

}  // namespace fbpf::daemon
