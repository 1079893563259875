// `motif serve`'s request bodies (JSON with base64 images, image headers read before decoding):
// the first byte picks /v1/score or /v1/rank, the rest is the body.
#include "common/error.h"
#include "serve/requests.h"
#include "tests/fuzz/fuzz_target.h"

MOTIF_FUZZ_TARGET(serve_request) {
  if (size == 0) return 0;
  const std::string body(reinterpret_cast<const char*>(data) + 1, size - 1);
  motif::serve::RequestLimits limits;
  limits.max_pixels = 1 << 20;
  try {
    if (data[0] % 2 == 0) {
      (void)motif::serve::parse_score_json(body, limits);
    } else {
      (void)motif::serve::parse_rank_json(body, limits);
    }
  } catch (const motif::Error&) {
  }
  return 0;
}
