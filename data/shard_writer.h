// Writes one shard (schema in shard_format.h) to "<path>.tmp.<pid>" and renames it to <path> in
// finish(); a writer destroyed without finish() removes its temporary file.
//
// Usage:
//   ShardWriter w(path, header);
//   w.add_group(image_rgb, demo_id, split, pairs);   // per demo, image S x S x 3
//   w.finish();
#pragma once

#include <H5Cpp.h>
#include <opencv2/core.hpp>

#include <memory>
#include <string>
#include <vector>

#include "data/shard_format.h"

namespace motif::data {

class ShardWriter {
 public:
  ShardWriter(std::string path, ShardHeader header);
  ~ShardWriter();
  ShardWriter(const ShardWriter&) = delete;
  ShardWriter& operator=(const ShardWriter&) = delete;

  // Appends one image and its pairs (image_size x image_size RGB uint8; at least one pair).
  void add_group(const cv::Mat& image, const std::string& demo_id, const std::string& split,
                 const std::vector<PairInfo>& pairs);

  int64_t num_images() const { return num_images_; }
  int64_t num_pairs() const { return static_cast<int64_t>(pairs_.size()); }

  // Writes the metadata, closes and renames into place.
  void finish();

 private:
  std::string path_, tmp_;
  ShardHeader header_;
  std::unique_ptr<H5::H5File> file_;
  H5::DataSet images_;
  int64_t num_images_ = 0;
  std::vector<std::string> demo_ids_, splits_;
  std::vector<int64_t> offsets_{0};
  std::vector<PairInfo> pairs_;
  std::vector<int64_t> pair_image_;
};

}  // namespace motif::data
