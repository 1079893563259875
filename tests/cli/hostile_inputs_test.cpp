// The hostile-input corpus (docs/outputs.md#errors): bad files and values for every command, each
// built by the test itself. Every case must end with exit 1 or 2 (never a signal), exactly one
// "error:" line naming what it should (the file, the option, the entry), no backtrace or
// "terminate called", and no output written (or the previous one unchanged).
#include <fmt/format.h>
#include <gmock/gmock.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "tests/support/test_support.h"

namespace motif {
namespace {
namespace fs = std::filesystem;

// CRC-32 (ISO-HDLC, as PNG chunks carry it).
uint32_t crc32_of(const std::string& bytes) {
  uint32_t crc = 0xffffffffu;
  for (const unsigned char b : bytes) {
    crc ^= b;
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xedb88320u & (0u - (crc & 1u)));
  }
  return ~crc;
}

// The case's folder, with helpers that put files in it.
struct Files {
  std::string dir;

  std::string put(const std::string& rel, const std::string& bytes) const {
    const auto path = dir + "/" + rel;
    fs::create_directories(fs::path(path).parent_path());
    std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
    return path;
  }
  // A safetensors file with this header JSON and `data` bytes after it.
  std::string safetensors(const std::string& rel, const std::string& header, size_t data = 0) const {
    return put(rel, test::safetensors_bytes(header, data));
  }
  // A PNG whose header claims w x h pixels (the pixel data is a token): a decompression bomb.
  std::string png_claiming(const std::string& rel, uint32_t w, uint32_t h) const {
    auto be32 = [](uint32_t v) {
      return std::string{static_cast<char>(v >> 24), static_cast<char>(v >> 16), static_cast<char>(v >> 8),
                         static_cast<char>(v)};
    };
    auto chunk = [&](const std::string& type, const std::string& body) {
      const std::string tb = type + body;
      return be32(static_cast<uint32_t>(body.size())) + tb + be32(crc32_of(tb));
    };
    const std::string ihdr = be32(w) + be32(h) + std::string{8, 2, 0, 0, 0};  // 8-bit RGB
    return put(rel, std::string("\x89PNG\r\n\x1a\n", 8) + chunk("IHDR", ihdr) + chunk("IDAT", std::string(16, '\0')) +
                        chunk("IEND", ""));
  }
  void copy(const std::string& from, const std::string& rel) const {
    fs::create_directories(fs::path(dir + "/" + rel).parent_path());
    fs::copy(from, dir + "/" + rel, fs::copy_options::recursive);
  }
};

struct Case {
  std::string name;
  std::function<void(const Files&)> setup;  // may be empty
  std::string args;                         // {d}: the case folder, {fx}: fixtures, {tok}: the tokenizer
  std::string expect;                       // the error line must contain this (after the same expansion)
  std::string output;                       // must not exist afterwards ("" when the command writes nothing)
  int code = 0;                             // 1 or 2; 0: either
};

std::ostream& operator<<(std::ostream& os, const Case& c) { return os << c.name; }

const char* kDemo = R"({"id": "d1", "agent": "robot", "category": "wipe", "task": "wipe the table",
  "motion": "move left", "split": "train", "video": "v", "last_frame": "last.png", "trajectory": [[1, 2], [3, 4]]})";
const char* kWeightsHeader = R"({"w": {"dtype": "F32", "shape": [2, 2], "data_offsets": [0, 16]}})";

