// HDF5 round trip, stream determinism, rank splitting, resume, corrupt shards. Synthetic shards
// hold images 0..N-1 whose pixels encode their global index (llm.c's 0..N habit).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>

#include "common/error.h"
#include "data/pair_stream.h"
#include "data/shard_reader.h"
#include "data/shard_writer.h"
#include "tests/support/test_support.h"

namespace motif::data {
namespace {
namespace fs = std::filesystem;
using ::testing::HasSubstr;

constexpr int kSize = 8;
constexpr int kPairsPerImage = 3;

cv::Mat image_for(int g) { return cv::Mat(kSize, kSize, CV_8UC3, cv::Scalar(g % 256, g / 256, 7)); }

// `shards` shards of `per_shard` images; global image g has split train (g % 3 != 2) or test.
std::string make_shards(int shards, int per_shard) {
  const std::string dir = test::temp_dir("shards");
  ShardHeader h;
  h.representation = "traj";
  h.image_size = kSize;
  h.negatives = kPairsPerImage - 1;
  h.created_by = "shards_test";
  for (int s = 0; s < shards; ++s) {
    ShardWriter w(fmt::format("{}/shard-{:02d}.h5", dir, s), h);
    for (int i = 0; i < per_shard; ++i) {
      const int g = s * per_shard + i;
      const std::string split = g % 3 == 2 ? "test" : "train";
      std::vector<PairInfo> pairs;
      for (int j = 0; j < kPairsPerImage; ++j) {
        PairInfo p;
        p.task = "task";
        p.motion = fmt::format("m{}_{}", g, j);
        p.category = "cat";
        p.agent = g % 2 ? "robot" : "human";
        p.demo_id = fmt::format("d{}", g);
        p.split = split;
        p.label = j == 0;
        p.similarity = j == 0 ? 1.f : 0.1f * static_cast<float>(j);
        pairs.push_back(p);
      }
      w.add_group(image_for(g), fmt::format("d{}", g), split, pairs);
    }
    w.finish();
  }
  return dir;
}

int decode(const cv::Mat& img) {
  const auto v = img.at<cv::Vec3b>(0, 0);
  return v[0] + 256 * v[1];
}

std::vector<std::string> drain(PairStream& s, int64_t limit = -1) {
  std::vector<std::string> out;
  while (limit < 0 || static_cast<int64_t>(out.size()) < limit) {
    auto p = s.next_pair();
    if (!p) break;
    EXPECT_EQ(p->info.demo_id, fmt::format("d{}", decode(p->image)));
    out.push_back(p->info.motion);
  }
  return out;
}

TEST(Shards, RoundTrip) {
  const std::string dir = make_shards(2, 4);
  ShardReader r(dir + "/shard-01.h5");
  EXPECT_EQ(r.header().schema_version, kShardSchemaVersion);
  EXPECT_EQ(r.header().representation, "traj");
  EXPECT_EQ(r.header().image_size, kSize);
  EXPECT_EQ(r.header().created_by, "shards_test");
  EXPECT_EQ(r.num_images(), 4);
  EXPECT_EQ(r.num_pairs(), 4 * kPairsPerImage);
  EXPECT_EQ(r.pair_offsets(), (std::vector<int64_t>{0, 3, 6, 9, 12}));
  EXPECT_EQ(r.image_splits()[1], "test");   // g = 5
  EXPECT_EQ(r.image_splits()[2], "train");  // g = 6
  EXPECT_EQ(r.read_demo_ids()[3], "d7");
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(cv::norm(r.read_image(i), image_for(4 + i), cv::NORM_INF), 0.0);
  }
  const auto g = r.read_group_pairs(2);
  ASSERT_EQ(g.size(), 3u);
  EXPECT_EQ(g[0].motion, "m6_0");
  EXPECT_EQ(g[0].label, 1);
  EXPECT_EQ(g[2].label, 0);
  EXPECT_FLOAT_EQ(g[2].similarity, 0.2f);
  EXPECT_EQ(g[1].agent, "human");
  EXPECT_EQ(g[1].split, "train");
  EXPECT_EQ(r.read_pair(10).motion, "m7_1");
  EXPECT_THROW(r.read_image(4), DataError);
}

TEST(Shards, StreamCoversEverythingOnceAndIsDeterministic) {
  const std::string dir = make_shards(3, 5);
  PairStreamOptions o;
  o.seed = 11;
  o.shuffle_buffer = 7;
  PairStream a(dir, o), b(dir, o);
  const auto ea = drain(a), eb = drain(b);
  EXPECT_EQ(ea, eb);
  EXPECT_EQ(ea.size(), 45u);
  EXPECT_EQ(std::set<std::string>(ea.begin(), ea.end()).size(), 45u);
  a.start_epoch(1);
  const auto e1 = drain(a);
  EXPECT_NE(e1, ea);
  EXPECT_EQ(std::set<std::string>(e1.begin(), e1.end()), std::set<std::string>(ea.begin(), ea.end()));
  o.shuffle = false;
  PairStream plain(dir, o);
  const auto ep = drain(plain);
  EXPECT_EQ(ep.front(), "m0_0");
  EXPECT_EQ(ep.back(), "m14_2");
}

TEST(Shards, RankSplitting) {
  const std::string dir = make_shards(3, 5);
  PairStreamOptions o;
  o.seed = 5;
  o.world_size = 4;
  std::multiset<std::string> all;
  for (int r = 0; r < 4; ++r) {
    o.rank = r;
    PairStream s(dir, o);
    const auto e = drain(s);
    EXPECT_EQ(e.size(), 11u) << "rank " << r;  // floor(45 / 4)
    EXPECT_EQ(s.size(), 11);
    all.insert(e.begin(), e.end());
  }
  EXPECT_EQ(all.size(), 44u);
  EXPECT_EQ(std::set<std::string>(all.begin(), all.end()).size(), 44u);  // disjoint
  o.rank = 3;
  o.even_split = false;
  PairStream last(dir, o);
  EXPECT_EQ(drain(last).size(), 11u);
  o.rank = 0;
  PairStream first(dir, o);
  EXPECT_EQ(drain(first).size(), 12u);
  o.rank = 4;
  EXPECT_THROW(PairStream(dir, o), ConfigError);
}

TEST(Shards, ResumeAtTheSavedPosition) {
  const std::string dir = make_shards(3, 5);
  PairStreamOptions o;
  o.seed = 3;
  o.shuffle_buffer = 9;
  PairStream s(dir, o);
  s.start_epoch(2);
  const auto head = drain(s, 17);
  const StreamState saved = StreamState::from_json(s.state().to_json());
  EXPECT_EQ(saved.epoch, 2);
  EXPECT_EQ(saved.position, 17);
  const auto tail = drain(s);
  PairStream resumed(dir, o);
  resumed.restore(saved);
  EXPECT_EQ(drain(resumed), tail);
  PairStream fresh(dir, o);
  fresh.start_epoch(2);
  auto whole = drain(fresh);
  EXPECT_EQ(std::vector<std::string>(whole.begin(), whole.begin() + 17), head);
  o.seed = 4;
  PairStream other(dir, o);
  EXPECT_THROW(other.restore(saved), ConfigError);
}

TEST(Shards, GroupModeAndSplitFilter) {
  const std::string dir = make_shards(2, 6);
  PairStreamOptions o;
  o.mode = StreamMode::kGroups;
  o.split = "test";
  PairStream s(dir, o);
  int n = 0;
  while (auto g = s.next_group()) {
    ++n;
    const int id = decode(g->image);
    EXPECT_EQ(id % 3, 2);
    ASSERT_EQ(g->pairs.size(), static_cast<size_t>(kPairsPerImage));
    int positives = 0;
    for (const auto& p : g->pairs) {
      EXPECT_EQ(p.demo_id, fmt::format("d{}", id));
      EXPECT_EQ(p.split, "test");
      positives += p.label;
    }
    EXPECT_EQ(positives, 1);
  }
  EXPECT_EQ(n, 4);  // g = 2, 5, 8, 11
  o.split = "val";
  try {
    PairStream none(dir, o);
    FAIL() << "expected a DataError";
  } catch (const DataError& e) {
    EXPECT_THAT(e.what(), HasSubstr("splits present: test, train"));
  }
}

TEST(Shards, TruncatedShardNamesTheFile) {
  const std::string dir = make_shards(2, 6);
  const std::string path = dir + "/shard-01.h5";
  fs::resize_file(path, fs::file_size(path) / 2);
  try {
    ShardReader r(path);
    for (int i = 0; i < r.num_images(); ++i) r.read_image(i);
    FAIL() << "expected a DataError";
  } catch (const DataError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path));
  }
  EXPECT_THROW(PairStream(dir, {}), DataError);
}

