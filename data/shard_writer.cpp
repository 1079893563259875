#include "data/shard_writer.h"

#include <unistd.h>

#include <filesystem>

#include "common/error.h"

namespace motif::data {
namespace fs = std::filesystem;

ShardWriter::ShardWriter(std::string path, ShardHeader header)
    : path_(std::move(path)), tmp_(fmt::format("{}.tmp.{}", path_, ::getpid())),
      header_(std::move(header)) {
  MOTIF_CHECK(header_.image_size > 0, "ShardWriter: image_size must be positive");
  std::lock_guard<std::recursive_mutex> lock(h5::mutex());
  h5::quiet();
  try {
    file_ = std::make_unique<H5::H5File>(tmp_, H5F_ACC_TRUNC);
    const hsize_t s = static_cast<hsize_t>(header_.image_size);
    const hsize_t dims[4] = {0, s, s, 3}, maxdims[4] = {H5S_UNLIMITED, s, s, 3};
    const hsize_t chunk[4] = {1, s, s, 3};
    H5::DSetCreatPropList p = h5::untimed_dataset();
    p.setChunk(4, chunk);
    p.setDeflate(4);
    images_ = file_->createDataSet("images", H5::PredType::STD_U8LE, H5::DataSpace(4, dims, maxdims), p);
  } catch (const H5::Exception& e) {
    throw DataError(fmt::format("{}: cannot create shard: {}", tmp_, e.getDetailMsg()));
  }
}

ShardWriter::~ShardWriter() {
  if (file_) {
    std::lock_guard<std::recursive_mutex> lock(h5::mutex());
    (void)h5::close_in_order(images_, file_);  // an unfinished shard: its error was reported already
    std::error_code ignored;
    fs::remove(tmp_, ignored);
  }
}

void ShardWriter::add_group(const cv::Mat& image, const std::string& demo_id,
                            const std::string& split, const std::vector<PairInfo>& pairs) {
  MOTIF_CHECK(file_ != nullptr, "ShardWriter: add_group after finish");
  if (image.type() != CV_8UC3 || image.cols != header_.image_size || image.rows != header_.image_size) {
    throw DataError(fmt::format("{}: demo {}: expected a {}x{} RGB uint8 image, got {}x{} type {}",
                                path_, demo_id, header_.image_size, header_.image_size, image.cols,
                                image.rows, image.type()));
  }
  MOTIF_CHECK(!pairs.empty(), "ShardWriter: demo {} has no pairs", demo_id);
  const cv::Mat img = image.isContinuous() ? image : image.clone();
  std::lock_guard<std::recursive_mutex> lock(h5::mutex());
  try {
    const hsize_t s = static_cast<hsize_t>(header_.image_size);
    const hsize_t n = static_cast<hsize_t>(num_images_);
    const hsize_t new_dims[4] = {n + 1, s, s, 3};
    images_.extend(new_dims);
    H5::DataSpace file_space = images_.getSpace();
    const hsize_t start[4] = {n, 0, 0, 0}, count[4] = {1, s, s, 3};
    file_space.selectHyperslab(H5S_SELECT_SET, count, start);
    H5::DataSpace mem(4, count);
    images_.write(img.data, H5::PredType::NATIVE_UINT8, mem, file_space);
  } catch (const H5::Exception& e) {
    throw DataError(fmt::format("{}: /images: write failed (disk full?): {}", tmp_, e.getDetailMsg()));
  }
  for (const auto& p : pairs) {
    pairs_.push_back(p);
    pair_image_.push_back(num_images_);
  }
  offsets_.push_back(static_cast<int64_t>(pairs_.size()));
  demo_ids_.push_back(demo_id);
  splits_.push_back(split);
  ++num_images_;
}

void ShardWriter::finish() {
  MOTIF_CHECK(file_ != nullptr, "ShardWriter: finish called twice");
  std::lock_guard<std::recursive_mutex> lock(h5::mutex());
  try {
    H5::H5File& f = *file_;
    h5::write_root_attrs(f, header_, num_images_, num_pairs());
    H5::Group meta = h5::create_group(f, "image_meta");
    h5::write_strings(meta, "demo_id", demo_ids_);
    h5::write_strings(meta, "split", splits_);
    h5::write_int64(meta, "pair_offsets", offsets_);
    H5::Group pg = h5::create_group(f, "pairs");
    h5::write_int64(pg, "image_index", pair_image_);
    std::vector<uint8_t> labels;
    std::vector<float> sims;
    std::vector<std::vector<std::string>> cols(6);
    for (const auto& p : pairs_) {
      labels.push_back(static_cast<uint8_t>(p.label));
      sims.push_back(p.similarity);
      const std::string* fields[6] = {&p.task, &p.motion, &p.category, &p.agent, &p.demo_id, &p.split};
      for (int c = 0; c < 6; ++c) cols[static_cast<size_t>(c)].push_back(*fields[c]);
    }
    h5::write_uint8(pg, "label", labels);
    h5::write_float(pg, "similarity", sims);
    for (int c = 0; c < 6; ++c) h5::write_strings(pg, kPairStringFields[c], cols[static_cast<size_t>(c)]);
    H5::Group feats = h5::create_group(f, "features");
    h5::write_attr(feats, "status", std::string("empty"));
  } catch (const H5::Exception& e) {
    throw DataError(fmt::format("{}: writing shard metadata failed (disk full?): {}", tmp_, e.getDetailMsg()));
  }
  const auto error = h5::close_in_order(images_, file_);
  if (!error.empty()) {
    std::error_code ignored;
    fs::remove(tmp_, ignored);
    throw DataError(fmt::format("{}: closing the shard failed (disk full?): {}", tmp_, error));
  }
  fs::rename(tmp_, path_);
}

}  // namespace motif::data
