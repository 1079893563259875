// What `motif serve`'s batching modes rest on. Alone (the default), a request's groups run
// exactly as `motif score` runs them, and a forward pass is deterministic: the same bits every
// time. Batched with other requests (--batch-rows > 1), the GEMMs see more rows and choose
// their blocking by the row count, so a group's scores move in the last bits — within the 1e-5
// the shared-prefix groups promise (model/shared_prefix.h), whatever the batch-mates. With
// batch-invariant products (--batch-invariant) and same-shaped mates, not a bit moves.
#include <gtest/gtest.h>

#include <cmath>

#include "eval/detector.h"
#include "kernels/batch_invariant.h"
#include "tests/support/tiny_session.h"
#include "train/group_batch.h"

namespace motif::serve {
namespace {

constexpr double kBatchedTolerance = 1e-5;

std::vector<eval::Scored> score(train::Session& s, const std::vector<std::vector<train::Example>>& groups) {
  return eval::score_group_batch(s.model, *s.builder, train::build_group_batch(*s.builder, groups));
}

std::vector<train::Example> first(const std::vector<train::Example>& g, size_t n) {
  return {g.begin(), g.begin() + static_cast<std::ptrdiff_t>(std::min(n, g.size()))};
}

class Batching : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    session_ = new train::Session(test::tiny_session());
    train::prepare_for_scoring(*session_);
    groups_ = test::first_groups(3);
  }
  static void TearDownTestSuite() {
    delete session_;
    session_ = nullptr;
  }
  // max |Δ| of P(1) and of the logit difference between `alone` and rows offset.. of `batched`.
  static std::pair<double, double> deviation(const std::vector<eval::Scored>& alone,
                                             const std::vector<eval::Scored>& batched, size_t offset) {
    EXPECT_LE(offset + alone.size(), batched.size());
    double p = 0.0, l = 0.0;
    for (size_t i = 0; i < alone.size() && offset + i < batched.size(); ++i) {
      p = std::max(p, std::abs(alone[i].p1 - batched[offset + i].p1));
      l = std::max(l, std::abs(alone[i].logit_diff - batched[offset + i].logit_diff));
    }
    return {p, l};
  }
  static train::Session* session_;
  static std::vector<std::vector<train::Example>> groups_;
};
train::Session* Batching::session_ = nullptr;
std::vector<std::vector<train::Example>> Batching::groups_;

TEST_F(Batching, AGroupAloneGivesTheSameBitsEveryTime) {
  auto& s = *session_;
  ASSERT_EQ(groups_.size(), 3u);
  for (const auto& g : {groups_[0], first(groups_[1], 2)}) {
    const auto a = score(s, {g}), b = score(s, {g});
    ASSERT_EQ(a.size(), b.size());
    for (size_t i = 0; i < a.size(); ++i) {
      EXPECT_EQ(a[i].p1, b[i].p1) << "row " << i;
      EXPECT_EQ(a[i].logit_diff, b[i].logit_diff) << "row " << i;
    }
  }
}

TEST_F(Batching, BatchMatesOfAnySizeAndPromptMoveAGroupWithinTheSharedPrefixTolerance) {
  auto& s = *session_;
  EXPECT_NE(groups_[0][0].task + groups_[0][0].motion, groups_[1][0].task + groups_[1][0].motion);
  const auto a = score(s, {groups_[0]});
  const auto small = first(groups_[2], 2);
  const auto alone_small = score(s, {small});
  const auto mixed = score(s, {groups_[0], small, first(groups_[1], 5)});
  for (const auto& [p, l] : {deviation(a, mixed, 0), deviation(alone_small, mixed, groups_[0].size()),
                             deviation(a, score(s, {groups_[0], groups_[0]}), a.size())}) {
    EXPECT_LE(p, kBatchedTolerance);
    EXPECT_LE(l, kBatchedTolerance);
  }
}

// With batch-invariant products (kernels/batch_invariant.h) and batch-mates of the same shapes
// (prefix tokens, longest continuation, rows: what motif serve's exact batching puts in one pass),
// a group's every bit is what it gets alone — beside a copy of itself, or beside another image
// with the same texts, first or second. Mates of other shapes pad its prompts, which is why the
// service runs them in passes of their own; and without the mode even a copy moves the bits.
TEST_F(Batching, WithBatchInvariantProductsSameShapedBatchMatesLeaveEveryBitAlone) {
  auto& s = *session_;
  auto expect_same = [](const std::vector<eval::Scored>& alone, const std::vector<eval::Scored>& batched,
                        size_t offset, const char* what) {
    ASSERT_LE(offset + alone.size(), batched.size()) << what;
    for (size_t i = 0; i < alone.size(); ++i) {
      EXPECT_EQ(alone[i].p1, batched[offset + i].p1) << what << ", row " << i;
      EXPECT_EQ(alone[i].logit_diff, batched[offset + i].logit_diff) << what << ", row " << i;
    }
  };
  auto other_image = groups_[0];
  for (auto& ex : other_image) ex.image = groups_[1][0].image, ex.demo_id = groups_[1][0].demo_id;
  ASSERT_FALSE(groups_[0][0].image.data == other_image[0].image.data);
  {
    ScopedBatchInvariantProducts invariant;
    const auto a = score(s, {groups_[0]}), b = score(s, {other_image});
    const auto twice = score(s, {groups_[0], groups_[0]});
    const auto pair = score(s, {other_image, groups_[0]});
    expect_same(a, twice, 0, "beside a copy, first");
    expect_same(a, twice, a.size(), "beside a copy, second");
    expect_same(b, pair, 0, "other image, first");
    expect_same(a, pair, b.size(), "after another image");
    EXPECT_NE(a[0].p1, b[0].p1) << "the two images should score differently";
  }
  const auto a = score(s, {groups_[0]}), twice = score(s, {groups_[0], groups_[0]});
  int moved = 0;
  for (size_t i = 0; i < a.size(); ++i) moved += a[i].p1 != twice[i].p1 || a[i].p1 != twice[a.size() + i].p1;
  EXPECT_GT(moved, 0) << "the tuned GEMMs gave a copy the same bits: the mode would cost for nothing";
}

}  // namespace
}  // namespace motif::serve
