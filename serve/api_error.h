// An HTTP API error: the status code and a message in plain words for the JSON body
// {"error": message, "status": code}. Everything a client sends wrong ends here, never in a crash.
#pragma once

#include <string>

#include "common/error.h"

namespace motif::serve {

class ApiError : public Error {
 public:
  ApiError(int status, const std::string& message) : Error(message), status_(status) {}
  int status() const { return status_; }

 private:
  int status_;
};

// 400 Bad Request: malformed JSON, a missing or mistyped field, text too long, not an image.
[[noreturn]] inline void bad_request(const std::string& message) { throw ApiError(400, message); }
// 413 Payload Too Large: over a stated limit (body bytes, pixels, descriptions, candidates).
[[noreturn]] inline void too_large(const std::string& message) { throw ApiError(413, message); }

}  // namespace motif::serve
