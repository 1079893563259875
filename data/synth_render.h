// Rendering of synthetic scenes: a viewpoint-dependent background (tint, floor pattern, camera
// offset), a grounding object and distractors, and the agent whose point of interest follows the
// trajectory. The embodiments look different: a human arm (skin tone, from the bottom edge, round
// hand) vs a robot arm (dark grey, from the top edge, two-finger gripper).
#pragma once

#include <opencv2/core.hpp>

#include <random>
#include <string>
#include <vector>

#include "data/manifest.h"

namespace motif::data::synth {

constexpr int kTrainViewpoints = 3;  // viewpoints 0..2 appear in train/val
constexpr int kViewpoints = 5;       // 3..4 only in test

// Object looks: the first kTrainObjects appear in train/val, the rest only in test.
constexpr int kTrainObjects = 3;
constexpr int kObjects = 5;

struct SceneObject {
  int look = 0;  // index into the object looks
  Point2 centre;  // normalised
  float radius = 0.07f;
};

struct Scene {
  int size = 128;
  int viewpoint = 0;
  std::string agent = "human";
  std::vector<SceneObject> objects;  // objects[0] is the grounding object
  uint32_t texture_seed = 0;
};

// Viewpoint camera: normalised scene point -> normalised image point.
Point2 view_transform(int viewpoint, Point2 p);

// Draws the scene with the agent's point of interest at `poi_px` (image pixels). RGB uint8.
cv::Mat render_frame(const Scene& scene, Point2 poi_px);

}  // namespace motif::data::synth
