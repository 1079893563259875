// The read-only file mappings of safetensors checkpoints, and handing their pages back.
//
// A tensor loaded zero-copy is a view over a MAP_PRIVATE mapping: the pages it touches count in
// the process's resident set (as file-backed pages) until the mapping goes. A command that streams
// a model through once (`motif convert`, `motif merge`) calls drop_mapped_pages after writing each
// tensor, so its resident set holds about one tensor of the checkpoint at a time; the vision-weights
// hash does the same (a run on cached features never needs the tower's pages again), and so does
// the packing of shared-input weights once it has copied them (model/shared_input_linears.cpp),
// and a frozen Linear's first inference product once it has copied its weight (model/linear.cpp).
//
// Pages still backed by the file are unmapped (MADV_DONTNEED: a later read faults them back in from
// the page cache, with the file's bytes). A page this process wrote (copy-on-write; found in
// /proc/self/pagemap) is its own copy and is never dropped, so any range is safe to pass — as long
// as no other thread writes into it meanwhile.
#pragma once

#include <cstddef>

namespace motif {

// SafetensorsFile registers each mapping it makes and removes it before unmapping.
void register_file_mapping(const void* begin, size_t bytes);
void unregister_file_mapping(const void* begin);

// Whether [data, data + bytes) lies inside a registered mapping (a zero-copy checkpoint view).
bool in_file_mapping(const void* data, size_t bytes);

// Drops the file-backed whole pages of [data, data + bytes) from the resident set when the range
// lies inside a registered mapping. Returns false (and does nothing) for memory that is not such a
// mapping — heap tensors, pickled .bin tensors — so any tensor may be passed.
bool drop_mapped_pages(const void* data, size_t bytes);

}  // namespace motif