std::vector<Case> corpus() {
  const std::string tiny = "--config {fx}/../../configs/tiny.yaml --set tokenizer={tok}";
  auto manifest = [](const std::string& entry) {
    return [entry](const Files& f) { f.put("m.json", "[" + entry + "]"); };
  };
  auto demo_with = [](const std::string& key, const std::string& value) {  // value: JSON text
    auto d = nlohmann::json::parse(kDemo);
    d[key] = nlohmann::json::parse(value);
    return d.dump();
  };
  auto shards = [](const Files& f) {
    // A real shard folder (from the fixture-free synth path).
    const auto m = test::motif_binary();
    if (test::run_command(fmt::format("{0} synth --out {1}/syn --human 2 --robot 2 --frames 8 --frame-size 48 && {0} "
                                      "build-shards --manifest {1}/syn/manifest.json --root {1}/syn --out {1}/shards "
                                      "--negatives 1 --image-size 28 > /dev/null 2>&1",
                                      m, f.dir)) != 0) {
      throw std::runtime_error("could not build the case's shards");
    }
  };
  return {
      // --- the command line itself
      {"UnknownCommand", {}, "--threads 1 frobnicate", "unknown command 'frobnicate'", "", 2},
      {"NegativeThreads", {}, "--threads -1 inspect {fx}/hf-tiny", "--threads", "", 2},
      {"HugeThreads", {}, "--threads 100000 inspect {fx}/hf-tiny", "--threads", "", 2},
      // --- inspect: safetensors and checkpoints
      {"InspectMissing", {}, "inspect {d}/nothing.safetensors", "{d}/nothing.safetensors", ""},
      {"InspectEmptyFile", [](const Files& f) { f.put("e.safetensors", ""); }, "inspect {d}/e.safetensors",
       "{d}/e.safetensors: truncated", ""},
      {"InspectFourBytes", [](const Files& f) { f.put("t.safetensors", "abcd"); }, "inspect {d}/t.safetensors",
       "{d}/t.safetensors", ""},
      {"InspectHeaderLengthHuge", [](const Files& f) { f.put("h.safetensors", std::string("\xff\xff\xff\xff\xff\xff\xff\x7f", 8) + "{}"); },
       "inspect {d}/h.safetensors", "exceeds the limit", ""},
      {"InspectHeaderNotJson", [](const Files& f) { f.safetensors("j.safetensors", "{not json"); },
       "inspect {d}/j.safetensors", "{d}/j.safetensors", ""},
      {"InspectHeaderNotAnObject", [](const Files& f) { f.safetensors("a.safetensors", "[1, 2, 3]"); },
       "inspect {d}/a.safetensors", "{d}/a.safetensors", ""},
      {"InspectUnknownDtype", [](const Files& f) { f.safetensors("u.safetensors", R"({"w": {"dtype": "F7", "shape": [1], "data_offsets": [0, 1]}})", 1); },
       "inspect {d}/u.safetensors", "F7", ""},
      {"InspectNegativeDimension", [](const Files& f) { f.safetensors("n.safetensors", R"({"w": {"dtype": "F32", "shape": [-1], "data_offsets": [0, 0]}})"); },
       "inspect {d}/n.safetensors", "negative dimension", ""},
      {"InspectShapeOverflow", [](const Files& f) { f.safetensors("o.safetensors", R"({"w": {"dtype": "F32", "shape": [4294967296, 4294967296], "data_offsets": [0, 0]}})"); },
       "inspect {d}/o.safetensors", "64 bits", ""},
      {"InspectOffsetsPastTheEnd", [](const Files& f) { f.safetensors("p.safetensors", kWeightsHeader, 8); },
       "inspect {d}/p.safetensors", "run past the data buffer", ""},
      {"InspectOverlappingTensors", [](const Files& f) {
         f.safetensors("ov.safetensors", R"({"a": {"dtype": "F32", "shape": [2], "data_offsets": [0, 8]}, "b": {"dtype": "F32", "shape": [2], "data_offsets": [4, 12]}})", 12);
       }, "inspect {d}/ov.safetensors", "overlap", ""},
      {"InspectFolderWithoutWeights", [](const Files& f) { f.put("empty/readme.txt", "x"); }, "inspect {d}/empty", "{d}/empty", ""},
      {"InspectIndexEscapes", [](const Files& f) {
         f.put("idx/model.safetensors.index.json", R"({"weight_map": {"w": "../../../etc/passwd"}})");
       }, "inspect {d}/idx", "expected the file name of a shard beside the index", ""},
      {"InspectIndexNotJson", [](const Files& f) { f.put("idx2/model.safetensors.index.json", "{"); },
       "inspect {d}/idx2", "model.safetensors.index.json", ""},
      {"InspectIndexMissingShard", [](const Files& f) {
         f.put("idx3/model.safetensors.index.json", R"({"weight_map": {"w": "model-00001-of-00002.safetensors"}})");
       }, "inspect {d}/idx3", "does not exist", ""},
      {"InspectCorruptPickle", [](const Files& f) { f.put("bin/pytorch_model.bin", "PK\x03\x04 not really a zip"); },
       "inspect {d}/bin/pytorch_model.bin", "{d}/bin/pytorch_model.bin", ""},
      {"InspectConfigMissing", {}, "inspect --config {d}/none.json", "{d}/none.json", ""},
      {"InspectConfigIsAFolder", [](const Files& f) { f.put("cfgdir/x", ""); }, "inspect --config {d}/cfgdir", "{d}/cfgdir", ""},
      {"InspectConfigBadJson", [](const Files& f) { f.put("config.json", "{\"text_config\": "); },
       "inspect --config {d}/config.json", "{d}/config.json", ""},
      // --- convert / merge / forward
      {"ConvertMissingInput", {}, "convert --in {d}/none --out {d}/out --dtype f32", "{d}/none", "out"},
      {"ConvertBadDtype", {}, "convert --in {fx}/hf-tiny --out {d}/out --dtype fp8", "fp8", "out"},
      {"ConvertTextFileAsWeights", [](const Files& f) { f.put("w.safetensors", "hello world, not weights"); },
       "convert --in {d}/w.safetensors --config {fx}/hf-tiny/config.json --out {d}/out --dtype f32", "{d}/w.safetensors", "out"},
      {"ConvertForeignTensors", [](const Files& f) { f.safetensors("s/model.safetensors", kWeightsHeader, 16); },
       "convert --in {d}/s/model.safetensors --config {fx}/hf-tiny/config.json --out {d}/out --dtype f32",
       "{d}/s/model.safetensors (layout: unknown): 46 missing, 1 unexpected tensor(s)", "out"},
      {"ConvertOutIsAFile", [](const Files& f) { f.put("out", "a file"); },
       "convert --in {fx}/hf-tiny --out {d}/out --dtype f32", "is not a folder", ""},
      {"ConvertIntoItsInput", [](const Files& f) { f.copy(test::fixture("hf-tiny"), "ck"); },
       "convert --in {d}/ck --out {d}/ck --dtype f32 --force", "an input of this command", ""},
      {"ConvertBadYamlConfig", [](const Files& f) { f.put("c.yaml", "model: [unclosed"); },
       "convert --in {fx}/hf-tiny --config {d}/c.yaml --out {d}/out --dtype f32", "{d}/c.yaml", "out"},
      // --- init
      {"InitBadShardSize", {}, "init --config tiny --out {d}/out --shard-size 5XB", "--shard-size '5XB'", "out"},
      {"InitBadDtype", {}, "init --config tiny --out {d}/out --dtype int8", "int8", "out"},
      {"InitUnknownConfig", {}, "init --config {d}/none.yaml --out {d}/out", "{d}/none.yaml", "out"},
      {"InitIntoAUsersFolder", [](const Files& f) { f.put("mine/notes.txt", "mine"); },
       "init --config tiny --out {d}/mine", "{d}/mine", ""},
      {"MergeMissingAdapter", {}, "merge --model {fx}/hf-tiny --adapter {d}/none --out {d}/out", "{d}/none", "out"},
      {"MergeAdapterConfigNotJson", [](const Files& f) { f.put("ad/adapter_config.json", "{oops"); },
       "merge --model {fx}/hf-tiny --adapter {d}/ad --out {d}/out", "{d}/ad/adapter_config.json", "out"},
      {"MergeAdapterRankZero", [](const Files& f) {
         f.put("ad/adapter_config.json", R"({"peft_type": "LORA", "r": 0, "lora_alpha": 16, "target_modules": ["q_proj"]})");
         f.copy(test::fixture("hf-tiny/lora_adapter.safetensors"), "ad/adapter_model.safetensors");
       }, "merge --model {fx}/hf-tiny --adapter {d}/ad --out {d}/out", "adapter_config.json", "out"},
      {"MergeAdapterWithoutWeights", [](const Files& f) { f.copy(test::fixture("hf-tiny/adapter_config.json"), "ad/adapter_config.json"); },
       "merge --model {fx}/hf-tiny --adapter {d}/ad --out {d}/out", "no adapter_model", "out"},
      {"MergeAdapterTruncatedWeights", [](const Files& f) {
         f.copy(test::fixture("hf-tiny/adapter_config.json"), "ad/adapter_config.json");
         f.put("ad/adapter_model.safetensors", test::read_file(test::fixture("hf-tiny/lora_adapter.safetensors")).substr(0, 300));
       }, "merge --model {fx}/hf-tiny --adapter {d}/ad --out {d}/out", "{d}/ad/adapter_model.safetensors", "out"},
      {"ForwardMissingInputs", {}, "forward --model {fx}/hf-tiny --inputs {d}/in.safetensors --out {d}/o.safetensors",
       "{d}/in.safetensors", "o.safetensors"},
      {"ForwardInputsWithoutIds", [](const Files& f) { f.safetensors("in.safetensors", kWeightsHeader, 16); },
       "forward --model {fx}/hf-tiny --inputs {d}/in.safetensors --out {d}/o.safetensors", "input_ids", "o.safetensors"},
      {"ForwardOutputIsAFolder", [](const Files& f) { f.put("o.safetensors/x", ""); },
       "forward --model {fx}/hf-tiny --inputs {fx}/hf-tiny/inputs.safetensors --out {d}/o.safetensors", "is a folder", ""},
      // --- tokenize / preprocess / images
      {"TokenizeMissingModel", {}, "tokenize --tokenizer {d}/none.model --text hi", "{d}/none.model", ""},
      {"TokenizeGarbageModel", [](const Files& f) { f.put("t.model", std::string(64, '\x07')); },
       "tokenize --tokenizer {d}/t.model --text hi", "{d}/t.model", ""},
      {"PreprocessMissingImage", {}, "preprocess --image {d}/none.png --size 336 --out {d}/o.safetensors", "{d}/none.png", "o.safetensors"},
      {"PreprocessTextAsImage", [](const Files& f) { f.put("i.png", "this is not a png"); },
       "preprocess --image {d}/i.png --size 336 --out {d}/o.safetensors", "{d}/i.png", "o.safetensors"},
      {"PreprocessEmptyImage", [](const Files& f) { f.put("i.png", ""); },
       "preprocess --image {d}/i.png --size 336 --out {d}/o.safetensors", "{d}/i.png", "o.safetensors"},
      {"PreprocessTruncatedPng", [](const Files& f) { f.put("i.png", std::string("\x89PNG\r\n\x1a\n\0\0\0\rIHDR", 16)); },
       "preprocess --image {d}/i.png --size 336 --out {d}/o.safetensors", "{d}/i.png", "o.safetensors"},
      {"PreprocessDecompressionBomb", [](const Files& f) { f.png_claiming("bomb.png", 60000, 60000); },
       "preprocess --image {d}/bomb.png --size 336 --out {d}/o.safetensors", "{d}/bomb.png", "o.safetensors"},
      {"PreprocessSizeZero", {}, "preprocess --image {fx}/hf-tiny/images/img0_landscape_400x300.png --size 0 --out {d}/o.safetensors", "--size", "o.safetensors", 2},
      {"PreprocessSizeHuge", {}, "preprocess --image {fx}/hf-tiny/images/img0_landscape_400x300.png --size 60000 --out {d}/o.safetensors", "--size", "o.safetensors", 2},
      // --- synth
      {"SynthNegativeCount", {}, "synth --out {d}/s --human -1", "-1", "s"},
      {"SynthOneFrame", {}, "synth --out {d}/s --frames 1", "frames", "s"},
      {"SynthUnknownLayout", {}, "synth --out {d}/s --layout nested", "--layout", "s"},
      {"SynthUnknownVideoFormat", {}, "synth --out {d}/s --video-format gif", "--video-format", "s"},
      {"SynthOutIsAFile", [](const Files& f) { f.put("s", "x"); }, "synth --out {d}/s --human 1 --robot 1", "is not a folder", ""},
      {"SynthOverAUsersFolder", [](const Files& f) { f.put("s/thesis.tex", "mine"); }, "synth --out {d}/s --human 1 --robot 1",
       "--force", ""},
      // --- build-shards: manifests
      {"ShardsManifestMissing", [](const Files& f) { f.put("root/x", ""); },
       "build-shards --manifest {d}/none.json --root {d}/root --out {d}/sh", "{d}/none.json", "sh"},
      {"ShardsManifestNotJson", [](const Files& f) { f.put("m.json", "[{"); },
       "build-shards --manifest {d}/m.json --root {d} --out {d}/sh", "{d}/m.json", "sh"},
      {"ShardsManifestNotAList", [](const Files& f) { f.put("m.json", "\"hello\""); },
       "build-shards --manifest {d}/m.json --root {d} --out {d}/sh", "{d}/m.json", "sh"},
      {"ShardsEntryWithoutMotion", [](const Files& f) {
         std::string d = kDemo;
         f.put("m.json", "[" + d.replace(d.find("\"motion\""), std::strlen("\"motion\": \"move left\", "), "") + "]");
       }, "build-shards --manifest {d}/m.json --root {d} --out {d}/sh", "'motion'", "sh"},
      {"ShardsBadAgent", manifest(demo_with("agent", "\"cat\"")), "build-shards --manifest {d}/m.json --root {d} --out {d}/sh",
       "\"cat\"", "sh"},
      {"ShardsVideoEscapesRoot", manifest(demo_with("video", "\"../../etc\"")), "build-shards --manifest {d}/m.json --root {d} --out {d}/sh",
       "escapes the root folder", "sh"},
      {"ShardsAbsoluteLastFrame", manifest(demo_with("last_frame", "\"/etc/passwd\"")),
       "build-shards --manifest {d}/m.json --root {d} --out {d}/sh", "escapes the root folder", "sh"},
      {"ShardsSplitWithSlash", manifest(demo_with("split", "\"../x\"")), "build-shards --manifest {d}/m.json --root {d} --out {d}/sh",
       "../x", "sh"},
      {"ShardsEmptySplit", manifest(demo_with("split", "\"\"")), "build-shards --manifest {d}/m.json --root {d} --out {d}/sh",
       "split", "sh"},
      {"ShardsTrajectoryNotPairs", manifest(demo_with("trajectory", "[[1], [2, 3]]")),
       "build-shards --manifest {d}/m.json --root {d} --out {d}/sh", "trajectory[0]", "sh"},
      {"ShardsHugeMotionText", [](const Files& f) {
         f.put("m.json", "[" + std::string(kDemo).replace(std::string(kDemo).find("move left"), 9, std::string(5000, 'a')) + "]");
       }, "build-shards --manifest {d}/m.json --root {d} --out {d}/sh", "motion", "sh"},
      {"ShardsDuplicateIds", [](const Files& f) { f.put("m.json", std::string("[") + kDemo + "," + kDemo + "]"); },
       "build-shards --manifest {d}/m.json --root {d} --out {d}/sh", "duplicate demo id 'd1'", "sh"},
      {"ShardsSymlinkOutOfRoot", [](const Files& f) {
         f.put("outside.png", "x");
         f.put("root/m.json", std::string("[") + kDemo + "]");
         fs::create_directories(f.dir + "/root/v");
         fs::create_symlink(f.dir + "/outside.png", f.dir + "/root/last.png");
       }, "build-shards --manifest {d}/root/m.json --root {d}/root --out {d}/sh", "--follow-symlinks", "sh"},
      {"ShardsRootNotAFolder", manifest(kDemo), "build-shards --manifest {d}/m.json --root {d}/m.json --out {d}/sh", "--root", "sh"},
      {"ShardsNegativeNegatives", manifest(kDemo), "build-shards --manifest {d}/m.json --root {d} --out {d}/sh --negatives -1",
       "--negatives", "sh"},
      {"ShardsTinyImageSize", manifest(kDemo), "build-shards --manifest {d}/m.json --root {d} --out {d}/sh --image-size 5",
       "--image-size", "sh"},
      {"ShardsUnknownRepresentation", manifest(kDemo),
       "build-shards --manifest {d}/m.json --root {d} --out {d}/sh --representation hologram", "hologram", "sh"},
      {"ShardsSplitFileNotJson", [](const Files& f) { f.put("m.json", std::string("[") + kDemo + "]"); f.put("split.json", "{["); },
       "build-shards --manifest {d}/m.json --root {d} --out {d}/sh --split-file {d}/split.json", "{d}/split.json", "sh"},
      {"ShardsFractionAboveOne", manifest(kDemo), "build-shards --manifest {d}/m.json --root {d} --out {d}/sh --val-fraction 2",
       "fraction", "sh"},
      {"ShardsIntoTheRoot", manifest(kDemo), "build-shards --manifest {d}/m.json --root {d} --out {d} --force",
       "input", ""},
      {"ShardsStrictUnreadableDemo", manifest(kDemo), "build-shards --manifest {d}/m.json --root {d} --out {d}/sh --strict",
       "d1", "sh"},
      // --- build-shards: LLaVA files
      {"LlavaJsonNotJson", [](const Files& f) { f.put("l.json", "[{\"id\": "); },
       "build-shards --llava-json {d}/l.json --out {d}/sh", "{d}/l.json", "sh"},
      {"LlavaJsonNotAList", [](const Files& f) { f.put("l.json", "{\"id\": 1}"); },
       "build-shards --llava-json {d}/l.json --out {d}/sh", "{d}/l.json", "sh"},
      {"LlavaJsonNothingUsable", [](const Files& f) { f.put("l.json", "[{\"id\": \"a\", \"conversations\": 3}]"); },
       "build-shards --llava-json {d}/l.json --out {d}/sh", "no usable entry", "sh"},
      {"LlavaJsonUnknownQuestionStrict", [](const Files& f) {
         f.put("l.json", R"([{"id": "a", "image": "../../etc/passwd", "conversations": [{"from": "human", "value": "<image>\nx"}, {"from": "gpt", "value": "1"}]}])");
       }, "build-shards --llava-json {d}/l.json --out {d}/sh --strict", "{d}/l.json: entry 0 (id a)", "sh"},
      // --- shards inspect
      {"ShardsInspectMissing", {}, "shards inspect {d}/none", "{d}/none", ""},
      {"ShardsInspectNoShards", [](const Files& f) { f.put("sh/readme.txt", "x"); }, "shards inspect {d}/sh", "{d}/sh", ""},
      {"ShardsInspectRandomBytes", [](const Files& f) { f.put("sh/train-00000.h5", std::string(4096, '\x5a')); },
       "shards inspect {d}/sh", "{d}/sh/train-00000.h5", ""},
      {"ShardsInspectTruncated", [shards](const Files& f) {
         shards(f);
         for (const auto& e : fs::directory_iterator(f.dir + "/shards")) {
           if (e.path().extension() == ".h5") fs::resize_file(e.path(), fs::file_size(e.path()) / 2);
         }
       }, "shards inspect {d}/shards", "{d}/shards/", ""},
      // --- render
      {"RenderUnknownDemo", [](const Files& f) { f.put("m.json", std::string("[") + kDemo + "]"); },
       "render --manifest {d}/m.json --root {d} --demo nobody --out {d}/o.png", "nobody", "o.png"},
      {"RenderUnknownRepresentation", [](const Files& f) { f.put("m.json", std::string("[") + kDemo + "]"); },
       "render --manifest {d}/m.json --root {d} --demo d1 --representation x --out {d}/o.png", "x", "o.png"},
      {"RenderOutIsTheManifest", [](const Files& f) { f.put("m.json", std::string("[") + kDemo + "]"); },
       "render --manifest {d}/m.json --root {d} --demo d1 --out {d}/m.json", "an input of this command", ""},
      // --- train
      {"TrainConfigMissing", {}, "train --config {d}/none.yaml --out {d}/run", "{d}/none.yaml", "run", 2},
      {"TrainConfigIsAFolder", [](const Files& f) { f.put("cfg/x", ""); }, "train --config {d}/cfg --out {d}/run", "is a folder", "run", 2},
      {"TrainConfigBadYaml", [](const Files& f) { f.put("c.yaml", "train: {max_steps: [1,\n"); },
       "train --config {d}/c.yaml --out {d}/run", "{d}/c.yaml", "run", 2},
      {"TrainConfigDuplicateKey", [](const Files& f) { f.put("c.yaml", "model: {preset: tiny}\nmodel: {preset: small}\n"); },
       "train --config {d}/c.yaml --out {d}/run", "model", "run", 2},
      {"TrainConfigUnknownKey", [](const Files& f) { f.put("c.yaml", "model: {preset: tiny}\ntrian: {max_steps: 1}\n"); },
       "train --config {d}/c.yaml --out {d}/run", "trian", "run", 2},
      {"TrainSetWithoutEquals", {}, "train " + tiny + " --set train.max_steps --out {d}/run", "--set", "run", 2},
      {"TrainNegativeSteps", {}, "train " + tiny + " --set train.max_steps=-3 --out {d}/run", "max_steps", "run", 2},
      {"TrainHugeThreads", {}, "train " + tiny + " --set train.threads=100000 --out {d}/run", "threads", "run", 2},
      {"TrainZeroAlpha", {}, "train " + tiny + " --set lora.alpha=0 --out {d}/run", "alpha", "run", 2},
      {"TrainShardsMissing", {}, "train " + tiny + " --set data.shards={d}/none --out {d}/run", "{d}/none", "run"},
      {"TrainResumeNotARun", [](const Files& f) { f.put("notrun/x", ""); }, "train --resume {d}/notrun", "{d}/notrun", ""},
      {"TrainOutHoldsOtherFiles", [](const Files& f) { f.put("busy/thesis.tex", "mine"); },
       "train " + tiny + " --out {d}/busy", "holds other files", ""},
      {"TrainResumeCorruptState", [](const Files& f) {
         f.put("r/config.yaml", "model: {preset: tiny}\n");
         f.put("r/checkpoints/step-0000001/state.json", "{broken");
       }, "train --resume {d}/r", "{d}/r", ""},
      // --- cache-features / eval / score / rank
      {"CacheFeaturesMissingShards", {}, "cache-features --shards {d}/none --model {fx}/hf-tiny", "{d}/none", ""},
      {"CacheFeaturesRandomShard", [](const Files& f) { f.put("sh/train-00000.h5", std::string(2048, '\x01')); },
       "cache-features --shards {d}/sh --model {fx}/hf-tiny", "{d}/sh/train-00000.h5", ""},
      {"EvalNoDetector", shards, "eval --shards {d}/shards", "--run", "", 2},
      {"EvalMissingRun", {}, "eval --run {d}/none --shards {d}/none", "{d}/none", ""},
      {"EvalQuestionsMissing", {}, "eval --model {fx}/hf-tiny --adapter {fx}/hf-tiny --questions {d}/q.jsonl --gt {d}/a.jsonl",
       "{d}/q.jsonl", ""},
      {"EvalQuestionsBadLineStrict", [](const Files& f) { f.put("q.jsonl", "{\"question_id\": 0\n"); f.put("a.jsonl", ""); },
       "eval --model {fx}/hf-tiny --tokenizer {tok} --questions {d}/q.jsonl --gt {d}/a.jsonl --strict", "{d}/q.jsonl", ""},
      {"ScoreImageMissing", {}, "score --model {fx}/hf-tiny --tokenizer {tok} --image {d}/none.png --task t --motion m",
       "{d}/none.png", ""},
      {"ScoreImageNotAnImage", [](const Files& f) { f.put("i.png", "text"); },
       "score --model {fx}/hf-tiny --tokenizer {tok} --image {d}/i.png --task t --motion m", "{d}/i.png", ""},
      {"ScoreDecompressionBomb", [](const Files& f) { f.png_claiming("bomb.png", 50000, 50000); },
       "score --model {fx}/hf-tiny --tokenizer {tok} --image {d}/bomb.png --task t --motion m", "{d}/bomb.png", ""},
      {"ScoreThresholdAboveOne", [](const Files& f) { f.copy(test::fixture("hf-tiny/images/img0_landscape_400x300.png"), "i.png"); },
       "score --model {fx}/hf-tiny --tokenizer {tok} --image {d}/i.png --task t --motion m --threshold 2", "threshold", ""},
      {"ScoreDemoMissing", {}, "score --model {fx}/hf-tiny --tokenizer {tok} --demo {d}/nodemo --task t --motion m", "{d}/nodemo", ""},
      {"RankDemosMissing", {}, "rank --model {fx}/hf-tiny --tokenizer {tok} --task t --motion m --demos {d}/none", "{d}/none", ""},
      {"RankNegativeTop", [](const Files& f) { f.put("demos/x.txt", ""); },
       "rank --model {fx}/hf-tiny --tokenizer {tok} --task t --motion m --demos {d}/demos --top -1", "--top", ""},
      {"RankOutWrongExtension", [](const Files& f) { f.put("demos/x.txt", ""); },
       "rank --model {fx}/hf-tiny --tokenizer {tok} --task t --motion m --demos {d}/demos --out {d}/r.txt", ".csv or .md", "r.txt"},
      {"ServeTokenFileMissing", {}, "serve --model {fx}/hf-tiny --tokenizer {tok} --port 0 --token-file {d}/no-token", "{d}/no-token", ""},
      {"ServeBadBatchWait", {}, "serve --model {fx}/hf-tiny --tokenizer {tok} --port 0 --batch-wait-ms -3", "--batch-wait-ms", ""},
      {"ServeBadMaxBody", {}, "serve --model {fx}/hf-tiny --tokenizer {tok} --port 0 --max-body 12parsecs", "--max-body", ""},
      // --- sweep / bench
      {"SweepConfigMissing", {}, "sweep --config {d}/none.yaml --dry-run", "{d}/none.yaml", "", 2},
      {"SweepConfigBadYaml", [](const Files& f) { f.put("s.yaml", "cells: [\n"); }, "sweep --config {d}/s.yaml --dry-run",
       "{d}/s.yaml", "", 2},
      {"SweepWithoutData", [](const Files& f) { f.put("s.yaml", "kind: cotrain\n"); }, "sweep --config {d}/s.yaml --dry-run",
       "{d}/s.yaml:1:1: data", "", 2},
      {"BenchConfigMissing", {}, "bench --config {d}/none.yaml", "{d}/none.yaml", "", 2},
      {"BenchUnknownMode", {}, "bench --config {fx}/../../configs/tiny.yaml --mode sprint", "sprint", ""},
  };
}

