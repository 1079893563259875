#include "data/shard_features.h"

#include <unistd.h>

#include "common/atomic_file.h"
#include "common/error.h"

namespace motif::data {
using Lock = std::lock_guard<std::recursive_mutex>;

namespace {

// Names of the root's links, in HDF5's order.
std::vector<std::string> root_links(const H5::H5File& f) {
  std::vector<std::string> names;
  const hsize_t n = f.getNumObjs();
  for (hsize_t i = 0; i < n; ++i) names.push_back(f.getObjnameByIdx(i));
  return names;
}

}  // namespace

ShardFeatureWriter::ShardFeatureWriter(std::string path, const ShardHeader& header, int64_t num_images,
                                       int64_t num_pairs, ShardFeatureInfo info)
    : path_(std::move(path)), tmp_(fmt::format("{}.features.tmp.{}", path_, ::getpid())),
      info_(std::move(info)), num_images_(num_images), written_(static_cast<size_t>(num_images), false) {
  MOTIF_CHECK(info_.dtype == "bf16" || info_.dtype == "f32", "ShardFeatureWriter: dtype '{}' (bf16|f32)",
              info_.dtype);
  MOTIF_CHECK(info_.tokens > 0 && info_.dim > 0, "ShardFeatureWriter: empty feature shape");
  Lock lock(h5::mutex());
  h5::quiet();
  std::string step = "opening the shard";
  try {
    H5::H5File src(path_, H5F_ACC_RDONLY);
    step = "creating the copy";
    // Built in memory (the core driver, no backing store) and written out by finish(): HDF5 1.10
    // crashes inside H5Ocopy and H5Fclose when a write fails, so it must never meet a full disk.
    H5::FileAccPropList in_memory;
    in_memory.setCore(size_t{1} << 24, /*backing=*/false);
    file_ = std::make_unique<H5::H5File>(tmp_, H5F_ACC_TRUNC, H5::FileCreatPropList::DEFAULT, in_memory);
    for (const auto& name : root_links(src)) {
      if (name == "features") continue;
      step = "copying /" + name;
      if (H5Ocopy(src.getId(), name.c_str(), file_->getId(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT) < 0) {
        throw H5::Exception("H5Ocopy", "copy failed");
      }
    }
    src.close();
    step = "writing the root attributes";
    h5::write_root_attrs(*file_, header, num_images, num_pairs);
    step = "creating " + std::string(kVisionFeaturesDataset);
    H5::Group group = h5::create_group(*file_, "features");
    h5::write_attr(group, "status", std::string("cached"));
    const hsize_t dims[3] = {static_cast<hsize_t>(num_images), static_cast<hsize_t>(info_.tokens),
                             static_cast<hsize_t>(info_.dim)};
    const hsize_t chunk[3] = {1, dims[1], dims[2]};
    H5::DSetCreatPropList p = h5::untimed_dataset();
    p.setChunk(3, chunk);
    p.setFletcher32();  // a corrupt chunk is a read error, not silently wrong features
    const auto& type = info_.dtype == "bf16" ? H5::PredType::STD_U16LE : H5::PredType::IEEE_F32LE;
    // Unlimited first axis: a shard of zero images still takes a [1, T, Dv] chunk.
    const hsize_t maxdims[3] = {H5S_UNLIMITED, dims[1], dims[2]};
    features_ = group.createDataSet("vision_features", type, H5::DataSpace(3, dims, maxdims), p);
    h5::write_attr(features_, "dtype", info_.dtype);
    h5::write_attr(features_, "tokens", info_.tokens);
    h5::write_attr(features_, "dim", info_.dim);
    h5::write_attr(features_, "vision_hash", info_.vision_hash);
    h5::write_attr(features_, "source", info_.source);
    h5::write_attr(features_, "created_by", header.created_by);
  } catch (const H5::Exception& e) {
    (void)h5::close_in_order(features_, file_);
    throw DataError(fmt::format("{}: adding cached features: {} failed: {}", path_, step, e.getDetailMsg()));
  }
}

ShardFeatureWriter::~ShardFeatureWriter() {
  if (!file_) return;
  Lock lock(h5::mutex());
  (void)h5::close_in_order(features_, file_);  // an unfinished copy (in memory): nothing on disk to remove
}

void ShardFeatureWriter::write(int64_t first, int64_t count, const void* data) {
  MOTIF_CHECK(file_ != nullptr, "ShardFeatureWriter: write after finish");
  if (first < 0 || count < 0 || first + count > num_images_) {
    throw DataError(fmt::format("{}: {}: image range [{}, {}) outside [0, {})", path_, kVisionFeaturesDataset,
                                first, first + count, num_images_));
  }
  if (count == 0) return;
  Lock lock(h5::mutex());
  try {
    H5::DataSpace file_space = features_.getSpace();
    const hsize_t start[3] = {static_cast<hsize_t>(first), 0, 0};
    const hsize_t n[3] = {static_cast<hsize_t>(count), static_cast<hsize_t>(info_.tokens),
                          static_cast<hsize_t>(info_.dim)};
    file_space.selectHyperslab(H5S_SELECT_SET, n, start);
    H5::DataSpace mem(3, n);
    features_.write(data, info_.dtype == "bf16" ? H5::PredType::NATIVE_UINT16 : H5::PredType::NATIVE_FLOAT,
                    mem, file_space);
  } catch (const H5::Exception& e) {
    throw DataError(fmt::format("{}: {}: writing images [{}, {}) failed: {}", tmp_, kVisionFeaturesDataset,
                                first, first + count, e.getDetailMsg()));
  }
  for (int64_t i = first; i < first + count; ++i) written_[static_cast<size_t>(i)] = true;
}

void ShardFeatureWriter::finish() {
  MOTIF_CHECK(file_ != nullptr, "ShardFeatureWriter: finish called twice");
  for (int64_t i = 0; i < num_images_; ++i) {
    if (!written_[static_cast<size_t>(i)]) {
      throw DataError(fmt::format("{}: {}: image {} of {} was never written", path_, kVisionFeaturesDataset,
                                  i, num_images_));
    }
  }
  std::string image;  // the finished file's bytes
  {
    Lock lock(h5::mutex());
    try {
      features_.close();
      file_->flush(H5F_SCOPE_GLOBAL);
      const ssize_t size = H5Fget_file_image(file_->getId(), nullptr, 0);
      if (size < 0) throw H5::Exception("H5Fget_file_image", "no file image");
      image.resize(static_cast<size_t>(size));
      if (H5Fget_file_image(file_->getId(), image.data(), image.size()) != size) {
        throw H5::Exception("H5Fget_file_image", "short file image");
      }
    } catch (const H5::Exception& e) {
      (void)h5::close_in_order(features_, file_);
      throw DataError(fmt::format("{}: finishing the copy failed: {}", tmp_, e.getDetailMsg()));
    }
    const auto error = h5::close_in_order(features_, file_);
    if (!error.empty()) throw DataError(fmt::format("{}: closing the copy failed: {}", tmp_, error));
  }
  write_text_atomically(path_, image);  // checked writes to "<path>.tmp.<pid>", then the rename
}

}  // namespace motif::data
