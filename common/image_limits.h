// The largest image motif decodes: 8192 x 8192 pixels (64 Mpx, 192 MiB as RGB). Larger images, and
// decompression bombs whose header claims more, are refused by the decoder before any pixel is
// allocated (OpenCV's own default, 2^30 pixels, would allow 3 GiB per image).
#pragma once

#include <cstdint>

namespace motif {

inline constexpr int64_t kMaxImagePixels = int64_t{8192} * 8192;

// Gives OpenCV's decoders that limit (OPENCV_IO_MAX_IMAGE_PIXELS, unless the environment sets it).
// Call first in main(), before any image is decoded.
void apply_image_pixel_limit();

}  // namespace motif
