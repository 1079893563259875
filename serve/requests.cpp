#include "serve/requests.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cmath>

#include "common/strings.h"
#include "serve/api_error.h"
#include "serve/base64.h"
#include "serve/image_header.h"

namespace motif::serve {
namespace {
using nlohmann::json;

json parse_object(const std::string& body) {
  json j;
  try {
    j = json::parse(body);
  } catch (const json::exception& e) {
    bad_request(fmt::format("the body is not valid JSON ({})", first_line(e.what())));
  }
  if (!j.is_object()) bad_request(fmt::format("the body must be a JSON object, got {}", j.type_name()));
  return j;
}

std::string checked_text(std::string text, const std::string& field, const RequestLimits& limits) {
  if (text.empty()) bad_request(fmt::format("'{}' is empty", field));
  if (text.size() > limits.max_text_bytes) {
    bad_request(fmt::format("'{}' is {} bytes; at most {} are accepted", field, text.size(), limits.max_text_bytes));
  }
  return text;
}

std::string text_field(const json& j, const std::string& key, const std::string& where, const RequestLimits& limits) {
  const std::string field = where.empty() ? key : where + "." + key;
  if (!j.contains(key)) bad_request(fmt::format("'{}' is missing", field));
  if (!j[key].is_string()) bad_request(fmt::format("'{}' must be a string, got {}", field, j[key].type_name()));
  return checked_text(j[key].get<std::string>(), field, limits);
}

std::vector<data::Point2> trajectory_from_json(const json& t, const std::string& field, const RequestLimits& limits) {
  if (!t.is_array()) bad_request(fmt::format("'{}' must be a list of [x, y] points, got {}", field, t.type_name()));
  if (static_cast<int64_t>(t.size()) > limits.max_trajectory_points) {
    too_large(fmt::format("'{}' has {} points; at most {} are accepted", field, t.size(), limits.max_trajectory_points));
  }
  std::vector<data::Point2> points;
  points.reserve(t.size());
  for (size_t i = 0; i < t.size(); ++i) {
    const auto& p = t[i];
    if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number()) {
      bad_request(fmt::format("'{}[{}]' must be [x, y] (two numbers), got {}", field, i, p.dump()));
    }
    const double x = p[0].get<double>(), y = p[1].get<double>();
    if (!std::isfinite(x) || !std::isfinite(y) || std::fabs(x) > 1e6 || std::fabs(y) > 1e6) {
      bad_request(fmt::format("'{}[{}]' = [{}, {}]: coordinates must be finite pixels", field, i, x, y));
    }
    points.push_back({static_cast<float>(x), static_cast<float>(y)});
  }
  return points;
}

// A form field holding JSON text.
json form_json(const std::string& text, const std::string& field) {
  try {
    return json::parse(text);
  } catch (const json::exception& e) {
    bad_request(fmt::format("form field '{}' is not valid JSON ({})", field, first_line(e.what())));
  }
}

std::vector<data::Point2> trajectory_from_text(const std::string& text, const std::string& field,
                                               const RequestLimits& limits) {
  json t = form_json(text, field);
  if (t.is_object() && t.contains("trajectory")) t = t["trajectory"];  // trajectory.json's other form
  return trajectory_from_json(t, field, limits);
}

// "image" XOR ("trajectory" + "last_frame") of a JSON object.
MotionInput input_from_json(const json& j, const std::string& where, const RequestLimits& limits) {
  auto field = [&](const char* key) { return where.empty() ? std::string(key) : where + "." + key; };
  auto image_bytes = [&](const char* key) {
    if (!j[key].is_string()) bad_request(fmt::format("'{}' must be a base64 string, got {}", field(key), j[key].type_name()));
    std::string bytes = base64_decode(j[key].get_ref<const std::string&>(), field(key));
    check_image(bytes, limits.max_pixels, field(key));
    return bytes;
  };
  MotionInput in;
  in.field = where.empty() ? "image" : where;
  const bool has_image = j.contains("image"), has_traj = j.contains("trajectory") || j.contains("last_frame");
  if (has_image && has_traj) {
    bad_request(fmt::format("'{}': give either 'image' or 'trajectory' + 'last_frame', not both", in.field));
  }
  if (has_image) {
    in.image = image_bytes("image");
    in.name = "image";
    return in;
  }
  if (!has_traj) bad_request(fmt::format("'{}' is missing (or 'trajectory' + 'last_frame')", field("image")));
  if (!j.contains("last_frame")) bad_request(fmt::format("'{}' is missing (the frame to draw the trajectory on)", field("last_frame")));
  if (!j.contains("trajectory")) bad_request(fmt::format("'{}' is missing", field("trajectory")));
  in.is_trajectory = true;
  in.name = "trajectory";
  in.image = image_bytes("last_frame");
  in.trajectory = trajectory_from_json(j["trajectory"], field("trajectory"), limits);
  return in;
}

void check_motion_count(size_t count, const RequestLimits& limits) {
  if (count == 0) bad_request("'motions' is empty: give at least one motion description");
  if (static_cast<int64_t>(count) > limits.max_descriptions) {
    too_large(fmt::format("{} motion descriptions in one request; at most {} are accepted (--max-descriptions)", count,
                          limits.max_descriptions));
  }
}

// A JSON list of motion descriptions ("motions" of a body, or of a form as JSON text).
std::vector<std::string> motions_from_json(const json& m, const RequestLimits& limits) {
  if (!m.is_array()) bad_request(fmt::format("'motions' must be a list of strings, got {}", m.type_name()));
  check_motion_count(m.size(), limits);
  std::vector<std::string> motions;
  for (size_t i = 0; i < m.size(); ++i) {
    const std::string field = fmt::format("motions[{}]", i);
    if (!m[i].is_string()) bad_request(fmt::format("'{}' must be a string, got {}", field, m[i].type_name()));
    motions.push_back(checked_text(m[i].get<std::string>(), field, limits));
  }
  return motions;
}

double checked_threshold(double t) {
  if (!(t >= 0.0 && t <= 1.0)) bad_request(fmt::format("'threshold' = {} is outside [0, 1]", t));
  return t;
}

}  // namespace

