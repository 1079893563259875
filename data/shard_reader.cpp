#include "data/shard_reader.h"

#include <filesystem>

#include "common/error.h"

namespace motif::data {
namespace fs = std::filesystem;
using Lock = std::lock_guard<std::recursive_mutex>;

void ShardReader::fail(const std::string& dataset, const std::string& what) const {
  throw DataError(fmt::format("{}: dataset {}: {}", path_, dataset, what));
}

H5::DataSet ShardReader::open_ds(const std::string& name) const {
  try {
    return file_->openDataSet(name);
  } catch (const H5::Exception& e) {
    fail(name, fmt::format("missing or unreadable ({}); is this a motif shard?", e.getDetailMsg()));
  }
}

ShardReader::ShardReader(const std::string& path) : path_(path) {
  Lock lock(h5::mutex());
  h5::quiet();
  if (!fs::exists(path)) throw DataError(fmt::format("{}: shard file missing", path));
  try {
    file_ = std::make_unique<H5::H5File>(path, H5F_ACC_RDONLY);
  } catch (const H5::Exception& e) {
    throw DataError(fmt::format("{}: not a readable HDF5 file (truncated or corrupt?): {}", path,
                                e.getDetailMsg()));
  }
  std::string attr;
  try {
    attr = "schema_version";
    header_.schema_version = static_cast<int>(h5::read_int_attr(*file_, attr));
    if (header_.schema_version > kShardSchemaVersion) {
      throw DataError(fmt::format("{}: schema_version {} is newer than this build reads ({} to {}); "
                                  "update motif (or rebuild the shards with this version of "
                                  "`motif build-shards`)", path, header_.schema_version,
                                  kOldestReadableShardSchemaVersion, kShardSchemaVersion));
    }
    if (header_.schema_version < kOldestReadableShardSchemaVersion) {
      throw DataError(fmt::format("{}: schema_version {} but this build reads {} to {}; rebuild the "
                                  "shards with this version of `motif build-shards`", path,
                                  header_.schema_version, kOldestReadableShardSchemaVersion,
                                  kShardSchemaVersion));
    }
    attr = "representation";
    header_.representation = h5::read_string_attr(*file_, attr);
    attr = "image_size";
    header_.image_size = static_cast<int>(h5::read_int_attr(*file_, attr));
    attr = "negatives";
    header_.negatives = static_cast<int>(h5::read_int_attr(*file_, attr));
    attr = "text_similarity";
    header_.text_similarity = h5::read_string_attr(*file_, attr);
    attr = "created_by";
    header_.created_by = h5::read_string_attr(*file_, attr);
    attr = "num_images";
    num_images_ = h5::read_int_attr(*file_, attr);
    attr = "num_pairs";
    num_pairs_ = h5::read_int_attr(*file_, attr);
  } catch (const H5::Exception& e) {
    throw DataError(fmt::format("{}: root attribute '{}': missing or unreadable ({})", path, attr,
                                e.getDetailMsg()));
  }
  images_ = open_ds("/images");
  {
    H5::DataSpace s = images_.getSpace();
    hsize_t d[4] = {0, 0, 0, 0};
    const auto sz = static_cast<hsize_t>(header_.image_size);
    if (s.getSimpleExtentNdims() != 4) fail("/images", "expected 4 dimensions [N, S, S, 3]");
    s.getSimpleExtentDims(d);
    if (d[0] != static_cast<hsize_t>(num_images_) || d[1] != sz || d[2] != sz || d[3] != 3) {
      fail("/images", fmt::format("expected [{}, {}, {}, 3], got [{}, {}, {}, {}]", num_images_, sz,
                                  sz, d[0], d[1], d[2], d[3]));
    }
  }
  auto check_len = [&](const H5::DataSet& ds, const std::string& name, int64_t expected) {
    const hsize_t n = h5::length_1d(ds, path_ + ": dataset " + name);
    if (n != static_cast<hsize_t>(expected)) {
      fail(name, fmt::format("expected {} elements, got {}", expected, n));
    }
  };
  // String datasets: fixed-length only, checked before any is read.
  auto check_strings = [&](const H5::DataSet& ds, const std::string& name) {
    try {
      (void)h5::fixed_string_type(ds, "open");
    } catch (const H5::Exception& e) {
      fail(name, e.getDetailMsg());
    }
  };
  H5::DataSet split_ds = open_ds("/image_meta/split");
  check_strings(split_ds, "/image_meta/split");
  check_strings(open_ds("/image_meta/demo_id"), "/image_meta/demo_id");
  H5::DataSet off_ds = open_ds("/image_meta/pair_offsets");
  check_len(split_ds, "/image_meta/split", num_images_);
  check_len(off_ds, "/image_meta/pair_offsets", num_images_ + 1);
  image_index_ = open_ds("/pairs/image_index");
  label_ = open_ds("/pairs/label");
  similarity_ = open_ds("/pairs/similarity");
  check_len(image_index_, "/pairs/image_index", num_pairs_);
  check_len(label_, "/pairs/label", num_pairs_);
  check_len(similarity_, "/pairs/similarity", num_pairs_);
  for (int c = 0; c < 6; ++c) {
    const std::string name = std::string("/pairs/") + kPairStringFields[c];
    strings_[c] = open_ds(name);
    check_len(strings_[c], name, num_pairs_);
    check_strings(strings_[c], name);
  }
  try {
    image_splits_ = h5::read_strings(split_ds, 0, static_cast<hsize_t>(num_images_));
  } catch (const H5::Exception& e) {
    fail("/image_meta/split", e.getDetailMsg());
  }
  try {
    offsets_ = h5::read_int64(off_ds, 0, static_cast<hsize_t>(num_images_ + 1));
  } catch (const H5::Exception& e) {
    fail("/image_meta/pair_offsets", e.getDetailMsg());
  }
  for (size_t i = 0; i + 1 < offsets_.size(); ++i) {
    if (offsets_[i] > offsets_[i + 1] || offsets_[0] != 0 || offsets_.back() != num_pairs_) {
      fail("/image_meta/pair_offsets", fmt::format("not increasing from 0 to {} at index {}",
                                                   num_pairs_, i));
    }
  }
  open_features();
}

void ShardReader::open_features() {
  const std::string name = kVisionFeaturesDataset;
  bool exists = false;
  try {
    exists = file_->nameExists("features") && file_->openGroup("features").nameExists("vision_features");
  } catch (const H5::Exception& e) {
    fail(name, fmt::format("cannot look up ({})", e.getDetailMsg()));
  }
  if (!exists) return;
  features_ = open_ds(name);
  std::string attr;
  try {
    attr = "dtype";
    feature_info_.dtype = h5::read_string_attr(features_, attr);
    attr = "tokens";
    feature_info_.tokens = h5::read_int_attr(features_, attr);
    attr = "dim";
    feature_info_.dim = h5::read_int_attr(features_, attr);
    attr = "vision_hash";
    feature_info_.vision_hash = h5::read_string_attr(features_, attr);
    attr = "source";
    feature_info_.source = h5::read_string_attr(features_, attr);
  } catch (const H5::Exception& e) {
    fail(name, fmt::format("attribute '{}': missing or unreadable ({})", attr, e.getDetailMsg()));
  }
  if (feature_info_.dtype != "bf16" && feature_info_.dtype != "f32") {
    fail(name, fmt::format("attribute dtype is '{}', expected bf16 or f32", feature_info_.dtype));
  }
  try {
    const H5T_class_t cls = features_.getTypeClass();
    const size_t size = features_.getDataType().getSize();
    const bool ok = feature_info_.dtype == "bf16" ? (cls == H5T_INTEGER && size == 2)
                                                  : (cls == H5T_FLOAT && size == 4);
    if (!ok) {
      fail(name, fmt::format("stored type (class {}, {} bytes) does not match dtype {}",
                             static_cast<int>(cls), size, feature_info_.dtype));
    }
    H5::DataSpace s = features_.getSpace();
    if (s.getSimpleExtentNdims() != 3) {
      fail(name, fmt::format("expected 3 dimensions [N, T, Dv], got {}", s.getSimpleExtentNdims()));
    }
    hsize_t d[3] = {0, 0, 0};
    s.getSimpleExtentDims(d);
    if (d[0] != static_cast<hsize_t>(num_images_) || d[1] != static_cast<hsize_t>(feature_info_.tokens) ||
        d[2] != static_cast<hsize_t>(feature_info_.dim)) {
      fail(name, fmt::format("expected [{}, {}, {}] (num_images, tokens, dim), got [{}, {}, {}] "
                             "(truncated? re-run motif cache-features)", num_images_,
                             feature_info_.tokens, feature_info_.dim, d[0], d[1], d[2]));
    }
  } catch (const H5::Exception& e) {
    fail(name, fmt::format("unreadable ({})", e.getDetailMsg()));
  }
  feature_info_.present = true;
}

ImageFeatures ShardReader::read_features(int64_t i) const {
  const std::string name = kVisionFeaturesDataset;
  if (!feature_info_.present) fail(name, "no cached features in this shard");
  if (i < 0 || i >= num_images_) {
    fail(name, fmt::format("image index {} out of range [0, {})", i, num_images_));
  }
  ImageFeatures out;
  out.dtype = feature_info_.dtype;
  out.tokens = feature_info_.tokens;
  out.dim = feature_info_.dim;
  out.vision_hash = feature_info_.vision_hash;
  out.bytes.resize(static_cast<size_t>(feature_info_.bytes_per_image()));
  Lock lock(h5::mutex());
  try {
    H5::DataSpace file = features_.getSpace();
    const hsize_t start[3] = {static_cast<hsize_t>(i), 0, 0};
    const hsize_t count[3] = {1, static_cast<hsize_t>(out.tokens), static_cast<hsize_t>(out.dim)};
    file.selectHyperslab(H5S_SELECT_SET, count, start);
    H5::DataSpace mem(3, count);
    features_.read(out.bytes.data(),
                   out.dtype == "bf16" ? H5::PredType::NATIVE_UINT16 : H5::PredType::NATIVE_FLOAT, mem, file);
  } catch (const H5::Exception& e) {
    fail(name, fmt::format("reading image {} failed (corrupt chunk or checksum mismatch?): {}", i,
                           e.getDetailMsg()));
  }
  return out;
}

ShardReader::~ShardReader() {
  Lock lock(h5::mutex());
  images_ = H5::DataSet();
  features_ = H5::DataSet();
  image_index_ = H5::DataSet();
  label_ = H5::DataSet();
  similarity_ = H5::DataSet();
  for (auto& s : strings_) s = H5::DataSet();
  file_.reset();
}

std::vector<std::string> ShardReader::read_demo_ids() const {
  Lock lock(h5::mutex());
  try {
    return h5::read_strings(file_->openDataSet("/image_meta/demo_id"), 0,
                            static_cast<hsize_t>(num_images_));
  } catch (const H5::Exception& e) {
    fail("/image_meta/demo_id", e.getDetailMsg());
  }
}

cv::Mat ShardReader::read_image(int64_t i) const {
  if (i < 0 || i >= num_images_) {
    fail("/images", fmt::format("image index {} out of range [0, {})", i, num_images_));
  }
  const int s = header_.image_size;
  cv::Mat img(s, s, CV_8UC3);
  Lock lock(h5::mutex());
  try {
    H5::DataSpace file = images_.getSpace();
    const hsize_t start[4] = {static_cast<hsize_t>(i), 0, 0, 0};
    const hsize_t count[4] = {1, static_cast<hsize_t>(s), static_cast<hsize_t>(s), 3};
    file.selectHyperslab(H5S_SELECT_SET, count, start);
    H5::DataSpace mem(4, count);
    images_.read(img.data, H5::PredType::NATIVE_UINT8, mem, file);
  } catch (const H5::Exception& e) {
    fail("/images", fmt::format("reading image {} failed (corrupt chunk?): {}", i, e.getDetailMsg()));
  }
  return img;
}

std::vector<PairInfo> ShardReader::read_pairs(int64_t begin, int64_t count) const {
  if (begin < 0 || count < 0 || begin + count > num_pairs_) {
    fail("/pairs", fmt::format("pair range [{}, {}) out of range [0, {})", begin, begin + count,
                               num_pairs_));
  }
  const auto b = static_cast<hsize_t>(begin), c = static_cast<hsize_t>(count);
  std::vector<PairInfo> out(static_cast<size_t>(count));
  Lock lock(h5::mutex());
  std::string current = "/pairs/label";
  try {
    const auto labels = h5::read_uint8(label_, b, c);
    current = "/pairs/similarity";
    const auto sims = h5::read_float(similarity_, b, c);
    for (size_t k = 0; k < out.size(); ++k) {
      if (labels[k] > 1) {
        fail("/pairs/label", fmt::format("pair {}: label {}, expected 0 or 1", begin + static_cast<int64_t>(k),
                                         static_cast<int>(labels[k])));
      }
      out[k].label = labels[k];
      out[k].similarity = sims[k];
    }
    for (int f = 0; f < 6; ++f) {
      current = std::string("/pairs/") + kPairStringFields[f];
      const auto col = h5::read_strings(strings_[f], b, c);
      for (size_t k = 0; k < out.size(); ++k) {
        std::string* fields[6] = {&out[k].task, &out[k].motion, &out[k].category,
                                  &out[k].agent, &out[k].demo_id, &out[k].split};
        *fields[f] = col[k];
      }
    }
  } catch (const H5::Exception& e) {
    fail(current, fmt::format("reading pairs [{}, {}) failed (corrupt chunk?): {}", begin,
                              begin + count, e.getDetailMsg()));
  }
  return out;
}

PairInfo ShardReader::read_pair(int64_t j) const { return read_pairs(j, 1).at(0); }

std::vector<PairInfo> ShardReader::read_group_pairs(int64_t image) const {
  if (image < 0 || image >= num_images_) {
    fail("/image_meta/pair_offsets", fmt::format("image index {} out of range [0, {})", image, num_images_));
  }
  const auto i = static_cast<size_t>(image);
  return read_pairs(offsets_[i], offsets_[i + 1] - offsets_[i]);
}

std::vector<std::string> ShardReader::read_pair_strings(const std::string& field) const {
  for (int f = 0; f < 6; ++f) {
    if (field != kPairStringFields[f]) continue;
    Lock lock(h5::mutex());
    try {
      return h5::read_strings(strings_[f], 0, static_cast<hsize_t>(num_pairs_));
    } catch (const H5::Exception& e) {
      fail("/pairs/" + field, e.getDetailMsg());
    }
  }
  throw Error(fmt::format("read_pair_strings: unknown field '{}'", field));
}

std::vector<uint8_t> ShardReader::read_labels() const {
  Lock lock(h5::mutex());
  std::vector<uint8_t> labels;
  try {
    labels = h5::read_uint8(label_, 0, static_cast<hsize_t>(num_pairs_));
  } catch (const H5::Exception& e) {
    fail("/pairs/label", e.getDetailMsg());
  }
  for (size_t k = 0; k < labels.size(); ++k) {
    if (labels[k] > 1) fail("/pairs/label", fmt::format("pair {}: label {}, expected 0 or 1", k, static_cast<int>(labels[k])));
  }
  return labels;
}

}  // namespace motif::data
