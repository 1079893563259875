// ProcessGroup on c10d's Gloo backend: a TCPStore served by rank 0 on MASTER_ADDR:MASTER_PORT
// (the rendezvous and the heartbeats below), ProcessGroupGloo over it for every collective. Gloo's transport binds the address this host reaches MASTER_ADDR by: the
// loopback for a loopback master, else GLOO_SOCKET_IFNAME's interface when set (as in PyTorch),
// else the address this host's name resolves to.
//
// Liveness: every rank bumps "alive/<rank>" in the store once a second from a thread with its own
// store connection. When a collective fails, the survivor compares the counters over 3 seconds: a
// rank whose counter stood still is named as lost; a store that no longer answers means rank 0,
// its host, is gone.
#include <torch/csrc/distributed/c10d/PrefixStore.hpp>
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>

#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <thread>

#include <fmt/format.h>

#include <fmt/ranges.h>

#include "common/log.h"
#include "distributed/process_group.h"

namespace motif::distributed {
namespace {

bool is_loopback(const std::string& addr) {
  return addr == "localhost" || addr == "::1" || addr.rfind("127.", 0) == 0;
}

std::shared_ptr<::gloo::transport::Device> transport_device(const WorldInfo& w) {
  if (is_loopback(w.master_addr)) return c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1");
  if (const char* ifname = std::getenv("GLOO_SOCKET_IFNAME")) {
    return c10d::ProcessGroupGloo::createDeviceForInterface(ifname);
  }
  return c10d::ProcessGroupGloo::createDefaultDevice();
}

constexpr auto kHeartbeat = std::chrono::seconds(1);
constexpr auto kLostAfter = std::chrono::seconds(3);

std::string alive_key(int rank) { return fmt::format("alive/{}", rank); }

class Heartbeat {
 public:
  explicit Heartbeat(const WorldInfo& w) {
    c10d::TCPStoreOptions so;
    so.port = static_cast<std::uint16_t>(w.master_port);
    so.isServer = false;
    so.waitWorkers = false;
    so.timeout = std::chrono::duration_cast<std::chrono::milliseconds>(w.timeout);
    store_ = c10::make_intrusive<c10d::TCPStore>(w.master_addr, so);
    thread_ = std::thread([this, key = alive_key(w.rank)] {
      std::unique_lock<std::mutex> lock(mutex_);
      while (!stop_) {
        try {
          store_->add(key, 1);
        } catch (const std::exception&) {
          return;  // the store is gone (rank 0 exited): nothing left to tell
        }
        wake_.wait_for(lock, kHeartbeat, [this] { return stop_; });
      }
    });
  }
  ~Heartbeat() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    thread_.join();
  }
  Heartbeat(const Heartbeat&) = delete;
  Heartbeat& operator=(const Heartbeat&) = delete;

 private:
  c10::intrusive_ptr<c10d::TCPStore> store_;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
  std::thread thread_;
};

class GlooProcessGroup final : public ProcessGroup {
 public:
  explicit GlooProcessGroup(const WorldInfo& w) : world_(w) {
    const auto timeout = std::chrono::duration_cast<std::chrono::milliseconds>(w.timeout);
    c10d::TCPStoreOptions so;
    so.port = static_cast<std::uint16_t>(w.master_port);
    so.isServer = w.rank == 0;
    so.numWorkers = static_cast<std::size_t>(w.world_size);
    so.waitWorkers = true;
    so.timeout = timeout;
    auto options = c10d::ProcessGroupGloo::Options::create();
    options->timeout = timeout;
    options->devices.push_back(transport_device(w));
    try {
      store_ = c10::make_intrusive<c10d::TCPStore>(w.master_addr, so);
      group_ = c10::make_intrusive<c10d::ProcessGroupGloo>(c10::make_intrusive<c10d::PrefixStore>("gloo", store_),
                                                           w.rank, w.world_size, options);
    } catch (const std::exception& e) {
      throw DistributedError(fmt::format(
          "rank {} of {}: the rendezvous at {}:{} did not complete within {} s (MOTIF_DIST_TIMEOUT): {}. Every rank "
          "must start with the same MASTER_ADDR, MASTER_PORT and WORLD_SIZE, and rank 0 must be reachable",
          w.rank, w.world_size, w.master_addr, w.master_port, w.timeout.count(), first_line(e.what())));
    }
    heartbeat_ = std::make_unique<Heartbeat>(w);
  }