TEST(Shards, CorruptImageChunkNamesFileAndDataset) {
  const std::string dir = make_shards(1, 40);
  const std::string path = dir + "/shard-00.h5";
  // Find the compressed chunk of image 20 by its index: overwrite a span in the middle of the
  // image data region. Chunks are written in order, so the middle of the file is image data.
  ShardReader probe(path);
  (void)probe;
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    const auto size = static_cast<std::streamoff>(fs::file_size(path));
    // Overwrite every byte from 30% to 50% of the file with a pattern.
    f.seekp(size * 3 / 10);
    const std::string junk(static_cast<size_t>(size / 5), '\x5a');
    f.write(junk.data(), static_cast<std::streamsize>(junk.size()));
  }
  bool threw = false;
  try {
    ShardReader r(path);
    for (int i = 0; i < r.num_images(); ++i) r.read_image(i);
    for (int64_t j = 0; j < r.num_pairs(); ++j) r.read_pair(j);
  } catch (const DataError& e) {
    threw = true;
    EXPECT_THAT(e.what(), HasSubstr(path));
    EXPECT_THAT(e.what(), HasSubstr("dataset /"));
  }
  EXPECT_TRUE(threw);
}

// A label other than 0/1 (a hand-edited or foreign shard) would train as 1: refused on read.
TEST(Shards, LabelOtherThanZeroOrOneIsAnError) {
  const std::string dir = make_shards(1, 2);
  const std::string path = dir + "/shard-00.h5";
  {
    H5::H5File f(path, H5F_ACC_RDWR);
    H5::DataSet labels = f.openDataSet("/pairs/label");
    std::vector<uint8_t> values(static_cast<size_t>(2 * kPairsPerImage), 0);
    values[3] = 2;
    labels.write(values.data(), H5::PredType::NATIVE_UINT8);
  }
  ShardReader r(path);
  EXPECT_EQ(r.read_pair(2).label, 0);
  try {
    r.read_pair(3);
    ADD_FAILURE() << "label 2 accepted";
  } catch (const DataError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path));
    EXPECT_THAT(e.what(), HasSubstr("pair 3: label 2, expected 0 or 1"));
  }
  EXPECT_THROW(r.read_labels(), DataError);
}

