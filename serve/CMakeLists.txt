# motif serve: the detector as an HTTP service (cpp-httplib) with a page. The request parsing and
# the image-header checks are torch-free (fuzzed); the queue and the detector service use the model.
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)

# The page is compiled in (no files to install, no CDN): serve/page/index.html as a string.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/page/index.html MOTIF_PAGE_HTML)
configure_file(page.h.in ${CMAKE_BINARY_DIR}/generated/serve/page.h @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS page/index.html)

set(MOTIF_SERVE_TORCH_FREE_SRCS base64.cpp image_header.cpp requests.cpp)
motif_library(motif_serve
  SRCS ${MOTIF_SERVE_TORCH_FREE_SRCS} scoring_queue.cpp detector_service.cpp http_server.cpp
  DEPS motif_eval motif_data motif_common PkgConfig::HTTPLIB fmt::fmt nlohmann_json::nlohmann_json opencv_core
       opencv_imgcodecs opencv_imgproc)
target_include_directories(motif_serve PUBLIC ${CMAKE_BINARY_DIR}/generated)
motif_torch_free(${MOTIF_SERVE_TORCH_FREE_SRCS})
