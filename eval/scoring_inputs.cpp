#include "eval/scoring_inputs.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "common/error.h"
#include "common/log.h"
#include "data/video_frames.h"
#include "processor/image_preprocess.h"

namespace motif::eval {
namespace fs = std::filesystem;

ScoringInputs resolve_scoring_inputs(const train::Session& session, const std::string& representation, int image_size) {
  std::string rep_name = representation, rep_origin = "--representation";
  int size = image_size;
  std::string size_origin = "--image-size";
  const fs::path index = fs::path(session.config.data.shards) / "index.json";
  if ((rep_name.empty() || size <= 0) && session.config.data.shards != "-" && fs::is_regular_file(index)) {
    nlohmann::json j;
    try {
      std::ifstream in(index);
      j = nlohmann::json::parse(in);
    } catch (const nlohmann::json::exception& e) {
      throw DataError(fmt::format("{}: not valid JSON ({})", index.string(), e.what()));
    }
    if (rep_name.empty() && j.contains("representation") && j["representation"].is_string()) {
      rep_name = j["representation"].get<std::string>();
      rep_origin = "the run's shards (" + index.string() + ")";
    }
    if (size <= 0 && j.contains("image_size") && j["image_size"].is_number_integer()) {
      size = j["image_size"].get<int>();
      size_origin = "the run's shards";
    }
  }
  if (rep_name.empty()) {
    rep_name = "traj";
    rep_origin = "default";
  }
  if (size <= 0) {
    size = static_cast<int>(session.model_config.vision.image_size);
    size_origin = "the model";
  }
  ScoringInputs s;
  s.representation = data::Representation::parse(rep_name);
  s.image_size = size;
  s.origin = fmt::format("representation {} from {}, {} px from {}", rep_name, rep_origin, size, size_origin);
  return s;
}

cv::Mat InputRenderer::image_file(const std::string& path) const {
  return processor::preprocess_u8(processor::load_rgb(path), inputs_.image_size);
}

cv::Mat InputRenderer::image_bytes(const std::string& bytes, const std::string& label) const {
  return processor::preprocess_u8(processor::decode_rgb(bytes, label), inputs_.image_size);
}

cv::Mat InputRenderer::last_frame_bytes(const std::string& bytes, const std::vector<data::Point2>& trajectory,
                                        const std::string& label) const {
  data::RenderOptions ro;
  ro.image_size = inputs_.image_size;
  return data::render_from_last_frame(data::decode_rgb_image(bytes, label), trajectory, inputs_.representation, ro,
                                      label);
}

cv::Mat InputRenderer::demo_folder(const std::string& dir) {
  const data::Demo demo = loader_.load(dir);
  data::DemoFolderLoader::check_renderable(demo, inputs_.representation);
  data::RenderOptions ro;
  ro.image_size = inputs_.image_size;
  return data::render_representation(demo, inputs_.representation, ro);
}

bool has_image_extension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" || ext == ".webp" || ext == ".tif" ||
         ext == ".tiff";
}

}  // namespace motif::eval
