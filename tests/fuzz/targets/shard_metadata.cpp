// HDF5 shard metadata: the schema check on open, then every pair's strings, labels and offsets.
#include "common/error.h"
#include "data/shard_reader.h"
#include "tests/fuzz/fuzz_target.h"

MOTIF_FUZZ_TARGET(shard_metadata) {
  const auto path = motif::fuzz::input_file(data, size, "train-00000.h5");
  try {
    motif::data::ShardReader reader(path);
    (void)reader.read_demo_ids();
    (void)reader.read_pairs(0, reader.num_pairs());
    (void)reader.read_labels();
    if (reader.num_images() > 0) (void)reader.read_group_pairs(0);
  } catch (const motif::Error&) {
  }
  return 0;
}
