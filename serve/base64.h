// Base64 (RFC 4648, standard alphabet, '=' padding) for images inside JSON bodies. Decoding accepts
// a data URL prefix ("data:image/png;base64,") and ignores whitespace; anything else that is not
// base64 is a 400 naming the field.
#pragma once

#include <string>
#include <string_view>

namespace motif::serve {

std::string base64_encode(std::string_view bytes);

// `field` names the JSON field in the error message.
std::string base64_decode(std::string_view text, const std::string& field);

}  // namespace motif::serve
