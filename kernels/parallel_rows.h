// Row loops split over ATen's threads: the shape of every element-wise kernel's outer loop.
#pragma once

#include <ATen/Parallel.h>

#include <cstdint>

namespace motif {

// f(r) for every r in [0, rows), in chunks of at least `grain` rows per task (ATen's OpenMP pool;
// the targets compile with OpenMP, or this would run on the calling thread). f(r) for different r
// must write disjoint memory.
template <typename F>
void parallel_rows(int64_t rows, int64_t grain, F&& f) {
  at::parallel_for(0, rows, grain, [&](int64_t begin, int64_t end) {
    for (int64_t r = begin; r < end; ++r) f(r);
  });
}

}  // namespace motif
