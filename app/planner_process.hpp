#pragma once
// A planner in another process (calmride drive --planner-cmd): the command runs
// under /bin/sh in its own process group, its stdin and stdout one socket to
// calmride (JSON lines, docs/PROTOCOL.md), its stderr calmride's. Every wait has
// a deadline, so a stuck, crashed or flooding planner never stalls the drive.
// Between calmride and the shell sits a keeper process, the subreaper of all the
// planner starts: when the planner ends, the keeper kills what it left running,
// also what left its process group (setsid, double forks), and then ends as the
// planner did (its exit code or signal).
#include <chrono>
#include <cstddef>
#include <string>
#include <sys/types.h>

namespace calmride::app {

class PlannerProcess {
 public:
  using Clock = std::chrono::steady_clock;
  explicit PlannerProcess(const std::string& command);
  ~PlannerProcess();  // ends the process (see close)
  PlannerProcess(const PlannerProcess&) = delete;
  PlannerProcess& operator=(const PlannerProcess&) = delete;

  enum class Read { line, timeout, closed, too_long };
  // One line (without its newline) into `line`, waiting until `deadline` at most.
  // closed: the planner closed its output (exited or crashed); too_long: a line
  // beyond max_line_bytes, whose rest is skipped.
  Read read_line(std::string& line, Clock::time_point deadline);
  // Whether `text` (plus a newline) went out before `deadline`; false when the
  // planner does not read its input or is gone.
  bool write_line(const std::string& text, Clock::time_point deadline);
  // Discards the lines already waiting (answers that came too late, unasked
  // output), at most max_drain_bytes; returns how many lines were discarded.
  int discard_pending();
  // Ends the process: closes its input, waits up to `grace` for it to exit, then
  // SIGTERM, then SIGKILL to its process group. Idempotent.
  void close(std::chrono::milliseconds grace = std::chrono::milliseconds(2000));
  // How the process ended ("exit code 3", "killed by signal 9"), or "running".
  std::string exit_status();

  static constexpr std::size_t max_line_bytes = 16u << 20;
  static constexpr std::size_t max_drain_bytes = 1u << 20;

 private:
  bool fill(Clock::time_point deadline);  // reads what arrives until deadline; false when nothing came
  bool reap(bool wait);

  pid_t pid_ = -1;
  int fd_ = -1;
  bool eof_ = false, skipping_ = false;
  std::string buffer_;
  int status_ = 0;
  bool reaped_ = false;
};

}  // namespace calmride::app
