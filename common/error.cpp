#include "common/error.h"

namespace motif::detail {

void throw_check_failure(const char* file, int line, const char* cond, const std::string& message) {
  throw Error(fmt::format("{} (check `{}` failed at {}:{})", message, cond, file, line));
}

}  // namespace motif::detail
