#include "data/synth_motions.h"

#include <algorithm>
#include <cmath>
#include <functional>

#include "common/error.h"

namespace motif::data::synth {
namespace {

constexpr float kPi = 3.14159265358979f;

MotionSpec mk(std::string motion, std::string para, Primitive p, float dx, float dy, int k = 1,
              int sign = 1, float ox = 0.f, float oy = 1.f) {
  MotionSpec s;
  s.motion = std::move(motion);
  s.paraphrase = std::move(para);
  s.primitive = p;
  const float n = std::hypot(dx, dy);
  s.dir_x = n > 0 ? dx / n : 1.f;
  s.dir_y = n > 0 ? dy / n : 0.f;
  s.osc_x = ox;
  s.osc_y = oy;
  s.k = k;
  s.sign = sign;
  return s;
}

std::vector<CategorySpec> build_catalogue() {
  using P = Primitive;
  return {
      {"navigation_indoor", "go to the door", "chair",
       {mk("take a detour to the left of the chair", "walk around the chair on its left side",
           P::kDetour, 0, -1, 1, -1),
        mk("take a detour to the right of the chair", "pass the chair on its right side",
           P::kDetour, 0, -1, 1, 1),
        mk("go straight forward", "head ahead in a straight line", P::kLine, 0, -1)}},
      {"navigation_outdoor", "walk to the bench", "tree",
       {mk("walk forward in a zigzag path", "head ahead while weaving left and right",
           P::kOscTranslate, 0, -1, 3, 1, 1, 0),
        mk("walk along a curve bending to the right", "follow an arc that bends rightward",
           P::kArc, 0.6f, -1, 1, 1),
        mk("walk closer to the tree", "approach the tree", P::kCloser, 0, 0)}},
      {"draw_path", "draw a path on the paper", "",
       {mk("draw a circle clockwise", "trace one clockwise loop", P::kCircle, 1, 0, 1, 1),
        mk("draw a circle counterclockwise", "trace one anticlockwise loop", P::kCircle, 1, 0, 1, -1),
        mk("draw a wavy line from left to right", "sketch a wave heading rightward",
           P::kOscTranslate, 1, 0, 2, 1, 0, 1),
        mk("draw a straight diagonal line down to the right",
           "sketch a slanted stroke toward the bottom right", P::kLine, 1, 1)}},
      {"shake", "shake the bottle", "",
       {mk("shake up and down 3 times", "move it vertically back and forth three times",
           P::kOscillate, 0, 1, 3),
        mk("shake left and right 2 times", "move it side to side twice", P::kOscillate, 1, 0, 2),
        mk("shake up and down while moving to the right",
           "bob it vertically as it travels rightward", P::kOscTranslate, 1, 0, 4, 1, 0, 1)}},
      {"pick_and_place", "move the cup to the plate", "box",
       {mk("move the cup over the box", "carry the cup straight across the box", P::kOver, 1, 0),
        mk("move it to the right in a convex arc", "carry it rightward along an upward bulge",
           P::kArc, 1, 0, 1, 1),
        mk("move it to the right in a concave arc", "carry it rightward along a sagging curve",
           P::kArc, 1, 0, 1, -1),
        mk("move it straight to the left", "slide it leftward in a line", P::kLine, -1, 0)}},
      {"stir", "stir the soup", "",
       {mk("stir clockwise 2 times", "make two clockwise stirring loops", P::kCircle, 1, 0, 2, 1),
        mk("stir counterclockwise 3 times", "make three anticlockwise stirring loops", P::kCircle,
           1, 0, 3, -1),
        mk("stir back and forth 3 times", "push the spoon to and fro thrice", P::kStrokes, 1, -1, 3)}},
      {"wipe", "wipe the table", "",
       {mk("wipe left and right 3 times", "sweep side to side three times", P::kStrokes, 1, 0, 3),
        mk("wipe up and down 2 times", "sweep vertically twice", P::kStrokes, 0, 1, 2),
        mk("wipe in small circles moving to the right", "scrub with little loops going rightward",
           P::kSpiral, 1, 0, 3, 1)}},
      {"open_close_cabinet", "open the cabinet door", "",
       {mk("pull the door open along a curve to the left",
           "swing it open following a leftward curve", P::kArc, -1, 0.3f, 1, -1),
        mk("push the door closed along a curve to the right",
           "swing it shut following a rightward curve", P::kArc, 1, -0.3f, 1, 1)}},
      {"spread_condiment", "spread the jam on the bread", "",
       {mk("spread in a zigzag going downward", "smear back and forth while moving down",
           P::kOscTranslate, 0, 1, 3, 1, 1, 0),
        mk("spread in circles counterclockwise 2 times", "smear in two anticlockwise loops",
           P::kCircle, 1, 0, 2, -1),
        mk("spread with straight strokes up and down 3 times", "smear with three vertical strokes",
           P::kStrokes, 0, -1, 3)}},
      {"handover", "hand the cup to the person", "person",
       {mk("move straight toward the person", "bring it directly to the person", P::kCloser, 0, 0),
        mk("move away from the person", "pull it back from the person", P::kFarther, 0, 0),
        mk("hand it over in an upward arc to the right", "pass it rightward along a raised curve",
           P::kArc, 1, 0, 1, 1)}},
      {"brush_hair", "brush the hair", "",
       {mk("brush downward 3 times", "make three downward brushing strokes", P::kStrokes, 0, 1, 3),
        mk("brush in one long curve down to the right", "comb along a single arc toward the lower right",
           P::kArc, 0.6f, 1, 1, -1)}},
      {"tidy_hair", "tidy the hair", "",
       {mk("tidy with two small counterclockwise circles", "smooth it with a pair of anticlockwise loops",
           P::kCircle, 1, 0, 2, -1),
        mk("smooth it to the left in a straight line", "flatten it leftward in one line", P::kLine,
           -1, 0),
        mk("pat it left and right 4 times", "dab side to side four times", P::kOscillate, 1, 0, 4)}},
      {"style_hair", "style the hair", "",
       {mk("twirl it clockwise twice while moving down", "curl it in two clockwise turns going down",
           P::kSpiral, 0, 1, 2, 1),
        mk("wave it side to side while moving down", "sway it laterally on the way down",
           P::kOscTranslate, 0, 1, 3, 1, 1, 0)}},
  };
}

float uniform(std::mt19937_64& rng, float a, float b) {
  return std::uniform_real_distribution<float>(a, b)(rng);
}

// Fits path and object into [lo, hi]^2 (shrinking only, keeping the aspect ratio).
void fit(MotionPath& m, float lo, float hi) {
  float x0 = m.object.x - m.object_radius, x1 = m.object.x + m.object_radius;
  float y0 = m.object.y - m.object_radius, y1 = m.object.y + m.object_radius;
  for (const auto& p : m.dense) {
    x0 = std::min(x0, p.x), x1 = std::max(x1, p.x), y0 = std::min(y0, p.y), y1 = std::max(y1, p.y);
  }
  const float span = std::max(x1 - x0, y1 - y0);
  const float s = std::min(1.f, (hi - lo) / std::max(span, 1e-6f));
  const float cx = (x0 + x1) / 2, cy = (y0 + y1) / 2;
  float tx = 0, ty = 0;  // keep the centre unless it must move to fit
  const float hw = (x1 - x0) * s / 2, hh = (y1 - y0) * s / 2;
  tx = std::clamp(cx, lo + hw, hi - hw) - cx;
  ty = std::clamp(cy, lo + hh, hi - hh) - cy;
  auto tf = [&](Point2 p) { return Point2{cx + (p.x - cx) * s + tx, cy + (p.y - cy) * s + ty}; };
  for (auto& p : m.dense) p = tf(p);
  m.object = tf(m.object);
  m.object_radius *= s;
}

}  // namespace

const std::vector<CategorySpec>& catalogue() {
  static const std::vector<CategorySpec> c = build_catalogue();
  return c;
}

MotionPath make_motion_path(const MotionSpec& s, std::mt19937_64& rng) {
  MotionPath m;
  const float L = uniform(rng, 0.45f, 0.6f);  // overall extent
  const Point2 c{uniform(rng, 0.4f, 0.6f), uniform(rng, 0.4f, 0.6f)};
  const float dx = s.dir_x, dy = s.dir_y, nx = -dy, ny = dx;  // n: left normal on screen
  m.object = c;
  m.object_radius = uniform(rng, 0.06f, 0.08f);
  const float R = m.object_radius;
  const float phase = uniform(rng, 0.f, 2 * kPi);
  std::function<Point2(float)> f;
  const Point2 a{c.x - dx * L / 2, c.y - dy * L / 2};  // start of a centred segment
  switch (s.primitive) {
    case Primitive::kLine:
      f = [=](float u) { return Point2{a.x + dx * L * u, a.y + dy * L * u}; };
      break;
    case Primitive::kArc: {
      // Bulge h along the screen-up side of the segment for convex (+1), down for concave.
      const float up = (ny < 0 || (ny == 0 && nx < 0)) ? 1.f : -1.f;
      const float h = 0.3f * L * static_cast<float>(s.sign) * up;
      f = [=](float u) {
        const float b = 4 * u * (1 - u) * h;
        return Point2{a.x + dx * L * u + nx * b, a.y + dy * L * u + ny * b};
      };
      break;
    }
    case Primitive::kCircle: {
      const float r = L * 0.4f, k = static_cast<float>(s.k), sg = static_cast<float>(s.sign);
      f = [=](float u) {
        const float t = phase + sg * 2 * kPi * k * u;
        return Point2{c.x + r * std::cos(t), c.y + r * std::sin(t)};
      };
      break;
    }
    case Primitive::kOscillate: {
      const float A = L * 0.45f, k = static_cast<float>(s.k);
      f = [=](float u) {
        const float o = A * std::sin(2 * kPi * k * u);
        return Point2{c.x + dx * o, c.y + dy * o};
      };
      break;
    }
    case Primitive::kOscTranslate: {
      const float A = L * 0.18f, k = static_cast<float>(s.k), ox = s.osc_x, oy = s.osc_y;
      f = [=](float u) {
        const float o = A * std::sin(2 * kPi * k * u);
        return Point2{a.x + dx * L * u + ox * o, a.y + dy * L * u + oy * o};
      };
      break;
    }
    case Primitive::kStrokes: {
      const float k = static_cast<float>(s.k);
      f = [=](float u) {
        const float w = k * u - std::floor(k * u);
        const float tri = u >= 1.f ? 0.f : 1.f - std::abs(2 * w - 1);  // 0 -> 1 -> 0 per stroke
        return Point2{a.x + dx * L * tri, a.y + dy * L * tri};
      };
      break;
    }
    case Primitive::kSpiral: {
      const float r = L * 0.14f, k = static_cast<float>(s.k), sg = static_cast<float>(s.sign);
      f = [=](float u) {
        const float t = phase + sg * 2 * kPi * k * u;
        return Point2{a.x + dx * L * u + r * std::cos(t), a.y + dy * L * u + r * std::sin(t)};
      };
      break;
    }
    case Primitive::kDetour: {
      // Forward is screen-up; pass the object on the left (sign -1) or right (+1).
      const float side = static_cast<float>(s.sign) * (R + 0.12f);
      f = [=](float u) {
        return Point2{c.x + side * std::sin(kPi * u), c.y + L / 2 - L * u};
      };
      break;
    }
    case Primitive::kOver:
      f = [=](float u) { return Point2{c.x - L / 2 + L * u, c.y + 0.02f * std::sin(kPi * u)}; };
      break;
    case Primitive::kCloser:
    case Primitive::kFarther: {
      const float ang = uniform(rng, 0.f, 2 * kPi);
      const float ex = std::cos(ang), ey = std::sin(ang);
      const float near_d = R + 0.04f, far_d = R + L * 0.75f;
      const bool closer = s.primitive == Primitive::kCloser;
      f = [=](float u) {
        const float d = closer ? far_d + (near_d - far_d) * u : near_d + (far_d - near_d) * u;
        return Point2{c.x + ex * d, c.y + ey * d};
      };
      break;
    }
  }
  m.dense.reserve(kPathPoints);
  for (int i = 0; i < kPathPoints; ++i) m.dense.push_back(f(static_cast<float>(i) / (kPathPoints - 1)));
  fit(m, 0.1f, 0.9f);
  return m;
}

std::vector<Point2> sample_timing(const MotionPath& path, int frames, const std::string& agent,
                                  std::mt19937_64& rng) {
  MOTIF_CHECK(frames >= 2, "synth: need at least 2 frames, got {}", frames);
  const bool human = agent == "human";
  std::normal_distribution<float> jitter(0.f, 0.006f);
  std::vector<Point2> out;
  for (int i = 0; i < frames; ++i) {
    const float t = static_cast<float>(i) / static_cast<float>(frames - 1);
    float u;
    if (human) {
      u = t * t * t * (10 - 15 * t + 6 * t * t);
    } else {  // trapezoid: accelerate over 25%, cruise, decelerate over the last 25%
      const float r = 0.25f, vmax = 1.f / (1 - r);
      if (t < r) {
        u = 0.5f * vmax * t * t / r;
      } else if (t < 1 - r) {
        u = 0.5f * vmax * r + vmax * (t - r);
      } else {
        const float e = 1 - t;
        u = 1 - 0.5f * vmax * e * e / r;
      }
    }
    const float x = std::clamp(u, 0.f, 1.f) * (kPathPoints - 1);
    const int i0 = std::min(static_cast<int>(x), kPathPoints - 2);
    const float w = x - static_cast<float>(i0);
    const Point2& p0 = path.dense[static_cast<size_t>(i0)];
    const Point2& p1 = path.dense[static_cast<size_t>(i0 + 1)];
    Point2 p{p0.x + (p1.x - p0.x) * w, p0.y + (p1.y - p0.y) * w};
    if (human && i > 0 && i + 1 < frames) {
      p.x += jitter(rng);
      p.y += jitter(rng);
    }
    out.push_back(p);
  }
  return out;
}

}  // namespace motif::data::synth
