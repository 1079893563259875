// HDF5 shard schema, version 3 (documented for users in docs/shards.md). One shard holds a few
// hundred demos: each rendered image once, and the demo's pairs (1 positive + N negatives)
// referencing it. All strings are fixed-length UTF-8, NUL-padded to the longest of their dataset
// (never variable-length: see shard_format.cpp); all datasets chunked + deflate.
//
//   /                         attrs schema_version (int32), representation, created_by,
//                             text_similarity (strings), image_size, negatives (int32),
//                             num_images, num_pairs (int64)
//   /images                   uint8 [N, S, S, 3] RGB, chunk [1, S, S, 3]
//   /image_meta/demo_id       str [N]
//   /image_meta/split         str [N]
//   /image_meta/pair_offsets  int64 [N + 1]: pairs of image i are [off[i], off[i+1])
//   /pairs/image_index        int64 [P]
//   /pairs/label              uint8 [P] (1 = the demo's own motion, 0 = negative)
//   /pairs/similarity         float32 [P] (text similarity to the demo's own motion; 1 for it)
//   /pairs/{task,motion,category,agent,demo_id,split}  str [P]
//   /features                 group, attr status = "empty" | "cached"
//   /features/vision_features (v2, written by `motif cache-features`, data/shard_features.h)
//                             [N, T, Dv] frozen-tower features per image: uint16 (bf16 bits) or
//                             float32, chunk [1, T, Dv], Fletcher-32 checksummed; attrs dtype
//                             ("bf16" | "f32"), tokens, dim, vision_hash (weights/vision_hash.h),
//                             source, created_by
//
// Versions 1 and 2 (v1 = v2 without /features/vision_features) stored variable-length strings;
// this build refuses them with a hint to rebuild.
#pragma once

#include <H5Cpp.h>

#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace motif::data {

constexpr int kShardSchemaVersion = 3;                // what this build writes
constexpr int kOldestReadableShardSchemaVersion = 3;  // v1, v2: variable-length strings
constexpr size_t kMaxStoredStringBytes = 65536;       // any one string (texts: data/manifest.h)

// Per-shard constants, stored as root attributes.
struct ShardHeader {
  int schema_version = kShardSchemaVersion;
  std::string representation;  // e.g. "traj"
  int image_size = 336;
  int negatives = 10;
  std::string text_similarity = "tfidf-cosine";
  std::string created_by;
};

// The cached vision features of a shard (attributes of /features/vision_features).
constexpr const char* kVisionFeaturesDataset = "/features/vision_features";
struct ShardFeatureInfo {
  bool present = false;
  std::string dtype;        // "bf16" (stored as uint16 bit patterns) or "f32"
  int64_t tokens = 0;       // T: image tokens per image (CLS dropped for strategy "default")
  int64_t dim = 0;          // Dv: vision hidden size
  std::string vision_hash;  // weights::vision_hash_hex of the tower that produced them
  std::string source;       // what produced them, e.g. "run out/demo/run" (informational)
  int64_t element_size() const { return dtype == "bf16" ? 2 : 4; }
  int64_t bytes_per_image() const { return tokens * dim * element_size(); }
};

// One image's cached features [tokens, dim], little-endian bf16 bits or float32 (per dtype).
struct ImageFeatures {
  std::string dtype;        // empty: no features
  int64_t tokens = 0, dim = 0;
  std::string vision_hash;
  std::vector<uint8_t> bytes;
  bool empty() const { return dtype.empty(); }
};

// The metadata of one pair (the image lives in the group / pair item that holds it).
struct PairInfo {
  std::string task, motion, category, agent, demo_id, split;
  int label = 0;
  float similarity = 0.f;
};

// Paths of the pair datasets, in the order they are written.
extern const char* const kPairStringFields[6];  // task, motion, category, agent, demo_id, split

namespace h5 {

// Serialises every HDF5 call made by motif::data (the C++ API is not thread-safe).
std::recursive_mutex& mutex();

// Turns off HDF5's automatic error printing (our errors carry the detail instead).
void quiet();

// Closes `dataset`, then `file` (the order HDF5 needs), and drops the file object; "" when both
// closed, else HDF5's message. After a failed close (a full disk) the file object is released
// without its destructor, which would close it a second time and crash inside the library; the
// process then ends without the library's shutdown (common/exit_guard.h), which would crash on
// the same handle. Call with mutex() held.
std::string close_in_order(H5::DataSet& dataset, std::unique_ptr<H5::H5File>& file);

void write_strings(H5::Group& parent, const std::string& name, const std::vector<std::string>& v);
void write_int64(H5::Group& parent, const std::string& name, const std::vector<int64_t>& v);
void write_uint8(H5::Group& parent, const std::string& name, const std::vector<uint8_t>& v);
void write_float(H5::Group& parent, const std::string& name, const std::vector<float>& v);
void write_attr(H5::H5Object& obj, const std::string& name, const std::string& value);
void write_attr(H5::H5Object& obj, const std::string& name, int64_t value);

// Reproducible files: datasets and groups are created without modification times (HDF5 records
// them by default), so the same inputs give the same shard, byte for byte.
H5::DSetCreatPropList untimed_dataset();
H5::Group create_group(H5::Group& parent, const std::string& name);

// Range reads of 1-D datasets; H5::Exception propagates (callers add the file and dataset).
std::vector<std::string> read_strings(const H5::DataSet& ds, hsize_t begin, hsize_t count);
std::vector<int64_t> read_int64(const H5::DataSet& ds, hsize_t begin, hsize_t count);
std::vector<uint8_t> read_uint8(const H5::DataSet& ds, hsize_t begin, hsize_t count);
std::vector<float> read_float(const H5::DataSet& ds, hsize_t begin, hsize_t count);
std::string read_string_attr(const H5::H5Object& obj, const std::string& name);
// The stored type of a string dataset or attribute; throws H5::DataTypeIException (`what` as its
// function) unless it is a fixed-length string of at most kMaxStoredStringBytes.
H5::StrType fixed_string_type(const H5::AbstractDs& object, const char* what);
int64_t read_int_attr(const H5::H5Object& obj, const std::string& name);

// The root attributes of a shard: header (schema_version = kShardSchemaVersion) and counts.
void write_root_attrs(H5::H5File& file, const ShardHeader& header, int64_t num_images, int64_t num_pairs);

// Length of a 1-D dataset (throws a DataError naming `what` when it is not 1-D).
hsize_t length_1d(const H5::DataSet& ds, const std::string& what);

}  // namespace h5
}  // namespace motif::data