TEST(Shards, MissingDatasetIsNamed) {
  const std::string dir = test::temp_dir("shards");
  const std::string path = dir + "/broken.h5";
  {
    H5::H5File f(path, H5F_ACC_TRUNC);
    h5::write_attr(f, "schema_version", int64_t{kShardSchemaVersion});
    for (const char* a : {"representation", "text_similarity", "created_by"}) h5::write_attr(f, a, std::string("x"));
    for (const char* a : {"image_size", "negatives", "num_images", "num_pairs"}) h5::write_attr(f, a, int64_t{1});
  }
  try {
    ShardReader r(path);
    FAIL() << "expected a DataError";
  } catch (const DataError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path + ": dataset /images"));
  }
  {
    H5::H5File f(path, H5F_ACC_TRUNC);
    h5::write_attr(f, "schema_version", int64_t{99});
  }
  try {
    ShardReader r(path);
    FAIL() << "expected a DataError";
  } catch (const DataError& e) {
    EXPECT_THAT(e.what(), HasSubstr("schema_version 99"));
  }
}

// Variable-length strings live in HDF5's global heap, which HDF5 1.10 decodes without bounds
// checks (a damaged heap overflowed a buffer under the fuzzer): the reader refuses them by type,
// before reading a byte of them, in datasets and in attributes alike.
void replace_with_variable_length_strings(const std::string& path, const std::string& group,
                                          const std::string& name, hsize_t n) {
  H5::H5File f(path, H5F_ACC_RDWR);
  H5::StrType vlen(H5::PredType::C_S1, H5T_VARIABLE);
  if (name.empty()) {  // the root attribute "representation"
    f.removeAttr("representation");
    H5::Attribute a = f.createAttribute("representation", vlen, H5::DataSpace(H5S_SCALAR));
    const char* value = "traj";
    a.write(vlen, &value);
    return;
  }
  H5::Group g = f.openGroup(group);
  g.unlink(name);
  H5::DataSet ds = g.createDataSet(name, vlen, H5::DataSpace(1, &n));
  std::vector<const char*> values(n, "x");
  ds.write(values.data(), vlen);
}

