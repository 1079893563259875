// Reads one shard (schema in shard_format.h) without loading it: opening validates the header
// and index datasets and keeps the small per-image index (split, pair offsets); images and pairs
// are read on demand. Every failure is a DataError naming the file and the dataset, e.g.
//   "shards/shard-00003.h5: dataset /pairs/label: expected 1100 elements, got 1000".
// Thread-safe (all HDF5 calls hold h5::mutex()).
//
// Usage:
//   ShardReader r("shards/shard-00000.h5");
//   cv::Mat img = r.read_image(0);                // S x S x 3 RGB uint8
//   auto pairs = r.read_group_pairs(0);           // all pairs of image 0
//   if (r.features().present) auto f = r.read_features(0);  // [T, Dv] cached tower features
#pragma once

#include <H5Cpp.h>
#include <opencv2/core.hpp>

#include <memory>
#include <string>
#include <vector>

#include "data/shard_format.h"

namespace motif::data {

class ShardReader {
 public:
  explicit ShardReader(const std::string& path);
  ~ShardReader();
  ShardReader(const ShardReader&) = delete;
  ShardReader& operator=(const ShardReader&) = delete;

  const std::string& path() const { return path_; }
  const ShardHeader& header() const { return header_; }
  int64_t num_images() const { return num_images_; }
  int64_t num_pairs() const { return num_pairs_; }

  // Per-image index, loaded at open.
  const std::vector<std::string>& image_splits() const { return image_splits_; }
  const std::vector<int64_t>& pair_offsets() const { return offsets_; }  // size num_images + 1
  int64_t pairs_of(int64_t image) const { return offsets_.at(static_cast<size_t>(image) + 1) - offsets_.at(static_cast<size_t>(image)); }

  std::vector<std::string> read_demo_ids() const;

  cv::Mat read_image(int64_t i) const;

  // Cached vision features (schema v2, `motif cache-features`): present() is false without them.
  // Opening validates their attributes, stored type and shape [num_images, tokens, dim].
  const ShardFeatureInfo& features() const { return feature_info_; }
  ImageFeatures read_features(int64_t i) const;  // [tokens, dim] of image i
  PairInfo read_pair(int64_t j) const;
  std::vector<PairInfo> read_pairs(int64_t begin, int64_t count) const;
  std::vector<PairInfo> read_group_pairs(int64_t image) const;
  // One whole column of the pairs table (for statistics).
  std::vector<std::string> read_pair_strings(const std::string& field) const;
  std::vector<uint8_t> read_labels() const;

 private:
  H5::DataSet open_ds(const std::string& name) const;
  void open_features();
  [[noreturn]] void fail(const std::string& dataset, const std::string& what) const;

  std::string path_;
  std::unique_ptr<H5::H5File> file_;
  ShardHeader header_;
  int64_t num_images_ = 0, num_pairs_ = 0;
  H5::DataSet images_, image_index_, label_, similarity_, features_;
  ShardFeatureInfo feature_info_;
  H5::DataSet strings_[6];
  std::vector<std::string> image_splits_;
  std::vector<int64_t> offsets_;
};

}  // namespace motif::data
