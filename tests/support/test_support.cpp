#include "tests/support/test_support.h"

#include <netinet/in.h>
#include <sys/socket.h>
#include <torch/torch.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <mutex>
#include <vector>

namespace motif::test {
namespace fs = std::filesystem;

std::string fixture(const std::string& rel) {
  const std::string path = std::string(MOTIF_FIXTURES_DIR) + "/" + rel;
  if (!fs::exists(path)) throw std::runtime_error("missing test fixture: " + path);
  return path;
}

std::string repo_root() {
  // tests/fixtures/hf-tiny -> repository root
  return fs::path(fixture("hf-tiny")).parent_path().parent_path().parent_path().string();
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

namespace {
std::vector<std::string>& temp_dirs() {
  static std::vector<std::string> dirs;
  return dirs;
}
void cleanup() {
  for (const auto& d : temp_dirs()) {
    std::error_code ignored;
    fs::remove_all(d, ignored);
  }
}
}  // namespace

std::string temp_dir(const std::string& tag) {
  static std::once_flag once;
  std::call_once(once, [] {
    temp_dirs();  // construct before registering, so it is destroyed after cleanup runs
    std::atexit(cleanup);
  });
  const char* base = std::getenv("TMPDIR");
  std::string tmpl = std::string(base ? base : "/tmp") + "/motif-" + tag + "-XXXXXX";
  std::vector<char> buf(tmpl.begin(), tmpl.end());
  buf.push_back('\0');
  if (::mkdtemp(buf.data()) == nullptr) throw std::runtime_error("mkdtemp failed for " + tmpl);
  temp_dirs().emplace_back(buf.data());
  return temp_dirs().back();
}

std::string motif_binary() { return MOTIF_BINARY_PATH; }

std::string build_dir() { return MOTIF_BUILD_DIR; }

int free_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) throw std::runtime_error(std::string("free_port: socket: ") + std::strerror(errno));
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  socklen_t len = sizeof addr;
  const bool ok = ::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0 &&
                  ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len) == 0;
  ::close(fd);
  if (!ok) throw std::runtime_error(std::string("free_port: bind: ") + std::strerror(errno));
  return ntohs(addr.sin_port);
}

int run_command(const std::string& command, std::string* output) {
  const std::string full = command + " 2>&1";
  FILE* pipe = ::popen(full.c_str(), "r");
  if (pipe == nullptr) return -1;
  std::array<char, 4096> buf{};
  std::string out;
  size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), pipe)) > 0) out.append(buf.data(), n);
  const int status = ::pclose(pipe);
  if (output != nullptr) *output = out;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string safetensors_bytes(const std::string& header_json, size_t data_bytes) {
  std::string h = header_json;
  while (h.size() % 8) h.push_back(' ');
  std::string out(8, '\0');
  const uint64_t n = h.size();
  std::memcpy(out.data(), &n, 8);
  return out + h + std::string(data_bytes, '\0');
}

std::map<std::string, std::string> snapshot(const std::string& path) {
  std::map<std::string, std::string> files;
  if (fs::is_regular_file(path)) {
    files[""] = read_file(path);
    return files;
  }
  if (!fs::exists(path)) return files;
  for (const auto& e : fs::recursive_directory_iterator(path)) {
    if (e.is_regular_file() && e.path().filename() != ".motif-lock") {
      files[fs::relative(e.path(), path).string()] = read_file(e.path().string());
    }
  }
  return files;
}

std::vector<std::string> write_leftovers(const std::string& path) {
  std::vector<std::string> found;
  const auto name = fs::path(path).filename().string();
  for (const auto& e : fs::directory_iterator(fs::path(path).parent_path())) {
    const auto entry = e.path().filename().string();
    if (entry.rfind(name + ".tmp.", 0) == 0 || entry.rfind(name + ".old.", 0) == 0) found.push_back(entry);
  }
  return found;
}

Diff diff(const at::Tensor& actual, const at::Tensor& expected) {
  Diff d;
  auto a = actual.detach().to(at::kDouble).reshape(-1);
  auto e = expected.detach().to(at::kDouble).reshape(-1);
  if (a.numel() == 0) return d;
  auto abs = (a - e).abs();
  d.where = abs.argmax().item<int64_t>();
  d.max_abs = abs.max().item<double>();
  d.max_rel = (abs / e.abs().clamp_min(1e-12)).max().item<double>();
  return d;
}

static ::testing::AssertionResult compare(const std::string& name, const at::Tensor& actual,
                                          const at::Tensor& expected, double tol, bool relative) {
  if (actual.sizes() != expected.sizes()) {
    return ::testing::AssertionFailure() << name << ": shape " << actual.sizes() << " vs expected "
                                         << expected.sizes();
  }
  Diff d = diff(actual, expected);
  double measure = d.max_abs;
  if (relative) {
    // Relative to the tensor's scale: max|a-e| / max|e| (robust to near-zero entries).
    const double scale = expected.detach().to(at::kDouble).abs().max().item<double>();
    measure = d.max_abs / std::max(scale, 1e-30);
  }
  if (measure <= tol) return ::testing::AssertionSuccess();
  auto a = actual.detach().to(at::kDouble).reshape(-1);
  auto e = expected.detach().to(at::kDouble).reshape(-1);
  return ::testing::AssertionFailure()
         << name << ": " << (relative ? "relative" : "max abs") << " diff " << measure << " > "
         << tol << " at flat index " << d.where << " (actual " << a[d.where].item<double>()
         << ", expected " << e[d.where].item<double>() << ")";
}

::testing::AssertionResult all_close(const std::string& name, const at::Tensor& actual,
                                     const at::Tensor& expected, double atol) {
  return compare(name, actual, expected, atol, false);
}

::testing::AssertionResult rel_close(const std::string& name, const at::Tensor& actual,
                                     const at::Tensor& expected, double rtol) {
  return compare(name, actual, expected, rtol, true);
}

}  // namespace motif::test