TEST(Shards, VariableLengthStringsAreRefusedBeforeAnyIsRead) {
  const std::string dir = make_shards(1, 2);
  const std::string shard = dir + "/shard-00.h5";
  {
    H5::H5File f(shard, H5F_ACC_RDONLY);
    EXPECT_FALSE(f.openDataSet("/pairs/motion").getStrType().isVariableStr());
    EXPECT_FALSE(f.openAttribute("representation").getStrType().isVariableStr());
  }
  struct Case {
    std::string group, name, named;
  };
  for (const Case& c : {Case{"/pairs", "motion", "dataset /pairs/motion"},
                        Case{"/image_meta", "demo_id", "dataset /image_meta/demo_id"},
                        Case{"/", "", "root attribute 'representation'"}}) {
    SCOPED_TRACE(c.named);
    const std::string copy = test::temp_dir("vlen") + "/shard-00.h5";
    fs::copy_file(shard, copy);
    replace_with_variable_length_strings(copy, c.group, c.name, c.group == "/pairs" ? 2 * kPairsPerImage : 2);
    try {
      ShardReader r(copy);
      FAIL() << "expected a DataError";
    } catch (const DataError& e) {
      EXPECT_THAT(e.what(), HasSubstr(copy));
      EXPECT_THAT(e.what(), HasSubstr(c.named));
      EXPECT_THAT(e.what(), HasSubstr("variable-length strings"));
      EXPECT_THAT(e.what(), HasSubstr("rebuild the shards"));
    }
  }
}

TEST(Shards, StringsRoundTripAtTheirFullLengthAndRefuseNulBytes) {
  const std::string dir = test::temp_dir("strings");
  ShardHeader h;
  h.representation = "traj";
  h.image_size = kSize;
  h.negatives = 1;
  h.created_by = "";  // an empty attribute is one NUL-padded byte
  PairInfo a;
  a.motion = std::string(kMaxStoredStringBytes, 'm');
  a.task = "brush the hair — ünïcode";
  a.split = "train";
  a.label = 1;
  PairInfo b = a;
  b.motion = "";
  b.label = 0;
  {
    ShardWriter w(dir + "/s.h5", h);
    w.add_group(image_for(1), "d1", "train", {a, b});
    w.finish();
  }
  ShardReader r(dir + "/s.h5");
  EXPECT_EQ(r.header().created_by, "");
  const auto pairs = r.read_pairs(0, 2);
  EXPECT_EQ(pairs[0].motion, a.motion);
  EXPECT_EQ(pairs[0].task, a.task);
  EXPECT_EQ(pairs[1].motion, "");
  PairInfo nul = a;
  nul.motion = std::string("move up\0down", 12);
  ShardWriter w(dir + "/nul.h5", h);
  try {
    w.add_group(image_for(2), "d2", "train", {nul});
    w.finish();
    FAIL() << "expected a DataError";
  } catch (const DataError& e) {
    EXPECT_THAT(e.what(), HasSubstr("NUL byte"));
  }
}

}  // namespace
}  // namespace motif::data