ScoreRequest parse_score_json(const std::string& body, const RequestLimits& limits) {
  const json j = parse_object(body);
  ScoreRequest r;
  r.task = text_field(j, "task", "", limits);
  if (j.contains("motions") && j.contains("motion")) bad_request("give either 'motions' (a list) or 'motion', not both");
  if (j.contains("motion")) {
    r.motions.push_back(text_field(j, "motion", "", limits));
  } else if (j.contains("motions")) {
    r.motions = motions_from_json(j["motions"], limits);
  } else {
    bad_request("'motions' is missing (a list of motion descriptions, or 'motion')");
  }
  r.input = input_from_json(j, "", limits);
  if (j.contains("threshold")) {
    if (!j["threshold"].is_number()) bad_request(fmt::format("'threshold' must be a number, got {}", j["threshold"].type_name()));
    r.threshold = checked_threshold(j["threshold"].get<double>());
  }
  if (j.contains("return_image")) {
    if (!j["return_image"].is_boolean()) bad_request("'return_image' must be true or false");
    r.return_image = j["return_image"].get<bool>();
  }
  return r;
}

ScoreRequest parse_score_form(const FormFields& fields, const RequestLimits& limits) {
  auto one = [&](const std::string& key) -> const std::string* {
    if (fields.count(key) > 1) bad_request(fmt::format("form field '{}' is given {} times", key, fields.count(key)));
    const auto it = fields.find(key);
    return it == fields.end() ? nullptr : &it->second;
  };
  ScoreRequest r;
  const std::string* task = one("task");
  if (task == nullptr) bad_request("form field 'task' is missing");
  r.task = checked_text(*task, "task", limits);
  const auto motions = fields.equal_range("motion");
  const std::string* motions_json = one("motions");
  if (motions.first != motions.second && motions_json != nullptr) bad_request("give either 'motions' (JSON list) or 'motion' fields, not both");
  if (motions_json != nullptr) {
    r.motions = motions_from_json(form_json(*motions_json, "motions"), limits);
  } else {
    check_motion_count(static_cast<size_t>(std::distance(motions.first, motions.second)), limits);
    size_t i = 0;
    for (auto it = motions.first; it != motions.second; ++it, ++i) {
      r.motions.push_back(checked_text(it->second, fmt::format("motion #{}", i + 1), limits));
    }
  }
  const std::string *image = one("image"), *last = one("last_frame"), *traj = one("trajectory");
  if (image != nullptr && (last != nullptr || traj != nullptr)) {
    bad_request("give either an 'image' part or 'trajectory' + 'last_frame', not both");
  }
  if (image != nullptr) {
    r.input.name = r.input.field = "image";
    r.input.image = *image;
  } else {
    if (last == nullptr) bad_request("form field 'image' is missing (or 'trajectory' + 'last_frame')");
    if (traj == nullptr) bad_request("form field 'trajectory' is missing (JSON [[x, y], ...])");
    r.input.name = "trajectory";
    r.input.field = "last_frame";
    r.input.is_trajectory = true;
    r.input.image = *last;
    r.input.trajectory = trajectory_from_text(*traj, "trajectory", limits);
  }
  check_image(r.input.image, limits.max_pixels, r.input.field);
  if (const std::string* t = one("threshold")) {
    char* end = nullptr;
    const double v = std::strtod(t->c_str(), &end);
    if (t->empty() || end != t->c_str() + t->size()) bad_request(fmt::format("'threshold' = '{}' is not a number", *t));
    r.threshold = checked_threshold(v);
  }
  if (const std::string* ri = one("return_image")) {
    if (*ri != "true" && *ri != "false" && *ri != "1" && *ri != "0") bad_request("'return_image' must be true or false");
    r.return_image = *ri == "true" || *ri == "1";
  }
  return r;
}

RankRequest parse_rank_json(const std::string& body, const RequestLimits& limits) {
  const json j = parse_object(body);
  RankRequest r;
  r.task = text_field(j, "task", "", limits);
  r.motion = text_field(j, "motion", "", limits);
  if (!j.contains("candidates")) bad_request("'candidates' is missing (a list of {\"name\", \"image\"} objects)");
  const auto& c = j["candidates"];
  if (!c.is_array()) bad_request(fmt::format("'candidates' must be a list, got {}", c.type_name()));
  if (c.empty()) bad_request("'candidates' is empty");
  if (static_cast<int64_t>(c.size()) > limits.max_candidates) {
    too_large(fmt::format("{} candidates in one request; at most {} are accepted (--max-candidates)", c.size(),
                          limits.max_candidates));
  }
  for (size_t i = 0; i < c.size(); ++i) {
    const std::string where = fmt::format("candidates[{}]", i);
    if (!c[i].is_object()) bad_request(fmt::format("'{}' must be an object, got {}", where, c[i].type_name()));
    MotionInput in = input_from_json(c[i], where, limits);
    in.name = c[i].contains("name") ? text_field(c[i], "name", where, limits) : fmt::format("candidate-{}", i);
    r.candidates.push_back(std::move(in));
  }
  if (j.contains("top")) {
    if (!j["top"].is_number_integer() || j["top"].get<int64_t>() < 0) bad_request("'top' must be a whole number >= 0");
    r.top = j["top"].get<int64_t>();
  }
  return r;
}

}  // namespace motif::serve
