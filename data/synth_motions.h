// The synthetic motion catalogue: the paper's 13 task categories, each with 2-5 motions built
// from its motion primitives (directions, convex/concave curves, circles CW/CCW k times,
// oscillations while translating, repeated strokes) and grounded motions (detour left/right of an
// object, move over it, get closer/farther). Coordinates are normalised to [0, 1]^2, y down.
#pragma once

#include <random>
#include <string>
#include <vector>

#include "data/manifest.h"

namespace motif::data::synth {

enum class Primitive {
  kLine,            // straight along `dir`
  kArc,             // from A to A + dir with a bulge: convex (+1) bulges up, concave (-1) down
  kCircle,          // k full circles, cw = +1 (clockwise on screen) / ccw = -1
  kOscillate,       // back and forth along `dir` k times around a point
  kOscTranslate,    // oscillation along `osc` k times while translating along `dir`
  kStrokes,         // k repeated strokes start -> start + dir -> start
  kSpiral,          // k circles (cw sign) while translating along `dir`
  kDetour,          // from below the object to above it, passing on side -1 (left) / +1 (right)
  kOver,            // straight through the object's position, left to right
  kCloser,          // towards the object, stopping at its edge
  kFarther,         // from the object's edge away from it
};

struct MotionSpec {
  std::string motion;      // canonical description
  std::string paraphrase;  // test-split description
  Primitive primitive = Primitive::kLine;
  float dir_x = 1.f, dir_y = 0.f;  // main direction (unit)
  float osc_x = 0.f, osc_y = 1.f;  // oscillation direction
  int k = 1;                       // repetitions
  int sign = 1;                    // cw/ccw, convex/concave, left/right
};

struct CategorySpec {
  std::string name;        // e.g. "shake"
  std::string task;        // task instruction
  std::string object;      // what grounded motions refer to ("" when none)
  std::vector<MotionSpec> motions;
};

const std::vector<CategorySpec>& catalogue();

// A motion instance in normalised coordinates: a dense path (u = 0..1 uniformly, kPathPoints
// points) and the grounding object.
struct MotionPath {
  std::vector<Point2> dense;
  Point2 object{0.5f, 0.5f};
  float object_radius = 0.07f;
};

constexpr int kPathPoints = 241;

// Random start, scale and phase from rng; the path (and object) is fitted into [0.1, 0.9]^2.
MotionPath make_motion_path(const MotionSpec& spec, std::mt19937_64& rng);

// Samples `frames` points along the dense path with the embodiment's speed profile:
// human = minimum-jerk (10t^3 - 15t^4 + 6t^5) plus Gaussian jitter; robot = trapezoidal velocity
// (25% ramps), no jitter.
std::vector<Point2> sample_timing(const MotionPath& path, int frames, const std::string& agent,
                                  std::mt19937_64& rng);

}  // namespace motif::data::synth
