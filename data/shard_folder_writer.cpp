#include "data/shard_folder_writer.h"

#include <filesystem>

#include "common/fault_points.h"
#include "common/log.h"

namespace motif::data {

ShardFolderWriter::ShardFolderWriter(std::string folder, ShardHeader header, int demos_per_shard, size_t total)
    : folder_(std::move(folder)), header_(std::move(header)), demos_per_shard_(demos_per_shard), total_(total) {}

void ShardFolderWriter::close() {
  if (!writer_) return;
  shards_.push_back({{"file", name_}, {"split", split_}, {"images", writer_->num_images()},
                     {"pairs", writer_->num_pairs()}});
  pairs_ += writer_->num_pairs();
  writer_->finish();
  writer_.reset();
}

void ShardFolderWriter::add_group(const cv::Mat& image, const std::string& demo_id, const std::string& split,
                                  const std::vector<PairInfo>& pairs) {
  fault_point("before a demo is added to a shard");
  if (writer_ && (split_ != split || writer_->num_images() >= demos_per_shard_)) close();
  if (!writer_) {
    split_ = split;
    name_ = fmt::format("{}-{:05d}.h5", split, next_index_[split]++);
    writer_ = std::make_unique<ShardWriter>((std::filesystem::path(folder_) / name_).string(), header_);
  }
  writer_->add_group(image, demo_id, split, pairs);
  ++groups_;
  ++done_;
  const auto now = std::chrono::steady_clock::now();
  if (now - last_report_ > std::chrono::seconds(2)) {
    const double sec = std::chrono::duration<double>(now - start_).count();
    const double rate = static_cast<double>(done_) / sec;
    log_info("build-shards: {}/{} demos ({:.1f} demos/s, ETA {:.0f} s)", done_, total_, rate,
             static_cast<double>(total_ - std::min(done_, total_)) / std::max(rate, 1e-9));
    last_report_ = now;
  }
}

void ShardFolderWriter::skip(const std::string& demo_id, const std::string& reason) {
  log_warn("demo {}: skipped: {}", demo_id, reason);
  skipped_.push_back({{"id", demo_id}, {"reason", reason}});
  ++done_;
}

void ShardFolderWriter::finish() { close(); }

}  // namespace motif::data
