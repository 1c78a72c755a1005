#include "planner_process.hpp"

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <fcntl.h>
#include <poll.h>
#include <stdexcept>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

namespace calmride::app {

namespace {

int milliseconds_until(PlannerProcess::Clock::time_point deadline) {
  const auto left =
      std::chrono::duration_cast<std::chrono::milliseconds>(deadline - PlannerProcess::Clock::now()).count();
  return static_cast<int>(std::clamp<long long>(left, 0, 1 << 30));
}

// The keeper outlives the SIGTERM that close() sends the group (the planner gets it
// too) to clean up after it; a handler, not SIG_IGN, which the planner would inherit.
void on_terminate(int) {}

// Kills every child of this process until it has none; as their subreaper, the
// descendants the planner left (double-forked, setsid) are its children by then.
// /proc/thread-self/children lists them: raw system calls only (after fork in a
// program that may have threads, nothing that allocates).
void kill_every_child() {
  for (;;) {
    char list[4096];
    ssize_t n = 0;
    if (const int fd = open("/proc/thread-self/children", O_RDONLY | O_CLOEXEC); fd >= 0) {
      n = read(fd, list, sizeof list - 1);
      ::close(fd);
    }
    bool any = false;
    long pid = 0;
    for (ssize_t i = 0; i <= n; ++i) {
      if (i < n && list[i] >= '0' && list[i] <= '9') {
        pid = 10 * pid + (list[i] - '0');
      } else if (pid > 0) {
        kill(static_cast<pid_t>(pid), SIGKILL), any = true, pid = 0;
      }
    }
    int status = 0;
    if (!any && waitpid(-1, &status, WNOHANG) <= 0) return;  // none listed, none left to reap
    while (waitpid(-1, &status, 0) > 0) {}
  }
}

// The child of fork(): a keeper that is the subreaper of the planner it starts
// (the command under /bin/sh on the socket), waits for it, kills whatever it left
// running, and ends as the planner ended (its exit code, or its signal).
[[noreturn]] void keep(const std::string& command, const int sockets[2]) {
  prctl(PR_SET_CHILD_SUBREAPER, 1);
  signal(SIGTERM, on_terminate);  // the group's SIGTERM is for the planner; the keeper cleans up
  const pid_t planner = fork();
  if (planner == 0) {
    signal(SIGTERM, SIG_DFL);
    dup2(sockets[1], STDIN_FILENO);
    dup2(sockets[1], STDOUT_FILENO);
    signal(SIGPIPE, SIG_DFL);
    execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  ::close(sockets[0]), ::close(sockets[1]);  // calmride sees the end of output when the planner's copies close
  int status = 0;
  if (planner > 0)
    while (waitpid(planner, &status, 0) < 0 && errno == EINTR) {}
  kill_every_child();
  if (planner < 0) _exit(127);
  if (WIFSIGNALED(status)) {
    signal(WTERMSIG(status), SIG_DFL);
    kill(getpid(), WTERMSIG(status));
  }
  _exit(WIFEXITED(status) ? WEXITSTATUS(status) : 1);
}

}  // namespace

PlannerProcess::PlannerProcess(const std::string& command) {
  int sockets[2];
  if (socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sockets) != 0)
    throw std::runtime_error(std::string("planner process: socketpair: ") + std::strerror(errno));
  pid_ = fork();
  if (pid_ < 0) {
    ::close(sockets[0]), ::close(sockets[1]);
    throw std::runtime_error(std::string("planner process: fork: ") + std::strerror(errno));
  }
  if (pid_ == 0) {  // the child: only async-signal-safe calls until exec
    setpgid(0, 0);
    keep(command, sockets);
  }
  setpgid(pid_, pid_);  // also from here, so the group exists before any kill
  ::close(sockets[1]);
  fd_ = sockets[0];
  fcntl(fd_, F_SETFL, fcntl(fd_, F_GETFL) | O_NONBLOCK);
}

PlannerProcess::~PlannerProcess() { close(); }

bool PlannerProcess::fill(Clock::time_point deadline) {
  if (eof_) return false;
  pollfd p{fd_, POLLIN, 0};
  const int ready = poll(&p, 1, milliseconds_until(deadline));
  if (ready <= 0) return false;
  char chunk[65536];
  const ssize_t n = recv(fd_, chunk, sizeof chunk, 0);
  if (n == 0 || (n < 0 && errno != EAGAIN && errno != EINTR)) {
    eof_ = true;
    return false;
  }
  if (n > 0) buffer_.append(chunk, static_cast<std::size_t>(n));
  return n > 0;
}

PlannerProcess::Read PlannerProcess::read_line(std::string& line, Clock::time_point deadline) {
  for (;;) {
    const std::size_t newline = buffer_.find('\n');
    if (skipping_) {  // the rest of a line that was too long
      if (newline == std::string::npos)
        buffer_.clear();
      else
        buffer_.erase(0, newline + 1), skipping_ = false;
      if (!skipping_) continue;
    } else if (newline != std::string::npos) {
      line.assign(buffer_, 0, newline);
      buffer_.erase(0, newline + 1);
      return Read::line;
    } else if (buffer_.size() > max_line_bytes) {
      buffer_.clear();
      skipping_ = true;
      return Read::too_long;
    }
    if (eof_) return Read::closed;
    if (Clock::now() >= deadline) {
      if (!fill(Clock::now())) return Read::timeout;
    } else {
      fill(deadline);  // waits for data, the deadline or the end
    }
  }
}

bool PlannerProcess::write_line(const std::string& text, Clock::time_point deadline) {
  const std::string out = text + "\n";
  std::size_t sent = 0;
  while (sent < out.size()) {
    const ssize_t n = send(fd_, out.data() + sent, out.size() - sent, MSG_NOSIGNAL);
    if (n > 0) {
      sent += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno != EAGAIN && errno != EINTR) return false;  // gone (EPIPE, ECONNRESET)
    pollfd p{fd_, POLLOUT, 0};
    if (poll(&p, 1, milliseconds_until(deadline)) <= 0) return false;
  }
  return true;
}

int PlannerProcess::discard_pending() {
  std::size_t read = 0;
  while (read < max_drain_bytes) {
    const std::size_t before = buffer_.size();
    if (!fill(Clock::now())) break;
    read += buffer_.size() - before;
  }
  int lines = 0;
  for (std::size_t at = buffer_.find('\n'); at != std::string::npos; at = buffer_.find('\n')) {
    if (!skipping_) ++lines;
    skipping_ = false;
    buffer_.erase(0, at + 1);
  }
  if (!buffer_.empty() && !skipping_) ++lines;  // a partial line: its rest is skipped too
  if (!buffer_.empty()) skipping_ = true;
  buffer_.clear();
  return lines;
}

bool PlannerProcess::reap(bool wait) {
  if (reaped_ || pid_ <= 0) return reaped_;
  const pid_t r = waitpid(pid_, &status_, wait ? 0 : WNOHANG);
  if (r == pid_) reaped_ = true;
  return reaped_;
}

void PlannerProcess::close(std::chrono::milliseconds grace) {
  if (pid_ <= 0) return;
  if (fd_ >= 0) shutdown(fd_, SHUT_WR);  // the planner reads end of input
  const Clock::time_point until = Clock::now() + grace;
  while (!reap(false) && Clock::now() < until) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  if (!reaped_) {
    kill(-pid_, SIGTERM);
    const Clock::time_point term = Clock::now() + std::chrono::milliseconds(500);
    while (!reap(false) && Clock::now() < term) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  if (!reaped_) {
    kill(-pid_, SIGKILL);
    reap(true);
  }
  kill(-pid_, SIGKILL);  // what the command left running in its group
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  pid_ = -pid_;  // closed; keeps the id for exit_status
}

std::string PlannerProcess::exit_status() {
  if (pid_ > 0 && !reap(false)) return "running";
  if (WIFEXITED(status_)) return "exit code " + std::to_string(WEXITSTATUS(status_));
  if (WIFSIGNALED(status_)) return "killed by signal " + std::to_string(WTERMSIG(status_));
  return "ended";
}

}  // namespace calmride::app
