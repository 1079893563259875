// Adds cached vision-tower features (/features/vision_features, schema v2) to an existing shard
// without ever leaving a half-written shard behind: the shard is copied object by object (H5Ocopy,
// raw chunks, no recompression) into an in-memory HDF5 file without its old /features group, the
// features are written there image range by image range, and finish() writes the file's image
// atomically over <path> (write_text_atomically: a full disk is a clean error, as HDF5 itself never
// writes to disk). A writer destroyed before finish() drops the copy; the original shard is
// untouched until the rename. A v1 shard becomes v2; an existing cache is replaced.
//
// Usage (motif cache-features):
//   ShardFeatureWriter w(path, header, num_images, num_pairs, info);  // info: dtype, tokens, dim, hash
//   w.write(first_image, count, bytes);  // count images x [tokens, dim] in info.dtype, any order
//   w.finish();                          // every image written once, then rename into place
#pragma once

#include <H5Cpp.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "data/shard_format.h"

namespace motif::data {

class ShardFeatureWriter {
 public:
  ShardFeatureWriter(std::string path, const ShardHeader& header, int64_t num_images,
                     int64_t num_pairs, ShardFeatureInfo info);
  ~ShardFeatureWriter();
  ShardFeatureWriter(const ShardFeatureWriter&) = delete;
  ShardFeatureWriter& operator=(const ShardFeatureWriter&) = delete;

  // Images [first, first + count) from `data`: count * tokens * dim elements of info.dtype
  // (bf16 as uint16 bit patterns), row-major.
  void write(int64_t first, int64_t count, const void* data);

  // Writes the copy over the shard; DataError unless every image was written.
  void finish();

  // The in-memory copy's name ("<path>.features.tmp.<pid>"): never a file on disk.
  const std::string& temp_path() const { return tmp_; }

 private:
  std::string path_, tmp_;
  ShardFeatureInfo info_;
  int64_t num_images_ = 0;
  std::vector<bool> written_;
  std::unique_ptr<H5::H5File> file_;
  H5::DataSet features_;
};

}  // namespace motif::data
