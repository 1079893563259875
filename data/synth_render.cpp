#include "data/synth_render.h"

#include <opencv2/imgproc.hpp>

#include <array>
#include <cmath>

namespace motif::data::synth {
namespace {

struct Viewpoint {
  cv::Scalar background;  // RGB
  cv::Scalar floor;       // checker colour
  int cell;               // checker cell (fraction of 128)
  float scale, off_x, off_y;
};

const std::array<Viewpoint, kViewpoints>& viewpoints() {
  static const std::array<Viewpoint, kViewpoints> v = {{
      {{196, 190, 176}, {176, 168, 150}, 16, 1.00f, 0.00f, 0.00f},
      {{170, 186, 200}, {150, 168, 186}, 20, 0.92f, 0.03f, -0.02f},
      {{188, 200, 170}, {166, 182, 150}, 12, 0.96f, -0.03f, 0.02f},
      {{210, 178, 178}, {186, 150, 150}, 24, 0.88f, 0.05f, 0.04f},   // test only
      {{150, 150, 160}, {128, 128, 140}, 10, 0.94f, -0.04f, -0.04f},  // test only
  }};
  return v;
}

const std::array<cv::Scalar, kObjects> kObjectColours = {{
    {200, 40, 40}, {40, 70, 200}, {220, 190, 30}, {140, 40, 170}, {240, 120, 20}}};

cv::Point px(Point2 p, int size) {
  return {static_cast<int>(std::lround(p.x * static_cast<float>(size))),
          static_cast<int>(std::lround(p.y * static_cast<float>(size)))};
}

void draw_object(cv::Mat& img, const SceneObject& o, int viewpoint, int size) {
  const cv::Point c = px(view_transform(viewpoint, o.centre), size);
  const int r = std::max(3, static_cast<int>(o.radius * viewpoints()[static_cast<size_t>(viewpoint)].scale *
                                             static_cast<float>(size)));
  const cv::Scalar col = kObjectColours[static_cast<size_t>(o.look % kObjects)];
  switch (o.look % kObjects) {
    case 0: cv::circle(img, c, r, col, cv::FILLED, cv::LINE_AA); break;
    case 1: cv::rectangle(img, c - cv::Point(r, r), c + cv::Point(r, r), col, cv::FILLED); break;
    case 2: {
      std::vector<cv::Point> t = {c + cv::Point(0, -r), c + cv::Point(r, r), c + cv::Point(-r, r)};
      cv::fillConvexPoly(img, t, col, cv::LINE_AA);
      break;
    }
    case 3: {
      std::vector<cv::Point> d = {c + cv::Point(0, -r), c + cv::Point(r, 0), c + cv::Point(0, r),
                                  c + cv::Point(-r, 0)};
      cv::fillConvexPoly(img, d, col, cv::LINE_AA);
      break;
    }
    default: {
      const int w = std::max(2, r / 3);
      cv::rectangle(img, c - cv::Point(r, w), c + cv::Point(r, w), col, cv::FILLED);
      cv::rectangle(img, c - cv::Point(w, r), c + cv::Point(w, r), col, cv::FILLED);
    }
  }
  cv::circle(img, c + cv::Point(r / 3, r / 3), std::max(1, r / 4), col * 0.6, cv::FILLED);  // shading
}

}  // namespace

Point2 view_transform(int viewpoint, Point2 p) {
  const auto& v = viewpoints()[static_cast<size_t>(viewpoint % kViewpoints)];
  return {0.5f + (p.x - 0.5f) * v.scale + v.off_x, 0.5f + (p.y - 0.5f) * v.scale + v.off_y};
}

cv::Mat render_frame(const Scene& s, Point2 poi) {
  const auto& v = viewpoints()[static_cast<size_t>(s.viewpoint % kViewpoints)];
  cv::Mat img(s.size, s.size, CV_8UC3, v.background);
  const int cell = std::max(4, v.cell * s.size / 128);
  for (int y = 0; y < s.size; y += cell) {
    for (int x = ((y / cell) % 2) * cell; x < s.size; x += 2 * cell) {
      cv::rectangle(img, cv::Rect(x, y, cell, cell), v.floor, cv::FILLED);
    }
  }
  // Fixed speckle texture so that optical flow has something to lock on to.
  std::mt19937 tex(s.texture_seed);
  for (int i = 0; i < s.size * s.size / 64; ++i) {
    const int x = static_cast<int>(tex() % static_cast<uint32_t>(s.size));
    const int y = static_cast<int>(tex() % static_cast<uint32_t>(s.size));
    img.at<cv::Vec3b>(y, x) *= 0.8;
  }
  for (const auto& o : s.objects) draw_object(img, o, s.viewpoint, s.size);
  const cv::Point p(static_cast<int>(std::lround(poi.x)), static_cast<int>(std::lround(poi.y)));
  const int u = std::max(2, s.size / 32);
  if (s.agent == "human") {
    const cv::Point shoulder(p.x + s.size / 6, s.size + u);
    cv::line(img, shoulder, p, cv::Scalar(214, 160, 128), 2 * u, cv::LINE_AA);
    cv::circle(img, p, u + u / 2 + 1, cv::Scalar(236, 188, 150), cv::FILLED, cv::LINE_AA);
  } else {
    const cv::Point base(p.x, -u);
    cv::line(img, base, p - cv::Point(0, u), cv::Scalar(55, 55, 65), u + 1, cv::LINE_8);
    cv::rectangle(img, p - cv::Point(u + 1, u + 1), p + cv::Point(u + 1, 0), cv::Scalar(150, 152, 165),
                  cv::FILLED);
    cv::rectangle(img, p + cv::Point(-u - 1, 0), p + cv::Point(-u + 1, u + 1), cv::Scalar(30, 30, 30), cv::FILLED);
    cv::rectangle(img, p + cv::Point(u - 1, 0), p + cv::Point(u + 1, u + 1), cv::Scalar(30, 30, 30), cv::FILLED);
  }
  return img;
}

}  // namespace motif::data::synth
