#include "common/image_limits.h"

#include <cstdlib>
#include <string>

namespace motif {

void apply_image_pixel_limit() {
  // Read by OpenCV once, at its first decode.
  ::setenv("OPENCV_IO_MAX_IMAGE_PIXELS", std::to_string(kMaxImagePixels).c_str(), /*overwrite=*/0);
}

}  // namespace motif
