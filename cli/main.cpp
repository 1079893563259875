// motif: one binary, CLI11 subcommands. Each subcommand lives in cli/cmd_<name>.cpp and only wires
// options to library calls. Errors: "error: <message>" on stderr, exit 1 (2 for config/usage).
#include <CLI/CLI.hpp>
#include <c10/util/Exception.h>
#include <opencv2/core/utils/logger.hpp>

#include <unistd.h>

#include <cstdio>
#include <exception>
#include <new>
#include <string>

#include "cli/commands.h"
#include "cli/huge_page_heap.h"
#include "common/error.h"
#include "common/exit_guard.h"
#include "common/image_limits.h"
#include "common/strings.h"
#include "kernels/threads.h"

namespace {

// main's exit code, through _exit when a library cannot shut down cleanly (common/exit_guard.h).
int finish(int code) {
  if (motif::fast_exit_requested()) {
    std::fflush(stdout);
    std::fflush(stderr);
    ::_exit(code);
  }
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  motif::reexec_for_openmp_waiting(argv);
  motif::cli::use_huge_page_heap();
  motif::apply_image_pixel_limit();
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_ERROR);  // our errors name the image instead
  CLI::App app{"motif: MotIF motion success detection with LLaVA-1.5 (C++ / LibTorch)"};
  app.require_subcommand(1);
  int threads = 0;
  app.add_option("--threads", threads, "intra-op threads (default: all cores)")->check(CLI::Range(0, motif::kMaxThreads));
  motif::cli::register_all(app);
  // The first word that is not a global option names the command; CLI11 alone would only say
  // "A subcommand is required" for a misspelt one.
  for (int i = 1; i < argc; ++i) {
    const std::string word = argv[i];
    if (word == "--threads") {
      ++i;
      continue;
    }
    if (word.empty() || word[0] == '-') continue;
    bool known = false;
    for (const auto* sub : app.get_subcommands({})) known |= sub->get_name() == word;
    if (!known) {
      std::fprintf(stderr, "error: unknown command '%s' (motif --help lists them)\n", word.c_str());
      return 2;
    }
    break;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    motif::set_thread_override(threads);
    motif::configure_threads();  // the defaults until a session applies its run's settings
    motif::cli::run_selected(app);
  } catch (const motif::ConfigError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return finish(2);
  } catch (const c10::Error& e) {
    // A LibTorch check no seam translated: its first line, without the C++ backtrace.
    std::fprintf(stderr, "error: %s\n", motif::first_line(e.what_without_backtrace()).c_str());
    return finish(1);
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "error: out of memory (a size in the input or the config is larger than this machine "
                         "can hold)\n");
    return finish(1);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return finish(1);
  }
  return finish(0);
}