  int rank() const override { return world_.rank; }
  int size() const override { return world_.world_size; }

  void all_reduce_sum(std::vector<at::Tensor>& tensors) override {
    for (auto& t : tensors) {
      std::vector<at::Tensor> one{t};
      run("all-reduce", [&] { return group_->allreduce(one); });
    }
  }

  // Two Gloo all-gathers (lengths, then the bytes padded to the longest), so a lost peer fails it
  // at once as it fails any collective. `key` only names the exchange in errors.
  std::vector<std::string> all_gather_bytes(const std::string& key, const std::string& value) override {
    const int world = world_.world_size;
    auto gather = [&](const at::Tensor& mine) {
      std::vector<at::Tensor> parts;
      for (int r = 0; r < world; ++r) parts.push_back(at::empty_like(mine));
      std::vector<std::vector<at::Tensor>> outputs{parts};
      std::vector<at::Tensor> inputs{mine};
      run(("exchanging \"" + key + "\"").c_str(), [&] { return group_->allgather(outputs, inputs); });
      return outputs.front();
    };
    const auto lengths = gather(at::full({1}, static_cast<int64_t>(value.size()), at::TensorOptions().dtype(at::kLong)));
    int64_t longest = 0;
    for (const auto& l : lengths) longest = std::max(longest, l.item<int64_t>());
    auto mine = at::zeros({std::max<int64_t>(longest, 1)}, at::TensorOptions().dtype(at::kByte));
    std::memcpy(mine.data_ptr(), value.data(), value.size());
    const auto parts = gather(mine);
    std::vector<std::string> out;
    for (int r = 0; r < world; ++r) {
      out.emplace_back(static_cast<const char*>(parts[static_cast<size_t>(r)].data_ptr()),
                       static_cast<size_t>(lengths[static_cast<size_t>(r)].item<int64_t>()));
    }
    return out;
  }

  void barrier() override {
    run("barrier", [&] { return group_->barrier(); });
  }

 private:
  static std::string first_line(const std::string& s) { return s.substr(0, s.find('\n')); }

  // Which ranks stopped beating over kLostAfter, in words.
  std::string lost_ranks() {
    auto counters = [&] {
      std::vector<int64_t> c;
      for (int r = 0; r < world_.world_size; ++r) c.push_back(store_->add(alive_key(r), 0));
      return c;
    };
    try {
      const auto before = counters();
      std::this_thread::sleep_for(kLostAfter);
      const auto after = counters();
      std::vector<int> lost;
      for (int r = 0; r < world_.world_size; ++r) {
        if (r != world_.rank && after[static_cast<size_t>(r)] == before[static_cast<size_t>(r)]) lost.push_back(r);
      }
      if (lost.empty()) return "no rank stopped its heartbeat (a network fault?)";
      return fmt::format("lost rank {} (no heartbeat for {} s)", fmt::join(lost, ", "), kLostAfter.count());
    } catch (const std::exception&) {
      return world_.rank == 0 ? "the rendezvous store failed" : "lost rank 0 (the rendezvous store it hosts is gone)";
    }
  }

  template <typename Start>
  void run(const char* what, Start&& start) {
    try {
      start()->wait();
    } catch (const std::exception& e) {
      const auto why = first_line(e.what());
      throw DistributedError(fmt::format("rank {} of {}: {} failed: {} ({}; timeout {} s)", world_.rank,
                                         world_.world_size, what, lost_ranks(), why, world_.timeout.count()));
    }
  }

  WorldInfo world_;
  c10::intrusive_ptr<c10d::TCPStore> store_;
  c10::intrusive_ptr<c10d::ProcessGroupGloo> group_;
  std::unique_ptr<Heartbeat> heartbeat_;
};

}  // namespace

std::unique_ptr<ProcessGroup> connect(const WorldInfo& world) {
  log_info("rank {} of {}: connecting to {}:{} (Gloo, timeout {} s)", world.rank, world.world_size,
           world.master_addr, world.master_port, world.timeout.count());
  return std::make_unique<GlooProcessGroup>(world);
}

std::unique_ptr<ProcessGroup> join_world() {
  const auto world = world_from_env();
  return world.distributed() ? connect(world) : nullptr;
}

}  // namespace motif::distributed
