// `motif synth`: a complete MotIF-like dataset, offline and deterministic from a seed.
//
// Layout of --out (written to a temporary sibling, then swapped in):
//   manifest.json             the demos, in the manifest schema of data/manifest.h
//   synth.json                options, counts per split, the catalogue version
//   demos/<id>/frames/NNN.png  (or demos/<id>/video.mp4 with video_format "mp4")
//   demos/<id>/last.png
// Splits: per agent, 15% test (unseen viewpoints, unseen object looks, paraphrased motion
// descriptions), 10% val (seen conditions, held-out demos), the rest train.
#pragma once

#include <cstdint>
#include <string>

namespace motif::data {

struct SynthOptions {
  std::string out;
  int human = 200;
  int robot = 200;
  uint64_t seed = 0;
  int frame_size = 128;   // frames are frame_size x frame_size
  int frames = 24;        // frames per demo
  std::string video_format = "frames";  // "frames" (PNG folder) or "mp4"
  double val_fraction = 0.10;
  double test_fraction = 0.15;
  // "manifest": the layout above; "motif1k": the MotIF-1K release's (data/synth_motif1k.h), with
  // synth.json beside MotIF/.
  std::string layout = "manifest";
  bool force = false;  // replace an --out that is not a motif synth folder
};

struct SynthSummary {
  int demos = 0, train = 0, val = 0, test = 0;
  double seconds = 0.0;
};

SynthSummary synthesize(const SynthOptions& options);

}  // namespace motif::data
