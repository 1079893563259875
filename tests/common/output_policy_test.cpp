#include "common/output_policy.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/folder_lock.h"

namespace motif {
namespace {
namespace fs = std::filesystem;

class OutputPolicy : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("motif-output-policy-" + std::to_string(::getpid()) + "-" +
                                         ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  void TearDown() override { fs::remove_all(root_); }

  static void write(const fs::path& p, const std::string& text) {
    fs::create_directories(p.parent_path());
    std::ofstream(p) << text;
  }
  static std::string read(const fs::path& p) { return read_text_file(p.string()); }

  // Writes a folder of `kind` holding one file `name` with `text`.
  static void produce(const OutputTarget& t, const std::string& name, const std::string& text) {
    write_output_folder(t, [&](const std::string& tmp) { write(fs::path(tmp) / name, text); });
  }

  // The pid of a process that has exited (for leftovers "of a process that no longer runs").
  static pid_t dead_pid() {
    const pid_t child = ::fork();
    if (child == 0) ::_exit(0);
    int status = 0;
    ::waitpid(child, &status, 0);
    return child;
  }

  template <typename F>
  static std::string error_of(F&& f) {
    try {
      f();
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "(no error)";
  }

  fs::path root_;
};

TEST_F(OutputPolicy, AFreshFolderCarriesTheMarkerListingWhatWasWritten) {
  const auto out = root_ / "shards";
  produce({out.string(), OutputKind::kShards}, "index.json", "{}");
  EXPECT_EQ(output_marker_kind(out.string()), OutputKind::kShards);
  const auto marker = read(out / kOutputMarker);
  EXPECT_NE(marker.find("\"index.json\""), std::string::npos) << marker;
  EXPECT_NE(marker.find("\"shards\""), std::string::npos) << marker;
  for (const auto& e : fs::directory_iterator(root_)) EXPECT_EQ(e.path().filename(), "shards");  // no leftovers
}

TEST_F(OutputPolicy, ItsOwnKindIsReplacedAndNothingOfTheOldVersionRemains) {
  const auto out = root_ / "ckpt";
  produce({out.string(), OutputKind::kCheckpoint}, "old.txt", "old");
  produce({(out.string() + "/"), OutputKind::kCheckpoint}, "new.txt", "new");  // a trailing slash names it too
  EXPECT_FALSE(fs::exists(out / "old.txt"));
  EXPECT_EQ(read(out / "new.txt"), "new");
  int entries = 0;
  for (const auto& e : fs::directory_iterator(root_)) entries += e.path().filename() == "ckpt" ? 1 : 100;
  EXPECT_EQ(entries, 1);
}

TEST_F(OutputPolicy, AFolderMotifDidNotWriteIsKeptUnlessForced) {
  const auto out = root_ / "mine";
  write(out / "thesis.tex", "precious");
  const auto message = error_of([&] { produce({out.string(), OutputKind::kCheckpoint}, "model.safetensors", "x"); });
  EXPECT_NE(message.find(out.string()), std::string::npos) << message;
  EXPECT_NE(message.find("--force"), std::string::npos) << message;
  EXPECT_EQ(read(out / "thesis.tex"), "precious");
  produce({out.string(), OutputKind::kCheckpoint, {}, /*force=*/true}, "model.safetensors", "x");
  EXPECT_FALSE(fs::exists(out / "thesis.tex"));
  EXPECT_EQ(output_marker_kind(out.string()), OutputKind::kCheckpoint);
}

TEST_F(OutputPolicy, AnotherKindOfOutputIsNotReplaced) {
  const auto adapter = root_ / "run" / "adapter";
  produce({adapter.string(), OutputKind::kAdapter}, "adapter_config.json", "{}");
  const auto message = error_of([&] { produce({adapter.string(), OutputKind::kCheckpoint}, "model.safetensors", "x"); });
  EXPECT_NE(message.find("adapter"), std::string::npos) << message;
  EXPECT_EQ(read(adapter / "adapter_config.json"), "{}");
}

TEST_F(OutputPolicy, FilesTheMarkerDoesNotListAreTheUsersAndStopTheReplacement) {
  const auto out = root_ / "shards";
  produce({out.string(), OutputKind::kShards}, "index.json", "{}");
  write(out / "notes.txt", "mine");
  const auto message = error_of([&] { produce({out.string(), OutputKind::kShards}, "index.json", "{\"v\": 2}"); });
  EXPECT_NE(message.find("notes.txt"), std::string::npos) << message;
  EXPECT_EQ(read(out / "notes.txt"), "mine");
  // A file a later command adds through the marker is the program's own.
  write(out / "features.h5", "cache");
  add_to_output_marker(out.string(), "features.h5");
  fs::remove(out / "notes.txt");
  produce({out.string(), OutputKind::kShards}, "index.json", "{\"v\": 2}");
  EXPECT_FALSE(fs::exists(out / "features.h5"));
}

TEST_F(OutputPolicy, InputsAndTheFoldersHoldingThemAreRefusedEvenWithForce) {
  const auto src = root_ / "src";
  produce({src.string(), OutputKind::kCheckpoint}, "model.safetensors", "weights");
  const auto same = error_of([&] {
    produce({src.string(), OutputKind::kCheckpoint, {src.string() + "/model.safetensors"}, true}, "m", "x");
  });
  EXPECT_NE(same.find("input"), std::string::npos) << same;
  const auto self = error_of([&] { produce({src.string(), OutputKind::kCheckpoint, {src.string()}, true}, "m", "x"); });
  EXPECT_NE(self.find("an input of this command"), std::string::npos) << self;
  EXPECT_EQ(read(src / "model.safetensors"), "weights");
}

TEST_F(OutputPolicy, RootHomeAndTheWorkingDirectoryAreRefusedEvenWithForce) {
  const auto home = root_ / "home";
  write(home / "file", "x");
  const char* saved_home = std::getenv("HOME");
  const std::string saved = saved_home ? saved_home : "";
  ::setenv("HOME", home.c_str(), 1);
  EXPECT_NE(error_of([&] { check_output_folder({home.string(), OutputKind::kShards, {}, true}); }).find("home folder"),
            std::string::npos);
  EXPECT_NE(error_of([&] { check_output_folder({root_.string(), OutputKind::kShards, {}, true}); })
                .find("ancestor of your home folder"),
            std::string::npos);
  if (saved_home) ::setenv("HOME", saved.c_str(), 1); else ::unsetenv("HOME");
  EXPECT_NE(error_of([&] { check_output_folder({"/", OutputKind::kShards, {}, true}); }).find("root folder"),
            std::string::npos);
  const auto cwd = fs::current_path();
  fs::current_path(home);
  EXPECT_NE(error_of([&] { check_output_folder({".", OutputKind::kShards, {}, true}); }).find("working directory"),
            std::string::npos);
  fs::current_path(cwd);
  EXPECT_TRUE(fs::exists(home / "file"));
}

TEST_F(OutputPolicy, AFailedWriteLeavesThePreviousVersionAndNoTemporaryFolder) {
  const auto out = root_ / "synth";
  produce({out.string(), OutputKind::kSynthData}, "manifest.json", "v1");
  EXPECT_THROW(write_output_folder({out.string(), OutputKind::kSynthData},
                                   [&](const std::string& tmp) {
                                     write(fs::path(tmp) / "manifest.json", "half");
                                     throw DataError("disk full");
                                   }),
               DataError);
  EXPECT_EQ(read(out / "manifest.json"), "v1");
  for (const auto& e : fs::directory_iterator(root_)) EXPECT_EQ(e.path().filename(), "synth");
}

TEST_F(OutputPolicy, LeftoversOfInterruptedWritesAreRemovedOrPutBack) {
  const auto out = root_ / "ckpt";
  const auto pid = std::to_string(dead_pid());
  // Killed mid-swap by the two-rename fallback: only the old copy remains; it is put back.
  write(root_ / ("ckpt.old." + pid) / "model.safetensors", "previous");
  write(root_ / ("ckpt.tmp." + pid) / "model.safetensors", "half");
  EXPECT_EQ(remove_write_leftovers(out.string()), 2);
  EXPECT_EQ(read(out / "model.safetensors"), "previous");
  EXPECT_FALSE(fs::exists(root_ / ("ckpt.tmp." + pid)));
  // A live writer's temporary folder is left alone.
  const auto mine = root_ / ("ckpt.tmp." + std::to_string(::getppid()));
  fs::create_directories(mine);
  EXPECT_EQ(remove_write_leftovers(out.string()), 0);
  EXPECT_TRUE(fs::exists(mine));
  // Inside a run folder: every leftover of a dead writer, whatever its base name.
  write(root_ / "run" / ("trainable.safetensors.tmp." + pid), "x");
  write(root_ / "run" / "notes.tmp.txt", "mine");
  EXPECT_EQ(remove_write_leftovers_in((root_ / "run").string()), 1);
  EXPECT_TRUE(fs::exists(root_ / "run" / "notes.tmp.txt"));
}

TEST_F(OutputPolicy, SymlinksAndFilesAreNotFolderOutputs) {
  fs::create_directories(root_ / "real");
  fs::create_directory_symlink(root_ / "real", root_ / "link");
  EXPECT_NE(error_of([&] { check_output_folder({(root_ / "link").string(), OutputKind::kShards}); }).find("symbolic link"),
            std::string::npos);
  write(root_ / "file", "x");
  EXPECT_NE(error_of([&] { check_output_folder({(root_ / "file").string(), OutputKind::kShards}); }).find("not a folder"),
            std::string::npos);
  EXPECT_NE(error_of([&] { check_output_file((root_ / "real").string(), {}); }).find("is a folder"), std::string::npos);
  EXPECT_NE(error_of([&] { check_output_file((root_ / "file").string(), {(root_ / "file").string()}); }).find("input"),
            std::string::npos);
  EXPECT_TRUE(path_is_within((root_ / "link" / "x").string(), (root_ / "real").string()));
  EXPECT_FALSE(path_is_within((root_ / "real").string(), (root_ / "real" / "x").string()));
}

TEST(FolderLock, ASecondHolderIsRefusedUntilTheFirstLetsGo) {
  const auto dir = fs::temp_directory_path() / ("motif-folder-lock-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  {
    FolderLock first(dir.string(), "motif train");
    try {
      FolderLock second(dir.string(), "motif train");
      ADD_FAILURE() << "the second lock was granted";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("pid " + std::to_string(::getpid())), std::string::npos) << e.what();
    }
  }
  // A record left by a process that died (kill -9 leaves it; the kernel dropped its flock).
  { std::ofstream(dir / kFolderLockFile) << "pid 4000000 (motif train)\n"; }
  EXPECT_NO_THROW(FolderLock taken_over(dir.string(), "motif train --resume"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace motif
