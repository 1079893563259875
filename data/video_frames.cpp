#include "data/video_frames.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "common/atomic_file.h"
#include "common/error.h"
#include "common/image_limits.h"
#include "common/strings.h"

namespace motif::data {
namespace fs = std::filesystem;

cv::Mat read_rgb_image(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DataError(fmt::format("{}: cannot read image ({})", path, fs::exists(path) ? "unreadable" : "missing file"));
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return decode_rgb_image(bytes, path);
}

cv::Mat decode_rgb_image(const std::string& bytes, const std::string& label) {
  cv::Mat bgr;
  try {
    bgr = cv::imdecode(cv::_InputArray(bytes.data(), static_cast<int>(bytes.size())), cv::IMREAD_COLOR);
  } catch (const cv::Exception& e) {  // e.g. a header claiming more than the pixel limit
    throw DataError(fmt::format("{}: cannot read image (more than {} pixels, or corrupt): {}", label, kMaxImagePixels,
                                first_line(e.what())));
  }
  if (bgr.empty()) {
    throw DataError(fmt::format("{}: cannot read image (undecodable, or more than {} pixels)", label, kMaxImagePixels));
  }
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return rgb;
}

namespace {

bool is_image_file(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp";
}

// Natural order: "frame2" < "frame10" (digit runs compared by value).
bool natural_less(const std::string& a, const std::string& b) {
  size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) && std::isdigit(static_cast<unsigned char>(b[j]))) {
      size_t i2 = i, j2 = j;
      while (i2 < a.size() && std::isdigit(static_cast<unsigned char>(a[i2]))) ++i2;
      while (j2 < b.size() && std::isdigit(static_cast<unsigned char>(b[j2]))) ++j2;
      const std::string na = a.substr(i, i2 - i), nb = b.substr(j, j2 - j);
      const auto sa = na.find_first_not_of('0'), sb = nb.find_first_not_of('0');
      const std::string va = sa == std::string::npos ? "" : na.substr(sa);
      const std::string vb = sb == std::string::npos ? "" : nb.substr(sb);
      if (va.size() != vb.size()) return va.size() < vb.size();
      if (va != vb) return va < vb;
      i = i2;
      j = j2;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

std::vector<size_t> pick_indices(size_t n, int max_frames) {
  std::vector<size_t> idx;
  if (max_frames <= 0 || n <= static_cast<size_t>(max_frames)) {
    for (size_t i = 0; i < n; ++i) idx.push_back(i);
    return idx;
  }
  const size_t m = static_cast<size_t>(max_frames);
  for (size_t k = 0; k < m; ++k) idx.push_back(m == 1 ? n - 1 : k * (n - 1) / (m - 1));
  return idx;
}

}  // namespace

std::vector<cv::Mat> read_frames(const std::string& video, int max_frames) {
  std::vector<cv::Mat> frames;
  if (fs::is_directory(video)) {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(video)) {
      if (e.is_regular_file() && is_image_file(e.path())) names.push_back(e.path().filename().string());
    }
    std::sort(names.begin(), names.end(), natural_less);
    for (size_t i : pick_indices(names.size(), max_frames)) {
      frames.push_back(read_rgb_image((fs::path(video) / names[i]).string()));
    }
  } else {
    if (!fs::exists(video)) throw DataError(fmt::format("{}: video missing", video));
    cv::VideoCapture cap(video);
    if (!cap.isOpened()) throw DataError(fmt::format("{}: cannot open video", video));
    std::vector<cv::Mat> all;
    cv::Mat bgr;
    while (cap.read(bgr)) {
      cv::Mat rgb;
      cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
      all.push_back(rgb);
    }
    for (size_t i : pick_indices(all.size(), max_frames)) frames.push_back(all[i]);
  }
  if (frames.empty()) throw DataError(fmt::format("{}: no frames could be read", video));
  for (const auto& f : frames) {
    if (f.size() != frames[0].size()) {
      throw DataError(fmt::format("{}: frames differ in size ({}x{} vs {}x{})", video, f.cols,
                                  f.rows, frames[0].cols, frames[0].rows));
    }
  }
  return frames;
}

std::string encode_rgb_image(const cv::Mat& rgb, const std::string& ext, const std::string& label) {
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  std::vector<uchar> buf;
  if (!cv::imencode(ext, bgr, buf, {cv::IMWRITE_PNG_COMPRESSION, 1})) {
    throw DataError(fmt::format("{}: cannot encode image", label));
  }
  return {buf.begin(), buf.end()};
}

void write_rgb_image(const std::string& path, const cv::Mat& rgb) {
  const std::string bytes = encode_rgb_image(rgb, fs::path(path).extension().string(), path);
  write_atomically(path, [&](const std::string& tmp) {
    FILE* f = std::fopen(tmp.c_str(), "wb");
    if (f == nullptr) throw DataError(fmt::format("{}: cannot open for writing", tmp));
    const size_t n = std::fwrite(bytes.data(), 1, bytes.size(), f);
    const int rc = std::fclose(f);
    if (n != bytes.size() || rc != 0) throw DataError(fmt::format("{}: write failed", tmp));
  });
}

}  // namespace motif::data
