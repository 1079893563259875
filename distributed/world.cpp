#include "distributed/world.h"

#include <cstdlib>
#include <limits>

#include <fmt/format.h>

#include "common/error.h"

namespace motif::distributed {
namespace {

// The variable's integer value, or `fallback` when it is absent.
long parse_int(const std::map<std::string, std::string>& env, const std::string& name, long fallback, long lo,
               long hi) {
  const auto it = env.find(name);
  if (it == env.end() || it->second.empty()) return fallback;
  char* end = nullptr;
  errno = 0;
  const long v = std::strtol(it->second.c_str(), &end, 10);
  if (errno != 0 || end == it->second.c_str() || *end != '\0' || v < lo || v > hi) {
    throw ConfigError(fmt::format("environment {}={}: expected an integer in [{}, {}]", name, it->second, lo, hi));
  }
  return v;
}

}  // namespace

WorldInfo world_from(const std::map<std::string, std::string>& env) {
  WorldInfo w;
  constexpr long kMaxWorld = 1 << 20;
  w.world_size = static_cast<int>(parse_int(env, "WORLD_SIZE", 1, 1, kMaxWorld));
  w.rank = static_cast<int>(parse_int(env, "RANK", 0, 0, kMaxWorld));
  if (w.rank >= w.world_size) {
    throw ConfigError(fmt::format("environment RANK={} is not below WORLD_SIZE={}", w.rank, w.world_size));
  }
  w.local_world_size = static_cast<int>(parse_int(env, "LOCAL_WORLD_SIZE", 1, 1, kMaxWorld));
  w.local_rank = static_cast<int>(parse_int(env, "LOCAL_RANK", 0, 0, kMaxWorld));
  if (w.local_rank >= w.local_world_size && env.count("LOCAL_WORLD_SIZE") != 0) {
    throw ConfigError(fmt::format("environment LOCAL_RANK={} is not below LOCAL_WORLD_SIZE={}", w.local_rank,
                                  w.local_world_size));
  }
  w.master_port = static_cast<int>(parse_int(env, "MASTER_PORT", 29500, 1, 65535));
  w.timeout = std::chrono::seconds(parse_int(env, "MOTIF_DIST_TIMEOUT", 300, 1, std::numeric_limits<int>::max()));
  const auto addr = env.find("MASTER_ADDR");
  if (addr != env.end() && !addr->second.empty()) w.master_addr = addr->second;
  if (w.distributed() && (env.count("RANK") == 0 || env.count("MASTER_ADDR") == 0 || env.count("MASTER_PORT") == 0)) {
    throw ConfigError(fmt::format("environment WORLD_SIZE={} needs RANK, MASTER_ADDR and MASTER_PORT as well "
                                  "(motif launch sets them; see docs/distributed.md)", w.world_size));
  }
  return w;
}

namespace {
constexpr const char* kWorldVariables[] = {"RANK", "WORLD_SIZE", "LOCAL_RANK", "LOCAL_WORLD_SIZE", "GROUP_RANK",
                                           "MASTER_ADDR", "MASTER_PORT", "MOTIF_DIST_TIMEOUT"};
}  // namespace

void leave_world_env() {
  for (const char* name : kWorldVariables) ::unsetenv(name);
}

WorldInfo world_from_env() {
  std::map<std::string, std::string> env;
  for (const char* name : kWorldVariables) {
    if (const char* v = std::getenv(name)) env[name] = v;
  }
  return world_from(env);
}

}  // namespace motif::distributed
