// One demonstration as a folder (what `motif score --demo` and `motif rank --demos` read), turned
// into a Demo that render_representation (representation.h) draws like build-shards does.
//
// A demo folder holds some of:
//   frames/            PNG/JPG frames in natural name order   } the video: needed by storyboard-N
//   video.{mp4,avi,mov,mkv,webm}                               } and flow
//   last.png | last.jpg                                        the last frame: traj, raw (else the
//                                                              video's last frame is used)
//   trajectory.json    [[x, y], ...] or {"trajectory": [[x, y], ...]} (image pixels, one per
//                      step): needed by traj; centres the square crop of every representation
// `motif synth` writes OUT/demos/ID/{frames/, last.png} and keeps the track (and task, motion) in
// OUT/manifest.json: when trajectory.json is missing, the entry of a manifest.json in the folder's
// parent or grandparent whose video or last frame lies in the folder supplies them.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "data/manifest.h"
#include "data/representation.h"

namespace motif::data {

// True when `dir` is a folder holding frames/, a video.*, last.png/jpg or trajectory.json.
bool is_demo_folder(const std::string& dir);

class DemoFolderLoader {
 public:
  // The demo of `dir` (id = folder name, source = the folder). DataError naming the folder when it
  // is not a demo folder or its trajectory.json is malformed.
  Demo load(const std::string& dir);

  // DataError naming the folder and the missing item when `demo` (from load) lacks what `rep`
  // needs: traj a last frame (or video) and a trajectory, raw a last frame (or video),
  // storyboard/flow a video.
  static void check_renderable(const Demo& demo, const Representation& rep);

 private:
  const std::vector<Demo>& manifest(const std::string& path);
  std::map<std::string, std::vector<Demo>> manifests_;  // cached: rank reads many sibling folders
};

}  // namespace motif::data
