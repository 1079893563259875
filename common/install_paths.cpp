#include "common/install_paths.h"

#include "motif/build_paths.h"

namespace motif {
namespace fs = std::filesystem;

fs::path executable_dir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : exe.parent_path();
}

fs::path shipped_root() {
  const fs::path exe_dir = executable_dir();
  if (!exe_dir.empty() && exe_dir.filename() == "bin") {
    const fs::path installed = exe_dir.parent_path() / "share" / "motif";
    std::error_code ec;
    if (fs::is_directory(installed / "configs", ec)) return installed;
  }
  return fs::path(MOTIF_SOURCE_DIR);
}

std::string resolve_shipped(const std::string& path) {
  std::error_code ec;
  if (path.empty() || fs::exists(path, ec)) return path;
  const fs::path p(path);
  if (p.is_absolute()) return path;
  const fs::path shipped = shipped_root() / p;
  return fs::exists(shipped, ec) ? shipped.string() : path;
}

}  // namespace motif
