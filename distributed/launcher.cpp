#include "distributed/launcher.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <map>
#include <mutex>
#include <optional>
#include <thread>

#include <fmt/format.h>

#include "common/error.h"
#include "common/log.h"

extern char** environ;

namespace motif::distributed {
namespace {

constexpr size_t kFailedRankTail = 40;  // lines of a hidden rank shown when it fails

// The workers' pids for the signal handler (async-signal-safe: a fixed array of atomics).
constexpr int kMaxLocalWorkers = 1024;
std::atomic<pid_t> g_workers[kMaxLocalWorkers];
std::atomic<int> g_worker_count{0};
std::atomic<int> g_forwarded_signal{0};

void forward_signal(int sig) {
  g_forwarded_signal.store(sig);
  const int n = g_worker_count.load();
  for (int i = 0; i < n; ++i) {
    const pid_t pid = g_workers[i].load();
    if (pid > 0) ::kill(pid, sig);
  }
}

std::string signal_name(int sig) {
  const char* abbrev = sigabbrev_np(sig);
  return abbrev != nullptr ? fmt::format("{} (SIG{})", sig, abbrev) : std::to_string(sig);
}

std::string describe_status(int status) {
  if (WIFSIGNALED(status)) return "was killed by signal " + signal_name(WTERMSIG(status));
  return fmt::format("exited with status {}", WEXITSTATUS(status));
}

bool failed(int status) { return !WIFEXITED(status) || WEXITSTATUS(status) != 0; }

struct Worker {
  int rank = 0, local_rank = 0;
  pid_t pid = -1;
  int out_fd = -1, err_fd = -1;
  bool shown = false;
  std::optional<int> status;
  std::deque<std::string> tail;  // last lines when not shown
};

// The environment of local worker `local_rank`: ours plus torchrun's variables.
std::vector<std::string> worker_environment(const LaunchOptions& o, int local_rank) {
  std::map<std::string, std::string> env;
  for (char** e = environ; *e != nullptr; ++e) {
    const std::string kv = *e;
    const auto eq = kv.find('=');
    if (eq != std::string::npos) env[kv.substr(0, eq)] = kv.substr(eq + 1);
  }
  const int world = o.nnodes * o.nproc_per_node;
  env["RANK"] = std::to_string(o.node_rank * o.nproc_per_node + local_rank);
  env["WORLD_SIZE"] = std::to_string(world);
  env["LOCAL_RANK"] = std::to_string(local_rank);
  env["LOCAL_WORLD_SIZE"] = std::to_string(o.nproc_per_node);
  env["GROUP_RANK"] = std::to_string(o.node_rank);
  env["MASTER_ADDR"] = o.master_addr;
  env["MASTER_PORT"] = std::to_string(o.master_port);
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  const std::string per_worker = std::to_string(std::max(1u, cores / static_cast<unsigned>(o.nproc_per_node)));
  if (env.count("MOTIF_THREADS") == 0) env["MOTIF_THREADS"] = per_worker;
  if (env.count("OMP_NUM_THREADS") == 0) env["OMP_NUM_THREADS"] = per_worker;
  std::vector<std::string> out;
  for (const auto& [k, v] : env) out.push_back(k + "=" + v);
  return out;
}

std::vector<char*> c_strings(std::vector<std::string>& v) {
  std::vector<char*> out;
  for (auto& s : v) out.push_back(s.data());
  out.push_back(nullptr);
  return out;
}

Worker start_worker(const LaunchOptions& o, int local_rank, const std::string& program) {
  Worker w;
  w.local_rank = local_rank;
  w.rank = o.node_rank * o.nproc_per_node + local_rank;
  w.shown = o.all_ranks || w.rank == 0;
  int out[2], err[2];
  if (::pipe2(out, O_CLOEXEC) != 0 || ::pipe2(err, O_CLOEXEC) != 0) {
    throw Error(fmt::format("launch: pipe for rank {}: {}", w.rank, std::strerror(errno)));
  }
  auto env = worker_environment(o, local_rank);
  std::vector<std::string> args{program};
  args.insert(args.end(), o.command.begin(), o.command.end());
  auto argv = c_strings(args);
  auto envp = c_strings(env);
  const pid_t launcher = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) throw Error(fmt::format("launch: fork for rank {}: {}", w.rank, std::strerror(errno)));
  if (pid == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);          // the launcher's death stops the worker
    if (::getppid() != launcher) ::_exit(127);   // it died before prctl took effect
    ::setpgid(0, 0);                             // signals reach it through the launcher only
    ::dup2(out[1], STDOUT_FILENO);
    ::dup2(err[1], STDERR_FILENO);
    ::execve(program.c_str(), argv.data(), envp.data());
    std::fprintf(stderr, "launch: cannot run %s: %s\n", program.c_str(), std::strerror(errno));
    ::_exit(127);
  }
  ::close(out[1]);
  ::close(err[1]);
  w.pid = pid;
  w.out_fd = out[0];
  w.err_fd = err[0];
  return w;
}

