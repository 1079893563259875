#include "data/demo_folder.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/error.h"
#include "common/log.h"
#include "data/manifest_json.h"

namespace motif::data {
namespace fs = std::filesystem;

namespace {

constexpr const char* kVideoNames[] = {"video.mp4", "video.avi", "video.mov", "video.mkv", "video.webm"};
constexpr const char* kLastNames[] = {"last.png", "last.jpg", "last.jpeg"};

bool frames_folder_has_images(const fs::path& frames) {
  if (!fs::is_directory(frames)) return false;
  for (const auto& e : fs::directory_iterator(frames)) {
    std::string ext = e.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
    if (e.is_regular_file() && (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp")) return true;
  }
  return false;
}

template <size_t N>
std::string first_existing(const fs::path& dir, const char* const (&names)[N]) {
  for (const char* n : names) {
    if (fs::is_regular_file(dir / n)) return (dir / n).string();
  }
  return "";
}

// The folder that holds `path` (a frames folder, video or last frame), canonical.
fs::path holder(const std::string& path) { return fs::weakly_canonical(fs::path(path)).parent_path(); }

}  // namespace

bool is_demo_folder(const std::string& dir) {
  const fs::path d(dir);
  if (!fs::is_directory(d)) return false;
  return fs::is_directory(d / "frames") || !first_existing(d, kVideoNames).empty() ||
         !first_existing(d, kLastNames).empty() || fs::is_regular_file(d / "trajectory.json");
}

const std::vector<Demo>& DemoFolderLoader::manifest(const std::string& path) {
  auto it = manifests_.find(path);
  if (it != manifests_.end()) return it->second;
  std::vector<Demo> demos;
  try {
    demos = load_manifest(path, fs::path(path).parent_path().string());
  } catch (const DataError& e) {
    log_warn("demo folder lookup: ignoring {} ({})", path, e.what());
  }
  return manifests_.emplace(path, std::move(demos)).first->second;
}

Demo DemoFolderLoader::load(const std::string& dir) {
  if (!fs::is_directory(dir)) throw DataError(fmt::format("demo folder '{}' does not exist or is not a folder", dir));
  if (!is_demo_folder(dir)) {
    throw DataError(fmt::format("'{}' is not a demo folder: it holds none of frames/, video.mp4 (or .avi/.mov/"
                                ".mkv/.webm), last.png (or .jpg), trajectory.json",
                                dir));
  }
  const fs::path d(dir);
  Demo demo;
  demo.id = fs::weakly_canonical(d).filename().string();
  demo.source = dir;
  if (frames_folder_has_images(d / "frames")) {
    demo.video = (d / "frames").string();
  } else {
    demo.video = first_existing(d, kVideoNames);
  }
  demo.last_frame = first_existing(d, kLastNames);

  const fs::path traj_file = d / "trajectory.json";
  if (fs::is_regular_file(traj_file)) {
    std::ifstream in(traj_file);
    std::stringstream ss;
    ss << in.rdbuf();
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(ss.str());
    } catch (const nlohmann::json::exception& e) {  // parse_error, and out_of_range for numbers past double
      throw DataError(fmt::format("{}: not valid JSON ({})", traj_file.string(), e.what()));
    }
    if (j.is_object()) {
      if (!j.contains("trajectory")) {
        throw DataError(fmt::format("{}: expected [[x, y], ...] or {{\"trajectory\": [[x, y], ...]}}",
                                    traj_file.string()));
      }
      j = j.at("trajectory");
    }
    demo.trajectory = detail::parse_trajectory(j, traj_file.string());
    return demo;
  }

  // `motif synth` layout: OUT/demos/ID with the track in OUT/manifest.json.
  const fs::path canon = fs::weakly_canonical(d);
  for (const fs::path& up : {canon.parent_path(), canon.parent_path().parent_path()}) {
    const fs::path m = up / "manifest.json";
    if (!fs::is_regular_file(m)) continue;
    for (const Demo& entry : manifest(m.string())) {
      const bool inside = (!entry.video.empty() && holder(entry.video) == canon) ||
                          (!entry.last_frame.empty() && holder(entry.last_frame) == canon);
      if (!inside) continue;
      Demo out = entry;
      out.source = fmt::format("{} (entry {} of {})", dir, entry.id, m.string());
      if (out.video.empty() || !fs::exists(out.video)) out.video = demo.video;
      if (out.last_frame.empty() || !fs::exists(out.last_frame)) out.last_frame = demo.last_frame;
      return out;
    }
  }
  return demo;
}

void DemoFolderLoader::check_renderable(const Demo& demo, const Representation& rep) {
  const bool has_video = !demo.video.empty() && fs::exists(demo.video);
  const bool has_last = !demo.last_frame.empty() && fs::exists(demo.last_frame);
  auto missing = [&](const std::string& item) {
    return DataError(fmt::format("demo folder '{}': representation {} needs {}", demo.source, rep.name(), item));
  };
  if (rep.needs_video()) {
    if (!has_video) throw missing("a video: frames/*.png or video.mp4 (none found)");
    return;
  }
  if (!has_last && !has_video) throw missing("a last frame: last.png or a video (frames/*.png, video.mp4) (none found)");
  if (rep.kind == RepresentationKind::kTraj && demo.trajectory.empty()) {
    throw missing("a trajectory: trajectory.json ([[x, y], ...]) or an entry in a manifest.json of the "
                  "parent or grandparent folder (none found)");
  }
}

}  // namespace motif::data
