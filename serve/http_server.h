// `motif serve`'s HTTP side on cpp-httplib (Debian's libcpp-httplib-dev): the routes, the bearer
// token, the body limits and timeouts, JSON errors for every 4xx/5xx, and a stop that lets the
// requests in flight finish (SIGTERM drains).
//
//   GET  /            the page (serve/page/index.html, compiled in: no files, no CDN)
//   GET  /v1/health   {"status": "ok", ...}          (no token needed: for probes)
//   GET  /v1/info     the model, adapter, representation, question template, threads, limits
//   POST /v1/score    serve/requests.h
//   POST /v1/rank     serve/requests.h
#pragma once

#include <cstddef>
#include <memory>
#include <string>

#include "serve/detector_service.h"

namespace httplib {
class Server;
}

namespace motif::serve {

struct HttpOptions {
  std::string host = "127.0.0.1";
  int port = 8080;                        // 0: any free port (bind() returns it)
  std::string token;                      // non-empty: /v1/* except health needs "Bearer <token>"
  size_t max_body_bytes = 32u << 20;      // 413 beyond; a body without Content-Length gets 411
  int read_timeout_seconds = 10;          // a client slower than this between bytes gets 400
  int write_timeout_seconds = 10;
  int keep_alive_seconds = 5;
  int handler_threads = 8;                // connections handled at once (parsing, rendering)
};

class HttpServer {
 public:
  HttpServer(DetectorService& service, HttpOptions options);
  ~HttpServer();

  // Binds host:port; returns the port (the chosen one when port is 0). ConfigError when taken.
  int bind();
  // Serves until stop(); returns after every request in flight has been answered.
  void run();
  // Callable from any thread (the signal watcher): stop accepting, let the others finish.
  void stop();

 private:
  void install_routes();

  DetectorService& service_;
  HttpOptions options_;
  std::unique_ptr<httplib::Server> server_;
};

}  // namespace motif::serve