// Copies the workers' output to ours line by line until every pipe is closed.
class OutputPump {
 public:
  explicit OutputPump(std::vector<Worker>& workers) : workers_(workers), thread_([this] { run(); }) {}
  ~OutputPump() {
    if (thread_.joinable()) thread_.join();
  }
  void join() { thread_.join(); }

 private:
  struct Stream {
    Worker* worker;
    int fd;
    FILE* sink;
    std::string partial;
  };

  void emit(Stream& s, const std::string& line) {
    if (s.worker->shown) {
      std::fprintf(s.sink, "[rank %d] %s\n", s.worker->rank, line.c_str());
      std::fflush(s.sink);
    } else {
      std::lock_guard<std::mutex> lock(tail_mutex);
      s.worker->tail.push_back(line);
      if (s.worker->tail.size() > kFailedRankTail) s.worker->tail.pop_front();
    }
  }

  void run() {
    std::vector<Stream> streams;
    for (auto& w : workers_) {
      streams.push_back({&w, w.out_fd, stdout, {}});
      streams.push_back({&w, w.err_fd, stderr, {}});
    }
    size_t open = streams.size();
    std::vector<pollfd> fds(streams.size());
    char buf[65536];
    while (open > 0) {
      for (size_t i = 0; i < streams.size(); ++i) fds[i] = {streams[i].fd, POLLIN, 0};
      if (::poll(fds.data(), fds.size(), 200) < 0 && errno != EINTR) break;
      for (size_t i = 0; i < streams.size(); ++i) {
        auto& s = streams[i];
        if (s.fd < 0 || (fds[i].revents & (POLLIN | POLLHUP | POLLERR)) == 0) continue;
        const ssize_t n = ::read(s.fd, buf, sizeof buf);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) {
          if (!s.partial.empty()) emit(s, s.partial);
          ::close(s.fd);
          s.fd = -1;
          --open;
          continue;
        }
        s.partial.append(buf, static_cast<size_t>(n));
        size_t start = 0, nl;
        while ((nl = s.partial.find('\n', start)) != std::string::npos) {
          emit(s, s.partial.substr(start, nl - start));
          start = nl + 1;
        }
        s.partial.erase(0, start);
      }
    }
  }

 public:
  std::mutex tail_mutex;

 private:
  std::vector<Worker>& workers_;
  std::thread thread_;
};

}  // namespace

