// Overlay colours and end dot, storyboard geometry and keyframes, flow tracks, square crop.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <random>
#include <set>

#include "data/flow_tracks.h"
#include "data/square_image.h"
#include "data/storyboard.h"
#include "data/traj_overlay.h"

namespace motif::data {
namespace {

cv::Vec3b at(const cv::Mat& m, int x, int y) { return m.at<cv::Vec3b>(y, x); }

TEST(TrajOverlay, SegmentColoursGoFromWhiteToGreenAndEndInARedDot) {
  cv::Mat black(200, 200, CV_8UC3, cv::Scalar(0, 0, 0));
  // Three horizontal segments far apart vertically: y = 20 -> 60 -> 100 -> 140 along x = 20..180.
  std::vector<Point2> t = {{20, 20}, {180, 20}, {180, 100}, {20, 100}};
  const cv::Mat out = draw_trajectory(black, t);
  EXPECT_EQ(at(out, 100, 20), cv::Vec3b(255, 255, 255));  // first segment: white
  EXPECT_EQ(at(out, 180, 60), cv::Vec3b(128, 255, 128));  // middle segment: t = 0.5
  EXPECT_EQ(at(out, 100, 100), cv::Vec3b(0, 255, 0));     // last segment: green
  // Thickness 5: 2 px either side of the centre line, not 4.
  EXPECT_EQ(at(out, 100, 22), cv::Vec3b(255, 255, 255));
  EXPECT_EQ(at(out, 100, 24), cv::Vec3b(0, 0, 0));
  // Filled red dot of radius 10 at the last point.
  EXPECT_EQ(at(out, 20, 100), cv::Vec3b(255, 0, 0));
  EXPECT_EQ(at(out, 29, 100), cv::Vec3b(255, 0, 0));
  EXPECT_EQ(at(out, 20, 109), cv::Vec3b(255, 0, 0));
  EXPECT_EQ(at(out, 20, 112), cv::Vec3b(0, 0, 0));
  EXPECT_EQ(at(black, 100, 20), cv::Vec3b(0, 0, 0));  // input untouched
}

TEST(TrajOverlay, SegmentColourFormula) {
  EXPECT_EQ(traj_segment_colour(0, 1), cv::Scalar(0, 255, 0));
  EXPECT_EQ(traj_segment_colour(0, 5), cv::Scalar(255, 255, 255));
  EXPECT_EQ(traj_segment_colour(4, 5), cv::Scalar(0, 255, 0));
  EXPECT_EQ(count_outside({{-1, 5}, {5, 5}, {10, 5}}, cv::Size(10, 10)), 2);
}

TEST(SquareCrop, CentresOnTheTrajectoryAndClamps) {
  EXPECT_EQ(choose_square_crop({640, 480}, {}), cv::Rect(80, 0, 480, 480));
  EXPECT_EQ(choose_square_crop({640, 480}, {{600, 10}, {620, 20}}), cv::Rect(160, 0, 480, 480));
  EXPECT_EQ(choose_square_crop({100, 300}, {{50, 10}}), cv::Rect(0, 0, 100, 100));
  const auto s = shift_trajectory({{600, 10}}, cv::Rect(160, 0, 480, 480));
  EXPECT_FLOAT_EQ(s[0].x, 440.f);
  const cv::Mat wide(50, 100, CV_8UC3, cv::Scalar(1, 2, 3));
  const cv::Mat sq = resize_square(wide, 40);
  EXPECT_EQ(sq.size(), cv::Size(40, 40));
  EXPECT_EQ(at(sq, 20, 1), cv::Vec3b(122, 116, 104));  // padding colour
  EXPECT_EQ(at(sq, 20, 20), cv::Vec3b(1, 2, 3));
}

std::vector<cv::Mat> scene_video(int scenes, int per_scene, int side, bool noise) {
  const cv::Scalar colours[] = {{220, 30, 30}, {30, 200, 40}, {20, 40, 220}, {230, 220, 20},
                                {200, 30, 200}};
  std::mt19937 rng(3);
  std::vector<cv::Mat> v;
  for (int s = 0; s < scenes; ++s) {
    for (int i = 0; i < per_scene; ++i) {
      cv::Mat f(side, side, CV_8UC3, colours[s]);
      if (noise) {
        cv::circle(f, {static_cast<int>(rng() % 40) + 10, 30}, 5, cv::Scalar(0, 0, 0), cv::FILLED);
      }
      v.push_back(f);
    }
  }
  return v;
}

TEST(Storyboard, OneKeyframePerSceneInTimeOrder) {
  EXPECT_EQ(choose_keyframes(scene_video(4, 5, 64, false), 4), (std::vector<int>{0, 5, 10, 15}));
  const auto k = choose_keyframes(scene_video(4, 6, 64, true), 4);
  ASSERT_EQ(k.size(), 4u);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(k[static_cast<size_t>(i)] / 6, i) << "keyframe " << k[static_cast<size_t>(i)];
  // Deterministic.
  EXPECT_EQ(k, choose_keyframes(scene_video(4, 6, 64, true), 4));
  // Fewer distinct frames than k: distinct indices anyway; fewer frames than k: last repeated.
  const auto d = choose_keyframes(scene_video(2, 5, 32, false), 4);
  EXPECT_EQ(std::set<int>(d.begin(), d.end()).size(), 4u);
  EXPECT_EQ(choose_keyframes(scene_video(1, 2, 32, false), 4), (std::vector<int>{0, 1, 1, 1}));
}

TEST(Storyboard, GridGeometry) {
  const auto l9 = storyboard_layout(9, 100);
  EXPECT_EQ(l9.cols, 3);
  EXPECT_EQ(l9.rows, 3);
  EXPECT_EQ(l9.label_h, 12);
  EXPECT_EQ(l9.width, 3 * 100 + 4 * 2);
  EXPECT_EQ(l9.height, 3 * (12 + 100) + 4 * 2);
  EXPECT_EQ(storyboard_layout(2, 50).cols, 2);
  EXPECT_EQ(storyboard_layout(2, 50).rows, 1);
  EXPECT_EQ(storyboard_layout(4, 50).cols, 2);
  EXPECT_EQ(storyboard_layout(4, 50).rows, 2);
  EXPECT_EQ(l9.tile_rect(4), cv::Rect(2 + 102, 2 + 114 + 12, 100, 100));

  const auto frames = scene_video(4, 5, 64, false);
  const std::vector<int> keys = {0, 5, 10, 15};
  const cv::Mat sb = tile_storyboard(frames, keys);
  const auto l = storyboard_layout(4, 64);
  ASSERT_EQ(sb.size(), cv::Size(l.width, l.height));
  for (int i = 0; i < 4; ++i) {
    const cv::Rect r = l.tile_rect(i);
    const cv::Vec3b expected = frames[static_cast<size_t>(keys[static_cast<size_t>(i)])].at<cv::Vec3b>(0, 0);
    EXPECT_EQ(at(sb, r.x, r.y), expected) << "tile " << i;
    EXPECT_EQ(at(sb, r.x + r.width - 1, r.y + r.height - 1), expected) << "tile " << i;
    EXPECT_EQ(at(sb, r.x - 1, r.y), cv::Vec3b(255, 255, 255)) << "margin left of tile " << i;
    // Something dark (the index) is written in the label strip.
    cv::Mat grey;
    cv::cvtColor(sb(l.label_rect(i)), grey, cv::COLOR_RGB2GRAY);
    double lo = 0;
    cv::minMaxLoc(grey, &lo);
    EXPECT_LT(lo, 100) << "label of tile " << i;
  }
  EXPECT_EQ(at(sb, 0, 0), cv::Vec3b(255, 255, 255));
  EXPECT_EQ(at(sb, l.width - 1, l.height - 1), cv::Vec3b(255, 255, 255));
}

TEST(Flow, TracksFollowATranslatingPattern) {
  // Smooth random texture translated by (+2, +1) px per frame.
  cv::Mat noise(200, 200, CV_8UC1);
  cv::randu(noise, 0, 255);
  cv::GaussianBlur(noise, noise, cv::Size(0, 0), 2.0);
  std::vector<cv::Mat> frames;
  for (int f = 0; f < 8; ++f) {
    cv::Mat shifted, rgb;
    const cv::Mat m = (cv::Mat_<double>(2, 3) << 1, 0, 2.0 * f, 0, 1, 1.0 * f);
    cv::warpAffine(noise, shifted, m, noise.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
    cv::cvtColor(shifted(cv::Rect(40, 40, 120, 120)), rgb, cv::COLOR_GRAY2RGB);
    frames.push_back(rgb);
  }
  FlowOptions o;
  const auto tracks = track_grid_points(frames, o);
  ASSERT_EQ(tracks.size(), static_cast<size_t>(o.grid * o.grid));
  int good = 0;
  for (const auto& t : tracks) {
    if (t.points.size() != frames.size()) continue;
    const cv::Point2f d = t.points.back() - t.points.front();
    if (std::abs(d.x - 14.f) < 0.5f && std::abs(d.y - 7.f) < 0.5f) ++good;
  }
  EXPECT_GT(good, static_cast<int>(tracks.size()) * 6 / 10);
  // Drawn in rainbow colours: track 0 is red-ish, a middle track is not.
  EXPECT_EQ(rainbow_colour(0, 10), cv::Scalar(255, 0, 0));
  const cv::Mat drawn = draw_tracks(frames.back(), tracks, o);
  EXPECT_GT(cv::norm(drawn, frames.back(), cv::NORM_L1), 0.0);
}

TEST(Flow, StaticVideoDrawsNothing) {
  cv::Mat f(64, 64, CV_8UC3, cv::Scalar(10, 20, 30));
  cv::randu(f, 0, 255);
  const std::vector<cv::Mat> frames(4, f);
  const cv::Mat drawn = draw_tracks(f, track_grid_points(frames), {});
  EXPECT_EQ(cv::norm(drawn, f, cv::NORM_L1), 0.0);
}

}  // namespace
}  // namespace motif::data
