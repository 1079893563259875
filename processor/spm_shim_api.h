// The plain-C interface of the SentencePiece shim (processor/spm_shim.cpp, built as the MODULE library
// motif_spm_shim). Only plain types cross it: the shim links libsentencepiece (with its bundled
// protobuf-lite 3.14) and nothing else, and processor/tokenizer.cpp reaches it through dlopen, so
// sentencepiece never shares a symbol scope with libtorch's protobuf 3.21 (see STYLE.md 2.9).
#pragma once

#include <stddef.h>
#include <stdint.h>

extern "C" {

// Opaque SentencePieceProcessor.
typedef struct motif_spm motif_spm;

// Loads a tokenizer.model. On failure returns NULL and writes a message into err (truncated to
// err_cap bytes, always NUL-terminated when err_cap > 0).
typedef motif_spm* (*motif_spm_load_fn)(const char* path, char* err, size_t err_cap);
typedef void (*motif_spm_free_fn)(motif_spm* handle);

// Encodes text[0..len) with the model's normalizer and dummy prefix, no BOS/EOS. Writes up to
// cap ids into out and returns how many the full encoding has (call again with a larger buffer if
// that exceeds cap), or -1 on failure with the message in err.
typedef int64_t (*motif_spm_encode_fn)(motif_spm* handle,
                                       const char* text,
                                       size_t len,
                                       int32_t* out,
                                       size_t cap,
                                       char* err,
                                       size_t err_cap);

// Writes the piece of `id` (not NUL-terminated) into out and returns its full byte length, or -1
// when id is out of range.
typedef int64_t (*motif_spm_id_to_piece_fn)(motif_spm* handle, int32_t id, char* out, size_t cap);

// Id of a piece, or the unk id when the piece is not in the vocabulary.
typedef int32_t (*motif_spm_piece_to_id_fn)(motif_spm* handle, const char* piece, size_t len);

// Vocabulary size and the special ids (-1 when the model has none).
typedef int32_t (*motif_spm_int_fn)(motif_spm* handle);

}  // extern "C"

// Exported symbol names, looked up with dlsym.
#define MOTIF_SPM_LOAD "motif_spm_load"
#define MOTIF_SPM_FREE "motif_spm_free"
#define MOTIF_SPM_ENCODE "motif_spm_encode"
#define MOTIF_SPM_ID_TO_PIECE "motif_spm_id_to_piece"
#define MOTIF_SPM_PIECE_TO_ID "motif_spm_piece_to_id"
#define MOTIF_SPM_VOCAB_SIZE "motif_spm_vocab_size"
#define MOTIF_SPM_BOS_ID "motif_spm_bos_id"
#define MOTIF_SPM_EOS_ID "motif_spm_eos_id"
#define MOTIF_SPM_UNK_ID "motif_spm_unk_id"
