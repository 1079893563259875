// SentencePiece behind a plain-C interface (processor/spm_shim_api.h). Built as a MODULE library that
// links only sentencepiece; opened with dlopen by processor/tokenizer.cpp. Never link this into a torch
// binary: the two protobuf copies crash at start-up (shared/notes/libtorch-debian.md section 7).
#include <algorithm>
#include <cstring>
#include <exception>
#include <memory>
#include <sentencepiece_processor.h>
#include <string>
#include <type_traits>
#include <vector>

#include "processor/spm_shim_api.h"

struct motif_spm {
  sentencepiece::SentencePieceProcessor processor;
};

namespace {

void write_error(const std::string& message, char* err, size_t err_cap) {
  if (err == nullptr || err_cap == 0)
    return;
  const size_t n = std::min(message.size(), err_cap - 1);
  std::memcpy(err, message.data(), n);
  err[n] = '\0';
}

}  // namespace

extern "C" {

__attribute__((visibility("default"))) motif_spm* motif_spm_load(const char* path,
                                                                 char* err,
                                                                 size_t err_cap) {
  try {
    auto handle = std::make_unique<motif_spm>();
    const auto status = handle->processor.Load(path);
    if (!status.ok()) {
      write_error(status.ToString(), err, err_cap);
      return nullptr;
    }
    return handle.release();
  } catch (const std::exception& e) {
    write_error(e.what(), err, err_cap);
    return nullptr;
  }
}

__attribute__((visibility("default"))) void motif_spm_free(motif_spm* handle) {
  delete handle;
}

__attribute__((visibility("default"))) int64_t motif_spm_encode(motif_spm* handle,
                                                                const char* text,
                                                                size_t len,
                                                                int32_t* out,
                                                                size_t cap,
                                                                char* err,
                                                                size_t err_cap) {
  try {
    std::vector<int> ids;
    const auto status = handle->processor.Encode(std::string(text, len), &ids);
    if (!status.ok()) {
      write_error(status.ToString(), err, err_cap);
      return -1;
    }
    for (size_t i = 0; i < ids.size() && i < cap; ++i) out[i] = ids[i];
    return static_cast<int64_t>(ids.size());
  } catch (const std::exception& e) {
    write_error(e.what(), err, err_cap);
    return -1;
  }
}

__attribute__((visibility("default"))) int64_t motif_spm_id_to_piece(motif_spm* handle,
                                                                     int32_t id,
                                                                     char* out,
                                                                     size_t cap) {
  if (id < 0 || id >= handle->processor.GetPieceSize())
    return -1;
  const std::string& piece = handle->processor.IdToPiece(id);
  std::memcpy(out, piece.data(), std::min(piece.size(), cap));
  return static_cast<int64_t>(piece.size());
}

__attribute__((visibility("default"))) int32_t motif_spm_piece_to_id(motif_spm* handle,
                                                                     const char* piece,
                                                                     size_t len) {
  return handle->processor.PieceToId(std::string(piece, len));
}

__attribute__((visibility("default"))) int32_t motif_spm_vocab_size(motif_spm* handle) {
  return handle->processor.GetPieceSize();
}

__attribute__((visibility("default"))) int32_t motif_spm_bos_id(motif_spm* handle) {
  return handle->processor.bos_id();
}

__attribute__((visibility("default"))) int32_t motif_spm_eos_id(motif_spm* handle) {
  return handle->processor.eos_id();
}

__attribute__((visibility("default"))) int32_t motif_spm_unk_id(motif_spm* handle) {
  return handle->processor.unk_id();
}

}  // extern "C"

// The definitions above must match the pointer types tokenizer.cpp casts dlsym results to.
static_assert(std::is_same_v<decltype(&motif_spm_load), motif_spm_load_fn>);
static_assert(std::is_same_v<decltype(&motif_spm_free), motif_spm_free_fn>);
static_assert(std::is_same_v<decltype(&motif_spm_encode), motif_spm_encode_fn>);
static_assert(std::is_same_v<decltype(&motif_spm_id_to_piece), motif_spm_id_to_piece_fn>);
static_assert(std::is_same_v<decltype(&motif_spm_piece_to_id), motif_spm_piece_to_id_fn>);
static_assert(std::is_same_v<decltype(&motif_spm_vocab_size), motif_spm_int_fn>);