void launch(const LaunchOptions& o) {
  if (o.command.empty()) throw ConfigError("launch: no command after `--` (e.g. motif launch -- train --config …)");
  if (o.nproc_per_node < 1 || o.nproc_per_node > kMaxLocalWorkers) {
    throw ConfigError(fmt::format("launch: --nproc-per-node {} outside [1, {}]", o.nproc_per_node, kMaxLocalWorkers));
  }
  if (o.nnodes < 1 || o.node_rank < 0 || o.node_rank >= o.nnodes) {
    throw ConfigError(fmt::format("launch: --node-rank {} must be in [0, --nnodes {})", o.node_rank, o.nnodes));
  }
  if (o.master_port < 1 || o.master_port > 65535) {
    throw ConfigError(fmt::format("launch: --master-port {} outside [1, 65535]", o.master_port));
  }
  const std::string program = o.program.empty() ? "/proc/self/exe" : o.program;
  log_info("launch: {} worker(s) on this node (node {} of {}, world {}), master {}:{}, {}", o.nproc_per_node,
           o.node_rank, o.nnodes, o.nnodes * o.nproc_per_node, o.master_addr, o.master_port,
           o.all_ranks ? "showing every rank" : "showing rank 0 (--all-ranks for every rank)");

  std::vector<Worker> workers;
  workers.reserve(static_cast<size_t>(o.nproc_per_node));
  struct sigaction forward {}, old_int {}, old_term {};
  forward.sa_handler = forward_signal;
  sigemptyset(&forward.sa_mask);
  ::sigaction(SIGINT, &forward, &old_int);
  ::sigaction(SIGTERM, &forward, &old_term);
  try {
    for (int i = 0; i < o.nproc_per_node; ++i) {
      workers.push_back(start_worker(o, i, program));
      g_workers[i].store(workers.back().pid);
      g_worker_count.store(i + 1);
    }
  } catch (...) {
    for (auto& w : workers) {
      ::kill(w.pid, SIGKILL);
      ::waitpid(w.pid, nullptr, 0);
    }
    g_worker_count.store(0);
    ::sigaction(SIGINT, &old_int, nullptr);
    ::sigaction(SIGTERM, &old_term, nullptr);
    throw;
  }
  OutputPump pump(workers);

  // Wait for every worker; on the first failure stop the rest.
  const Worker* first_failure = nullptr;
  bool stopping = false;  // SIGKILL the rest at kill_at
  std::chrono::steady_clock::time_point kill_at;
  size_t running = workers.size();
  while (running > 0) {
    // The workers that ended since the last look. When several failed in that time, a rank killed
    // by a signal is the cause to report: the others' errors are usually their lost peer.
    const Worker* failure = nullptr;
    for (auto& w : workers) {
      if (w.status) continue;
      int status = 0;
      const pid_t r = ::waitpid(w.pid, &status, WNOHANG);
      if (r != w.pid) continue;
      w.status = status;
      g_workers[w.local_rank].store(-1);
      --running;
      if (failed(status) && (failure == nullptr || (WIFSIGNALED(status) && !WIFSIGNALED(*failure->status)))) failure = &w;
    }
    if (failure != nullptr && first_failure == nullptr) {
      first_failure = failure;
      if (g_forwarded_signal.load() == 0) {
        log_warn("launch: rank {} (pid {}) {}; stopping the other ranks", failure->rank, failure->pid,
                 describe_status(*failure->status));
      }
      for (auto& other : workers) {
        if (!other.status) ::kill(other.pid, SIGTERM);
      }
      stopping = true;
      kill_at = std::chrono::steady_clock::now() + o.grace;
    }
    if (stopping && std::chrono::steady_clock::now() >= kill_at) {
      for (auto& w : workers) {
        if (!w.status) ::kill(w.pid, SIGKILL);
      }
      stopping = false;
    }
    if (running > 0) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  g_worker_count.store(0);
  pump.join();
  ::sigaction(SIGINT, &old_int, nullptr);
  ::sigaction(SIGTERM, &old_term, nullptr);

  for (const auto& w : workers) {
    if (w.shown || !w.status || !failed(*w.status)) continue;
    std::lock_guard<std::mutex> lock(pump.tail_mutex);
    for (const auto& line : w.tail) std::fprintf(stderr, "[rank %d] %s\n", w.rank, line.c_str());
  }
  if (const int sig = g_forwarded_signal.exchange(0); sig != 0) {
    throw Error(fmt::format("launch: stopped by signal {}; forwarded to the workers", signal_name(sig)));
  }
  if (first_failure != nullptr) {
    throw Error(fmt::format("launch: rank {} (local rank {}, pid {}) {}; the other ranks were stopped",
                            first_failure->rank, first_failure->local_rank, first_failure->pid,
                            describe_status(*first_failure->status)));
  }
}

}  // namespace motif::distributed
