#include "weights/safetensors.h"

#include <gmock/gmock.h>
#include <torch/torch.h>

#include <fstream>

#include "common/error.h"
#include "tests/support/test_support.h"

namespace motif::weights {
namespace {
using ::testing::HasSubstr;

void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out << bytes;
}

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const WeightError& e) {
    return e.what();
  }
  return "<no WeightError thrown>";
}

TEST(Safetensors, ReadsFixtureTensorsAndMetadata) {
  auto f = SafetensorsFile::open(test::fixture("hf-tiny/inputs.safetensors"));
  ASSERT_TRUE(f->contains("input_ids"));
  EXPECT_EQ(f->info("input_ids").dtype, "I64");
  auto ids = f->tensor("input_ids");
  EXPECT_EQ(ids.sizes(), (std::vector<int64_t>{2, 95}));
  EXPECT_EQ(ids[0][0].item<int64_t>(), 1);  // BOS
  EXPECT_EQ(f->metadata().at("transformers_version"), "4.40.0");
}

TEST(Safetensors, RoundTripIsByteStableAndSorted) {
  const auto dir = test::temp_dir("st");
  auto src = SafetensorsFile::open(test::fixture("hf-tiny/lora_adapter.safetensors"));
  std::vector<std::pair<std::string, at::Tensor>> tensors;
  for (const auto& [name, info] : src->tensors()) tensors.emplace_back(name, src->tensor(name));
  write_safetensors(dir + "/a.safetensors", tensors, {{"k", "v"}});
  auto a = SafetensorsFile::open(dir + "/a.safetensors");
  for (const auto& [name, t] : tensors) EXPECT_TRUE(torch::equal(a->tensor(name), t)) << name;
  EXPECT_EQ(a->metadata().at("format"), "pt");
  std::reverse(tensors.begin(), tensors.end());
  write_safetensors(dir + "/b.safetensors", tensors, {{"k", "v"}});
  EXPECT_EQ(test::read_file(dir + "/a.safetensors"), test::read_file(dir + "/b.safetensors"));
  const auto bytes = test::read_file(dir + "/a.safetensors");
  uint64_t n = 0;
  std::memcpy(&n, bytes.data(), 8);
  EXPECT_EQ(n % 8, 0u);
}

TEST(Safetensors, MixedDtypesRoundTrip) {
  const auto dir = test::temp_dir("st");
  auto bf = torch::randn({3, 5}).to(torch::kBFloat16);
  auto u8 = torch::arange(7).to(torch::kUInt8);
  auto i64 = torch::arange(4).to(torch::kLong);
  auto scalar = torch::tensor(3.5f).reshape({});
  write_safetensors(dir + "/m.safetensors", {{"bf", bf}, {"u8", u8}, {"i64", i64}, {"s", scalar}});
  auto f = SafetensorsFile::open(dir + "/m.safetensors");
  EXPECT_TRUE(torch::equal(f->tensor("bf"), bf));
  EXPECT_TRUE(torch::equal(f->tensor("u8"), u8));
  EXPECT_TRUE(torch::equal(f->tensor("i64"), i64));
  EXPECT_EQ(f->tensor("s").dim(), 0);
  EXPECT_FLOAT_EQ(f->tensor("s").item<float>(), 3.5f);
}

TEST(Safetensors, TruncatedFileNamesFileAndTensor) {
  const auto dir = test::temp_dir("st");
  const auto bytes = test::read_file(test::fixture("hf-tiny/inputs.safetensors"));
  const auto path = dir + "/truncated.safetensors";
  write_bytes(path, bytes.substr(0, bytes.size() - 100));
  const auto msg = message_of([&] { SafetensorsFile::open(path); });
  EXPECT_THAT(msg, HasSubstr(path));
  EXPECT_THAT(msg, HasSubstr("pixel_values"));  // the last tensor in the buffer is cut off
  EXPECT_THAT(msg, HasSubstr("truncated"));
  write_bytes(path, bytes.substr(0, 5));
  EXPECT_THAT(message_of([&] { SafetensorsFile::open(path); }), HasSubstr("truncated"));
}

TEST(Safetensors, LyingHeaderIsRejected) {
  const auto dir = test::temp_dir("st");
  const auto path = dir + "/lying.safetensors";
  auto make = [&](const std::string& header, size_t data_bytes) {
    write_bytes(path, test::safetensors_bytes(header, data_bytes));
  };
  make(R"({"w":{"dtype":"F32","shape":[2,2],"data_offsets":[0,12]}})", 12);
  auto msg = message_of([&] { SafetensorsFile::open(path); });
  EXPECT_THAT(msg, HasSubstr("\"w\""));
  EXPECT_THAT(msg, HasSubstr("needs 16 bytes"));
  make(R"({"a":{"dtype":"F32","shape":[2],"data_offsets":[0,8]},"b":{"dtype":"F32","shape":[2],"data_offsets":[4,12]}})",
       12);
  EXPECT_THAT(message_of([&] { SafetensorsFile::open(path); }), HasSubstr("overlap"));
  make(R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[0,4]},"a":{"dtype":"F32","shape":[1],"data_offsets":[4,8]}})",
       8);
  EXPECT_THAT(message_of([&] { SafetensorsFile::open(path); }), HasSubstr("twice"));
  make(R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[0,4]}})", 8);
  EXPECT_THAT(message_of([&] { SafetensorsFile::open(path); }), HasSubstr("cover"));
  // Shapes whose element or byte count wraps around 64 bits (2^32 x 2^32 elements; 2^62 F32s) would
  // otherwise match an empty span.
  make(R"({"w":{"dtype":"F32","shape":[4294967296,4294967296],"data_offsets":[0,0]}})", 0);
  EXPECT_THAT(message_of([&] { SafetensorsFile::open(path); }), HasSubstr("more elements than 64 bits count"));
  make(R"({"w":{"dtype":"F32","shape":[4611686018427387904],"data_offsets":[0,0]}})", 0);
  EXPECT_THAT(message_of([&] { SafetensorsFile::open(path); }), HasSubstr("needs more bytes than 64 bits count"));
  std::string huge(8, '\0');
  uint64_t n = 1ull << 40;
  std::memcpy(huge.data(), &n, 8);
  write_bytes(path, huge + "{}");
  EXPECT_THAT(message_of([&] { SafetensorsFile::open(path); }), HasSubstr("exceeds the limit"));
}

}  // namespace
}  // namespace motif::weights
