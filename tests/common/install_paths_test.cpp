#include "common/install_paths.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

namespace motif {
namespace {
namespace fs = std::filesystem;

// A test binary runs from the build tree: the shipped files are the source tree's.
TEST(InstallPaths, BuildTreeBinaryShipsTheSourceTreesConfigs) {
  EXPECT_TRUE(fs::exists(shipped_root() / "configs" / "tiny.yaml")) << shipped_root();
  EXPECT_FALSE(executable_dir().empty());
}

TEST(InstallPaths, ResolvesRelativePathsFromTheWorkingDirectoryFirst) {
  const fs::path cwd = fs::current_path();
  const fs::path dir = fs::temp_directory_path() / ("motif-install-paths-" + std::to_string(::getpid()));
  fs::create_directories(dir / "configs");
  fs::current_path(dir);
  // Not in the working directory: found among the shipped files.
  EXPECT_EQ(resolve_shipped("configs/tiny.yaml"), (shipped_root() / "configs" / "tiny.yaml").string());
  // In the working directory: taken from there.
  { std::ofstream(dir / "configs" / "tiny.yaml") << "model: {preset: tiny}\n"; }
  EXPECT_EQ(resolve_shipped("configs/tiny.yaml"), "configs/tiny.yaml");
  // Nowhere: unchanged, for the caller's error to name.
  EXPECT_EQ(resolve_shipped("configs/no-such.yaml"), "configs/no-such.yaml");
  EXPECT_EQ(resolve_shipped("/no/such/file.yaml"), "/no/such/file.yaml");
  fs::current_path(cwd);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace motif
