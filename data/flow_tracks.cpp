#include "data/flow_tracks.h"

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include <cmath>

#include "common/error.h"

namespace motif::data {

std::vector<Track> track_grid_points(const std::vector<cv::Mat>& frames_rgb,
                                     const FlowOptions& o) {
  MOTIF_CHECK(!frames_rgb.empty(), "track_grid_points: no frames");
  const cv::Size size = frames_rgb[0].size();
  std::vector<Track> tracks;
  for (int gy = 0; gy < o.grid; ++gy) {
    for (int gx = 0; gx < o.grid; ++gx) {
      Track t;
      t.points.emplace_back((static_cast<float>(gx) + 0.5f) * static_cast<float>(size.width) / static_cast<float>(o.grid),
                            (static_cast<float>(gy) + 0.5f) * static_cast<float>(size.height) / static_cast<float>(o.grid));
      tracks.push_back(std::move(t));
    }
  }
  cv::Mat prev, next;
  cv::cvtColor(frames_rgb[0], prev, cv::COLOR_RGB2GRAY);
  const cv::Size win(o.window, o.window);
  const cv::TermCriteria crit(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01);
  for (size_t f = 1; f < frames_rgb.size(); ++f) {
    cv::cvtColor(frames_rgb[f], next, cv::COLOR_RGB2GRAY);
    std::vector<cv::Point2f> p0;
    std::vector<size_t> which;
    for (size_t i = 0; i < tracks.size(); ++i) {
      if (!tracks[i].lost) {
        p0.push_back(tracks[i].points.back());
        which.push_back(i);
      }
    }
    if (p0.empty()) break;
    std::vector<cv::Point2f> p1, back;
    std::vector<uchar> st1, st2;
    std::vector<float> err;
    cv::calcOpticalFlowPyrLK(prev, next, p0, p1, st1, err, win, o.max_level, crit);
    cv::calcOpticalFlowPyrLK(next, prev, p1, back, st2, err, win, o.max_level, crit);
    for (size_t j = 0; j < p0.size(); ++j) {
      Track& t = tracks[which[j]];
      const bool inside = p1[j].x >= 0 && p1[j].y >= 0 && p1[j].x < static_cast<float>(size.width) &&
                          p1[j].y < static_cast<float>(size.height);
      if (st1[j] && st2[j] && inside && cv::norm(back[j] - p0[j]) <= o.fb_max_error) {
        t.points.push_back(p1[j]);
      } else {
        t.lost = true;
      }
    }
    std::swap(prev, next);
  }
  return tracks;
}

float path_length(const Track& t) {
  double s = 0;
  for (size_t i = 1; i < t.points.size(); ++i) s += cv::norm(t.points[i] - t.points[i - 1]);
  return static_cast<float>(s);
}

cv::Scalar rainbow_colour(int i, int n) {
  const auto hue = static_cast<uchar>(180 * i / std::max(1, n));
  cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar(hue, 255, 255)), rgb;
  cv::cvtColor(hsv, rgb, cv::COLOR_HSV2RGB);
  const auto c = rgb.at<cv::Vec3b>(0, 0);
  return {static_cast<double>(c[0]), static_cast<double>(c[1]), static_cast<double>(c[2])};
}

cv::Mat draw_tracks(const cv::Mat& last_rgb, const std::vector<Track>& tracks,
                    const FlowOptions& o) {
  cv::Mat out = last_rgb.clone();
  const int n = static_cast<int>(tracks.size());
  for (int i = 0; i < n; ++i) {
    const Track& t = tracks[static_cast<size_t>(i)];
    if (t.points.size() < 2 || path_length(t) < o.min_motion) continue;
    std::vector<cv::Point> pts;
    for (const auto& p : t.points) pts.emplace_back(cvRound(p.x), cvRound(p.y));
    const cv::Scalar colour = rainbow_colour(i, n);
    cv::polylines(out, pts, false, colour, o.thickness, cv::LINE_AA);
    cv::circle(out, pts.back(), o.thickness + 1, colour, cv::FILLED, cv::LINE_AA);
  }
  return out;
}

}  // namespace motif::data