class HostileInput : public ::testing::TestWithParam<Case> {};

std::string expand(const std::string& text, const std::string& dir) {
  const auto fixtures = test::fixture("hf-tiny/..");
  return fmt::format(fmt::runtime(text), fmt::arg("d", dir), fmt::arg("fx", fs::path(fixtures).lexically_normal().string()),
                     fmt::arg("tok", test::fixture("hf-tiny/tokenizer/tokenizer.model")));
}

TEST_P(HostileInput, OneClearErrorNoSignalNothingWritten) {
  const Case& c = GetParam();
  Files files{test::temp_dir("hostile")};
  if (c.setup) c.setup(files);
  std::string log;
  const auto command = fmt::format("{} --threads 1 {}", test::motif_binary(), expand(c.args, files.dir));
  const int code = test::run_command(command + " < /dev/null", &log);
  if (c.code != 0) {
    EXPECT_EQ(code, c.code) << command << "\n" << log;
  } else {
    EXPECT_TRUE(code == 1 || code == 2) << "exit " << code << " (128+N: signal N) for " << command << "\n" << log;
  }
  std::istringstream lines(log);
  std::string line, first;
  std::vector<std::string> errors;  // "error: ..." lines
  while (std::getline(lines, line)) {
    if (first.empty()) first = line;
    if (line.rfind("error: ", 0) == 0) errors.push_back(line);
    EXPECT_EQ(line.find("Exception raised from"), std::string::npos) << "a backtrace:\n" << log;
    EXPECT_EQ(line.find("terminate called"), std::string::npos) << log;
  }
  EXPECT_LE(errors.size(), 1u) << log;
  // Without an "error:" line only a usage error of the command line parser (exit 2, its message first).
  EXPECT_TRUE(!errors.empty() || code == 2) << log;
  const std::string message = errors.empty() ? first : errors.front();
  EXPECT_THAT(message, ::testing::HasSubstr(expand(c.expect, files.dir))) << command << "\n" << log;
  if (!c.output.empty()) {
    EXPECT_FALSE(fs::exists(files.dir + "/" + c.output)) << c.output << " was written";
  }
  for (const auto& e : fs::directory_iterator(files.dir)) {
    EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos) << "left behind: " << e.path();
  }
}

INSTANTIATE_TEST_SUITE_P(Corpus, HostileInput, ::testing::ValuesIn(corpus()),
                         [](const ::testing::TestParamInfo<Case>& param) { return param.param.name; });

TEST(HostileInputCorpus, HasAtLeastEightyCases) { EXPECT_GE(corpus().size(), 80u); }

}  // namespace
}  // namespace motif
