#include "serve/http_server.h"

#include <fmt/format.h>
#include <httplib.h>
#include <nlohmann/json.hpp>
#include <sys/socket.h>

#include "common/error.h"
#include "common/log.h"
#include "common/strings.h"
#include "serve/api_error.h"
#include "serve/page.h"

namespace motif::serve {

// httplib's listen backlog is compiled into Debian's library as 5: a burst of more new connections
// overflows it and the extra clients retry their SYN a second later (p99 ~1 s at 16 clients, seen
// with scripts/bench_serve.sh). listen() again on the bound socket raises it (Linux allows that).
class BacklogServer : public httplib::Server {
 public:
  void widen_backlog(int backlog) {
    if (::listen(svr_sock_, backlog) != 0) log_warn("serve: could not raise the listen backlog to {}", backlog);
  }
};

namespace {
using nlohmann::json;

void reply_json(httplib::Response& res, int status, const json& body) {
  res.status = status;
  res.set_content(body.dump(2) + "\n", "application/json");
}

void reply_error(httplib::Response& res, int status, const std::string& message) {
  reply_json(res, status, {{"error", message}, {"status", status}});
}

// Timing-independent comparison of the presented and the expected token.
bool same_token(const std::string& a, const std::string& b) {
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  for (size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i] ^ b[i % (b.empty() ? 1 : b.size())]);
  return diff == 0 && !b.empty();
}

std::string status_text(int status) {
  switch (status) {
    case 400: return "bad request";
    case 404: return "not found";
    case 405: return "method not allowed";
    case 413: return "payload too large";
    case 414: return "request URI too long";
    case 416: return "range not satisfiable";
    case 500: return "internal error";
    default: return fmt::format("HTTP status {}", status);
  }
}

constexpr int kListenBacklog = 256;

bool is_json(const httplib::Request& req) {
  const std::string type = req.get_header_value("Content-Type");
  return type.empty() || type.rfind("application/json", 0) == 0 || type.rfind("text/plain", 0) == 0;
}

}  // namespace

HttpServer::HttpServer(DetectorService& service, HttpOptions options)
    : service_(service), options_(std::move(options)), server_(std::make_unique<BacklogServer>()) {
  const int threads = options_.handler_threads;
  MOTIF_CHECK(threads > 0, "serve: --handler-threads must be positive, got {}", threads);
  server_->new_task_queue = [threads] { return new httplib::ThreadPool(static_cast<size_t>(threads)); };
  server_->set_payload_max_length(options_.max_body_bytes);
  server_->set_read_timeout(options_.read_timeout_seconds, 0);
  server_->set_write_timeout(options_.write_timeout_seconds, 0);
  server_->set_keep_alive_timeout(options_.keep_alive_seconds);
  // Headers and body go out as separate writes: with Nagle's algorithm on, the body then waits for
  // the client's delayed ACK (~40 ms a request on loopback, measured with scripts/bench_serve.sh).
  server_->set_tcp_nodelay(true);
  install_routes();
}

HttpServer::~HttpServer() = default;

