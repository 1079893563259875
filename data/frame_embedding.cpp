#include "data/frame_embedding.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <limits>
#include <set>

#include "common/error.h"

namespace motif::data {

std::vector<float> pixel_frame_embedding(const cv::Mat& rgb) {
  MOTIF_CHECK(!rgb.empty() && rgb.type() == CV_8UC3, "pixel_frame_embedding: expected RGB uint8");
  std::vector<float> e;
  e.reserve(kThumbSide * kThumbSide + 3 * kHistBins);
  cv::Mat grey, thumb;
  cv::cvtColor(rgb, grey, cv::COLOR_RGB2GRAY);
  cv::resize(grey, thumb, cv::Size(kThumbSide, kThumbSide), 0, 0, cv::INTER_AREA);
  for (int y = 0; y < kThumbSide; ++y) {
    for (int x = 0; x < kThumbSide; ++x) e.push_back(thumb.at<uchar>(y, x) / 255.f);
  }
  std::vector<float> hist(3 * kHistBins, 0.f);
  for (int y = 0; y < rgb.rows; ++y) {
    const auto* row = rgb.ptr<cv::Vec3b>(y);
    for (int x = 0; x < rgb.cols; ++x) {
      for (int c = 0; c < 3; ++c) hist[c * kHistBins + row[x][c] * kHistBins / 256] += 1.f;
    }
  }
  const float scale = kHistWeight / static_cast<float>(rgb.rows * rgb.cols);
  for (float h : hist) e.push_back(h * scale);
  return e;
}

namespace {

double dist2(const std::vector<float>& a, const std::vector<float>& b) {
  double s = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const double d = static_cast<double>(a[i]) - b[i];
    s += d * d;
  }
  return s;
}

void fill_evenly(std::vector<int>& chosen, int n, int k) {
  std::set<int> used(chosen.begin(), chosen.end());
  for (int j = 0; static_cast<int>(chosen.size()) < k && j < n; ++j) {
    // Candidate positions spread over the video, first unused one wins.
    for (int step = 0; step < n; ++step) {
      const int c = (j * n / k + step) % n;
      if (!used.count(c)) {
        chosen.push_back(c);
        used.insert(c);
        break;
      }
    }
  }
}

}  // namespace

std::vector<int> kmeans_keyframes(const std::vector<std::vector<float>>& emb, int k) {
  MOTIF_CHECK(k > 0, "kmeans_keyframes: k must be positive, got {}", k);
  MOTIF_CHECK(!emb.empty(), "kmeans_keyframes: no frames");
  const int n = static_cast<int>(emb.size());
  std::vector<int> result;
  if (n <= k) {
    for (int i = 0; i < n; ++i) result.push_back(i);
    while (static_cast<int>(result.size()) < k) result.push_back(n - 1);
    return result;
  }
  // Farthest-point initialisation, starting from frame 0.
  std::vector<std::vector<float>> centres = {emb[0]};
  std::vector<double> nearest(n, std::numeric_limits<double>::max());
  while (static_cast<int>(centres.size()) < k) {
    int best = -1;
    double best_d = 0.0;
    for (int i = 0; i < n; ++i) {
      nearest[i] = std::min(nearest[i], dist2(emb[i], centres.back()));
      if (nearest[i] > best_d) {
        best_d = nearest[i];
        best = i;
      }
    }
    if (best < 0) break;  // every frame equals a centre: fewer distinct frames than k
    centres.push_back(emb[best]);
  }
  const int kc = static_cast<int>(centres.size());
  std::vector<int> assign(n, -1);
  for (int iter = 0; iter < 100; ++iter) {
    bool changed = false;
    for (int i = 0; i < n; ++i) {
      int best = 0;
      double best_d = dist2(emb[i], centres[0]);
      for (int c = 1; c < kc; ++c) {
        const double d = dist2(emb[i], centres[c]);
        if (d < best_d) {
          best_d = d;
          best = c;
        }
      }
      if (assign[i] != best) changed = true;
      assign[i] = best;
    }
    if (!changed) break;
    for (int c = 0; c < kc; ++c) {
      std::vector<double> sum(emb[0].size(), 0.0);
      int count = 0;
      for (int i = 0; i < n; ++i) {
        if (assign[i] != c) continue;
        ++count;
        for (size_t d = 0; d < sum.size(); ++d) sum[d] += emb[i][d];
      }
      if (count == 0) continue;  // keep the old centre
      for (size_t d = 0; d < sum.size(); ++d) centres[c][d] = static_cast<float>(sum[d] / count);
    }
  }
  for (int c = 0; c < kc; ++c) {
    int best = -1;
    double best_d = 0.0;
    for (int i = 0; i < n; ++i) {
      if (assign[i] != c) continue;
      const double d = dist2(emb[i], centres[c]);
      if (best < 0 || d < best_d) {
        best = i;
        best_d = d;
      }
    }
    if (best >= 0) result.push_back(best);
  }
  fill_evenly(result, n, k);
  std::sort(result.begin(), result.end());
  return result;
}

}  // namespace motif::data
