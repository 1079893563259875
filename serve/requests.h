// The API's requests, parsed and checked before any model work: JSON bodies (images as base64) and
// multipart forms (images as file parts) give the same structs. Every problem is an ApiError (400,
// or 413 over a limit) naming the field. Torch-free (fuzzed: tests/fuzz/targets/serve_request.cpp).
//
// POST /v1/score  {"task": T, "motions": [M, ...] | "motion": M,
//                  "image": B64                                   the rendered representation, or
//                  "trajectory": [[x, y], ...], "last_frame": B64 drawn with the run's representation
//                  [, "threshold": 0..1] [, "return_image": true]}
// POST /v1/rank   {"task": T, "motion": M, "candidates": [{"name": N, "image" | "trajectory" +
//                  "last_frame"}, ...] [, "top": K]}
// Multipart: the same names as form fields; images as file parts, "trajectory" and "motions" as
// JSON text, "motion" repeatable.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "data/manifest.h"

namespace motif::serve {

struct RequestLimits {
  int64_t max_descriptions = 256;   // motions in one /v1/score request
  int64_t max_candidates = 256;     // candidates in one /v1/rank request
  int64_t max_pixels = 4096 * 4096; // per image, from its header (before decoding)
  int64_t max_trajectory_points = 10000;
  size_t max_text_bytes = data::kMaxTextBytes;  // task, each motion, names
};

// One thing to score: the representation image itself, or a last frame and the trajectory to draw.
struct MotionInput {
  std::string name;            // rank: the candidate's name; score: "image" or "trajectory"
  std::string image;           // encoded PNG/JPEG bytes (the representation, or the last frame)
  bool is_trajectory = false;  // image is the last frame, `trajectory` is drawn on it
  std::vector<data::Point2> trajectory;
  std::string field;           // where it came from, for messages ("image", "candidates[2]")
};

struct ScoreRequest {
  MotionInput input;
  std::string task;
  std::vector<std::string> motions;
  std::optional<double> threshold;  // none: argmax
  bool return_image = false;        // answer with the rendered representation (PNG, base64)
};

struct RankRequest {
  std::vector<MotionInput> candidates;
  std::string task, motion;
  int64_t top = 0;  // 0: all
};

// Form fields of a multipart body: name -> content (file parts' bytes), repeated names kept.
using FormFields = std::multimap<std::string, std::string>;

ScoreRequest parse_score_json(const std::string& body, const RequestLimits& limits);
ScoreRequest parse_score_form(const FormFields& fields, const RequestLimits& limits);
RankRequest parse_rank_json(const std::string& body, const RequestLimits& limits);

}  // namespace motif::serve