void HttpServer::install_routes() {
  auto& s = *server_;
  const size_t max_body = options_.max_body_bytes;
  const std::string token = options_.token;
  // Before any body is read: the token, and bodies without a length (whose size could not be
  // limited). A Content-Length over --max-body is skipped unread by httplib, then answered 413.
  s.set_pre_routing_handler([token](const httplib::Request& req, httplib::Response& res) {
    using R = httplib::Server::HandlerResponse;
    const bool api = req.path.rfind("/v1/", 0) == 0 && req.path != "/v1/health";
    if (api && !token.empty()) {
      const std::string auth = req.get_header_value("Authorization");
      if (auth.rfind("Bearer ", 0) != 0 || !same_token(auth.substr(7), token)) {
        res.set_header("WWW-Authenticate", "Bearer");
        reply_error(res, 401, auth.empty() ? "this server needs 'Authorization: Bearer <token>' (--token)"
                                           : "the bearer token is not this server's");
        return R::Handled;
      }
    }
    if (req.method == "POST") {
      if (!req.has_header("Content-Length")) {
        reply_error(res, 411, "a POST needs a Content-Length header (chunked bodies are not accepted)");
        res.set_header("Connection", "close");
        return R::Handled;
      }
    }
    return R::Unhandled;
  });
  s.set_exception_handler([](const httplib::Request& req, httplib::Response& res, std::exception_ptr ep) {
    try {
      std::rethrow_exception(ep);
    } catch (const ApiError& e) {
      if (e.status() == 503) res.set_header("Retry-After", "1");
      reply_error(res, e.status(), e.what());
    } catch (const DataError& e) {
      reply_error(res, 400, e.what());
    } catch (const std::bad_alloc&) {
      log_warn("serve: {} {}: out of memory", req.method, req.path);
      reply_error(res, 500, "out of memory while answering this request");
    } catch (const std::exception& e) {
      log_warn("serve: {} {}: {}", req.method, req.path, first_line(e.what()));
      reply_error(res, 500, fmt::format("internal error: {}", first_line(e.what())));
    } catch (...) {
      reply_error(res, 500, "internal error");
    }
  });
  // httplib's own 4xx (bad request line, body read timeout, 404, 413) get a JSON body too.
  s.set_error_handler([max_body](const httplib::Request& req, httplib::Response& res) {
    if (!res.body.empty()) return;
    std::string message = status_text(res.status);
    if (res.status == 404) message = fmt::format("no such endpoint: {} {} (see GET /v1/info)", req.method, req.path);
    if (res.status == 413) {
      message = fmt::format("the body is {} bytes; at most {} are accepted (--max-body)",
                            req.get_header_value("Content-Length"), max_body);
    }
    if (res.status == 400) message = "bad request (malformed, or the body did not arrive in time)";
    reply_error(res, res.status, message);
  });

  s.Get("/", [](const httplib::Request&, httplib::Response& res) {
    res.set_content(std::string(kPageHtml), "text/html; charset=utf-8");
  });
  s.Get("/v1/health", [this](const httplib::Request&, httplib::Response& res) { reply_json(res, 200, service_.health()); });
  s.Get("/v1/info", [this](const httplib::Request&, httplib::Response& res) { reply_json(res, 200, service_.info()); });
  s.Post("/v1/score", [this](const httplib::Request& req, httplib::Response& res) {
    const auto& limits = service_.options().limits;
    if (req.is_multipart_form_data()) {
      FormFields fields;
      for (const auto& [name, part] : req.files) fields.emplace(name, part.content);
      reply_json(res, 200, service_.score(parse_score_form(fields, limits)));
    } else if (is_json(req)) {
      reply_json(res, 200, service_.score(parse_score_json(req.body, limits)));
    } else {
      throw ApiError(415, fmt::format("Content-Type '{}': expected application/json or multipart/form-data",
                                      req.get_header_value("Content-Type")));
    }
  });
  s.Post("/v1/rank", [this](const httplib::Request& req, httplib::Response& res) {
    if (!is_json(req)) {
      throw ApiError(415, fmt::format("Content-Type '{}': expected application/json", req.get_header_value("Content-Type")));
    }
    reply_json(res, 200, service_.rank(parse_rank_json(req.body, service_.options().limits)));
  });
}

int HttpServer::bind() {
  if (options_.port == 0) {
    const int port = server_->bind_to_any_port(options_.host);
    if (port < 0) throw ConfigError(fmt::format("serve: cannot bind {} (any port)", options_.host));
    options_.port = port;
    static_cast<BacklogServer&>(*server_).widen_backlog(kListenBacklog);
    return port;
  }
  if (!server_->bind_to_port(options_.host, options_.port)) {
    throw ConfigError(fmt::format("serve: cannot bind {}:{} (in use, or not an address of this machine)",
                                  options_.host, options_.port));
  }
  static_cast<BacklogServer&>(*server_).widen_backlog(kListenBacklog);
  return options_.port;
}

void HttpServer::run() { server_->listen_after_bind(); }

void HttpServer::stop() { server_->stop(); }

}  // namespace motif::serve
