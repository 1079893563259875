#include "common/staged_files.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>

#include "common/atomic_file.h"
#include "common/error.h"

namespace motif {
namespace {
namespace fs = std::filesystem;

class StagedFilesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("motif-staged-" + std::to_string(::getpid()) + "-" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::set<std::string> entries() const {
    std::set<std::string> names;
    for (const auto& e : fs::directory_iterator(dir_)) names.insert(e.path().filename().string());
    return names;
  }
  std::string read(const std::string& name) const { return read_text_file((dir_ / name).string()); }

  fs::path dir_;
};

TEST_F(StagedFilesTest, CommitReplacesTheSetAndLeavesOtherFilesAlone) {
  fs::create_directories(dir_);
  write_text_atomically((dir_ / "val.md").string(), "old val\n");
  write_text_atomically((dir_ / "test.md").string(), "the other split\n");
  {
    StagedFiles staged(dir_.string());
    write_text_atomically(staged.path("val.md"), "new val\n");
    write_text_atomically(staged.path("val") + ".csv", "new csv\n");  // a stem with suffixes
    EXPECT_EQ(read("val.md"), "old val\n") << "nothing appears before commit";
    staged.commit();
  }
  EXPECT_EQ(entries(), (std::set<std::string>{"test.md", "val.csv", "val.md"}));
  EXPECT_EQ(read("val.md"), "new val\n");
  EXPECT_EQ(read("val.csv"), "new csv\n");
  EXPECT_EQ(read("test.md"), "the other split\n");
}

TEST_F(StagedFilesTest, AFailureBeforeCommitChangesNothing) {
  fs::create_directories(dir_);
  write_text_atomically((dir_ / "val.md").string(), "old val\n");
  try {
    StagedFiles staged(dir_.string());
    write_text_atomically(staged.path("val.md"), "new val\n");
    throw Error("the disk filled while writing val.csv");
  } catch (const Error&) {
  }
  EXPECT_EQ(entries(), (std::set<std::string>{"val.md"})) << "no staging folder is left";
  EXPECT_EQ(read("val.md"), "old val\n");
}

TEST_F(StagedFilesTest, CreatesTheFolderAndRefusesPathsOutOfIt) {
  StagedFiles staged((dir_ / "eval").string());
  EXPECT_TRUE(fs::is_directory(dir_ / "eval"));
  for (const char* bad : {"", ".", "..", "../x", "a/b"}) EXPECT_THROW(staged.path(bad), Error) << bad;
}

TEST_F(StagedFilesTest, TheStagingFolderOfAKilledWriterIsRemovedNextTime) {
  fs::create_directories(dir_);
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  ::waitpid(child, nullptr, 0);
  const fs::path leftover = dir_ / (".staged.tmp." + std::to_string(child));
  fs::create_directories(leftover);
  const fs::path users = dir_ / ("notes.tmp." + std::to_string(child));  // looks like a leftover, is not ours
  write_text_atomically(users.string(), "mine\n");
  write_text_atomically((leftover / "val.md").string(), "half a report\n");
  {
    StagedFiles staged(dir_.string());
    EXPECT_FALSE(fs::exists(leftover));
    write_text_atomically(staged.path("val.md"), "whole\n");
    staged.commit();
  }
  EXPECT_EQ(entries(), (std::set<std::string>{"val.md", users.filename().string()}));
}

}  // namespace
}  // namespace motif
