#include "distributed/launcher.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "common/error.h"

namespace motif::distributed {
namespace {

using ::testing::HasSubstr;

// What the launcher reports when `script` runs as each of two workers (RANK set).
std::string failure_of_two(const std::string& script) {
  LaunchOptions o;
  o.nproc_per_node = 2;
  o.grace = std::chrono::seconds(1);
  o.program = "/bin/sh";
  o.command = {"-c", script};
  try {
    launch(o);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// Rank 1 killed by SIGKILL and rank 0 exiting 1 just after it, as a survivor does when its peer's
// socket closes: both are gone by the launcher's next look, and the cause it names is the kill.
TEST(Launcher, ARankKilledBySignalIsNamedBeforeThePeerThatFailedOnItsLoss) {
  const auto report = failure_of_two("if [ \"$RANK\" = 1 ]; then kill -9 $$; fi; sleep 0.01; exit 1");
  EXPECT_THAT(report, HasSubstr("launch: rank 1 (local rank 1"));
  EXPECT_THAT(report, HasSubstr("was killed by signal 9 (SIGKILL)"));
}

TEST(Launcher, ARankThatExitsWithAnErrorIsNamedWithItsStatus) {
  const auto report = failure_of_two("if [ \"$RANK\" = 1 ]; then exit 3; fi; exec sleep 30");
  EXPECT_THAT(report, HasSubstr("launch: rank 1 (local rank 1"));
  EXPECT_THAT(report, HasSubstr("exited with status 3; the other ranks were stopped"));
}

}  // namespace
}  // namespace motif::distributed
