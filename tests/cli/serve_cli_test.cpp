// `motif serve` end to end: the binary on a free loopback port with the hf-tiny model and the
// fixture's PEFT adapter, asked over HTTP (cpp-httplib's client, and raw sockets for clients that
// misbehave). Its answers are compared with `motif score` / `motif rank` run on the same inputs:
// equal doubles, not close ones.
#include <fmt/format.h>
#include <gmock/gmock.h>
#include <httplib.h>
#include <nlohmann/json.hpp>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "serve/base64.h"
#include "tests/support/synth_detector.h"
#include "tests/support/test_support.h"

namespace motif {
namespace {
namespace fs = std::filesystem;
using ::testing::HasSubstr;
using nlohmann::json;
using namespace std::chrono_literals;

const char* kTask = "shake the bottle";

// Synthetic demos and the fixture's adapter folder, made once per test process.
struct World : test::SynthDetector {
  json manifest;

  World() : SynthDetector("serve_cli", "--human 2 --robot 2 --seed 5") {
    manifest = json::parse(test::read_file(synth + "/manifest.json"));
  }
  static World& get() {
    static World w;
    return w;
  }
  json trajectory_of(const std::string& demo) const {
    const auto id = fs::path(demo).filename().string();
    for (const auto& e : manifest) {
      if (e.at("id") == id) return e.at("trajectory");
    }
    throw std::runtime_error("no manifest entry for " + id);
  }
};

// `motif serve ARGS --port 0 --port-file F` as a child process; killed when the test ends.
class ServeProcess {
 public:
  explicit ServeProcess(const std::string& args, const std::string& dir) : dir_(dir) {
    const std::string port_file = dir + "/port";
    fs::remove(port_file);
    const std::string command =
        fmt::format("exec {} --threads 1 serve {} --port 0 --port-file {} > {}/serve.out 2> {}/serve.err",
                    test::motif_binary(), args, port_file, dir, dir);
    pid_ = ::fork();
    if (pid_ == 0) {
      ::execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
      ::_exit(127);
    }
    const auto deadline = std::chrono::steady_clock::now() + 120s;
    while (std::chrono::steady_clock::now() < deadline) {
      const std::string text = test::read_file(port_file);
      if (!text.empty()) {
        port_ = std::stoi(text);
        return;
      }
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        throw std::runtime_error("motif serve exited early:\n" + stderr_text());
      }
      std::this_thread::sleep_for(50ms);
    }
    throw std::runtime_error("motif serve did not write its port within 120 s:\n" + stderr_text());
  }
  ~ServeProcess() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  int port() const { return port_; }
  pid_t pid() const { return pid_; }
  std::string stderr_text() const { return test::read_file(dir_ + "/serve.err"); }
  httplib::Client client() const {
    httplib::Client c("127.0.0.1", port_);
    c.set_read_timeout(120, 0);
    c.set_connection_timeout(10, 0);
    return c;
  }
  // Waits for the process to exit (SIGTERM sent by the test); its exit code, -1 on timeout.
  int wait_exit(std::chrono::seconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      std::this_thread::sleep_for(20ms);
    }
    return -1;
  }

 private:
  std::string dir_;
  pid_t pid_ = -1;
  int port_ = 0;
};

// The served model, shared by the tests that need no special flags.
struct Served {
  std::string dir = test::temp_dir("serve_cli_server");
  ServeProcess process{World::get().detector_args(), dir};
  static Served& get() {
    static Served s;
    return s;
  }
};

json post_json(const ServeProcess& p, const std::string& path, const json& body, int expected_status = 200) {
  auto c = p.client();
  const auto res = c.Post(path.c_str(), body.dump(), "application/json");
  if (!res) throw std::runtime_error(fmt::format("POST {}: no answer ({})", path, httplib::to_string(res.error())));
  EXPECT_EQ(res->status, expected_status) << res->body;
  EXPECT_EQ(res->get_header_value("Content-Type"), "application/json");
  return json::parse(res->body);
}

json motif_json(const std::string& args, const std::string& dir) {
  const auto out = dir + "/motif.json";
  std::string log;
  const int rc =
      test::run_command(fmt::format("{{ {} --threads 1 {} > {} 2> {}/motif.err; }}", test::motif_binary(), args, out, dir), &log);
  EXPECT_EQ(rc, 0) << test::read_file(dir + "/motif.err");
  return json::parse(test::read_file(out));
}

std::string motion_flags(const std::vector<std::string>& motions) {
  std::string s;
  for (const auto& m : motions) s += fmt::format(" --motion \"{}\"", m);
  return s;
}

void expect_same_results(const json& served, const json& scored) {
  ASSERT_EQ(served.at("results").size(), scored.at("results").size());
  for (size_t i = 0; i < scored["results"].size(); ++i) {
    const auto &a = served["results"][i], &b = scored["results"][i];
    EXPECT_EQ(a.at("motion"), b.at("motion"));
    EXPECT_EQ(a.at("p1").get<double>(), b.at("p1").get<double>()) << b.at("motion");
    EXPECT_EQ(a.at("logit_diff").get<double>(), b.at("logit_diff").get<double>()) << b.at("motion");
    EXPECT_EQ(a.at("decision"), b.at("decision"));
  }
}

// Raw TCP for clients cpp-httplib's client would not be: no Content-Length, stalling mid-body.
struct RawClient {
  int fd = -1;
  explicit RawClient(int port) {
    fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) throw std::runtime_error("connect failed");
    timeval tv{15, 0};
    ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  }
  ~RawClient() { ::close(fd); }
  void send(const std::string& s) const { ASSERT_EQ(::send(fd, s.data(), s.size(), MSG_NOSIGNAL), static_cast<ssize_t>(s.size())); }
  std::string receive_all() const {
    std::string out;
    char buf[4096];
    for (ssize_t n; (n = ::recv(fd, buf, sizeof buf, 0)) > 0;) out.append(buf, static_cast<size_t>(n));
    return out;
  }
};

struct ServeCli : ::testing::Test {
  World& w = World::get();
  std::string dir = test::temp_dir("serve_cli_case");
};

TEST_F(ServeCli, HealthAndInfoDescribeTheDetector) {
  auto& s = Served::get();
  auto c = s.process.client();
  const auto health = c.Get("/v1/health");
  ASSERT_TRUE(health);
  EXPECT_EQ(json::parse(health->body).at("status"), "ok");
  const auto info = json::parse(c.Get("/v1/info")->body);
  EXPECT_EQ(info.at("model"), "peft");
  EXPECT_EQ(info.at("representation"), "traj");
  EXPECT_EQ(info.at("image_size"), 28);
  EXPECT_THAT(info.at("question_template").get<std::string>(), HasSubstr("<TASK>"));
  EXPECT_THAT(info.at("question_template").get<std::string>(), HasSubstr("<MOTION>"));
  EXPECT_EQ(info.at("threads"), 1);
  EXPECT_EQ(info.at("limits").at("max_descriptions"), 256);
  const auto page = c.Get("/");
  ASSERT_TRUE(page);
  EXPECT_THAT(page->get_header_value("Content-Type"), HasSubstr("text/html"));
  EXPECT_THAT(page->body, HasSubstr("id=\"score-button\""));
  EXPECT_EQ(page->body.find("http://"), std::string::npos) << "the page must not load anything from elsewhere";
  EXPECT_EQ(page->body.find("https://"), std::string::npos) << "the page must not load anything from elsewhere";
}

TEST_F(ServeCli, ScoreEqualsMotifScoreBitForBitFromJsonFormAndTrajectory) {
  auto& s = Served::get();
  const std::vector<std::string> motions = {"move up and down 3 times", "move to the left", "make a circle"};
  const std::string image = w.demos[0] + "/last.png";
  const auto expected = motif_json(
      fmt::format("score {} --image {} --task \"{}\" {} --json", w.detector_args(), image, kTask, motion_flags(motions)), dir);
  const auto served = post_json(s.process, "/v1/score",
                                {{"task", kTask}, {"motions", motions}, {"image", serve::base64_encode(test::read_file(image))}});
  expect_same_results(served, expected);
  EXPECT_EQ(served.at("input_kind"), "image");
  EXPECT_EQ(served.at("image_size"), expected.at("image_size"));

  // The same as a multipart upload.
  httplib::MultipartFormDataItems form = {{"task", kTask, "", ""}, {"image", test::read_file(image), "last.png", "image/png"}};
  for (const auto& m : motions) form.push_back({"motion", m, "", ""});
  auto c = s.process.client();
  const auto res = c.Post("/v1/score", form);
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200) << res->body;
  expect_same_results(json::parse(res->body), expected);

  // A last frame and its trajectory, drawn by the server, equal `motif score --demo`.
  const auto demo_expected = motif_json(
      fmt::format("score {} --demo {} --task \"{}\" {} --json", w.detector_args(), w.demos[1], kTask, motion_flags(motions)),
      dir);
  const auto drawn = post_json(s.process, "/v1/score",
                               {{"task", kTask},
                                {"motions", motions},
                                {"trajectory", w.trajectory_of(w.demos[1])},
                                {"last_frame", serve::base64_encode(test::read_file(w.demos[1] + "/last.png"))},
                                {"return_image", true}});
  expect_same_results(drawn, demo_expected);
  EXPECT_EQ(drawn.at("representation"), "traj");
  const std::string png = serve::base64_decode(drawn.at("image_png").get<std::string>(), "image_png");
  EXPECT_EQ(png.substr(1, 3), "PNG");
}

// Five requests sent at once: by default each runs alone (bit for bit `motif score`); with
// --batch-rows they are batched into shared forward passes, within the shared-prefix tolerance;
// with --batch-rows and --batch-invariant, bit for bit `motif score --batch-invariant` (the two
// requests with the same texts share a pass, the others run in passes of their own shapes).
TEST_F(ServeCli, ConcurrentRequestsRunAloneOrBatchedBitForBitOrBatchedWithinTolerance) {
  struct Case {
    std::string demo, task;
    std::vector<std::string> motions;
    json expected, expected_invariant;
  };
  std::vector<Case> cases = {{w.demos[0], kTask, {"move up", "move down"}, {}},
                             {w.demos[1], "wipe the table", {"move left and right 2 times"}, {}},
                             {w.demos[2], "brush the hair", {"move down", "make a circle", "move right", "stay"}, {}},
                             {w.demos[3], kTask, {"move up"}, {}},
                             {w.demos[1], kTask, {"move up", "move down"}, {}}};
  for (auto& k : cases) {
    const auto command = fmt::format("score {} --image {}/last.png --task \"{}\" {} --json", w.detector_args(), k.demo,
                                     k.task, motion_flags(k.motions));
    k.expected = motif_json(command, dir);
    k.expected_invariant = motif_json(command + " --batch-invariant", dir);
  }
  auto send_all = [&](const ServeProcess& p) {
    std::vector<json> served(cases.size());
    std::vector<std::thread> threads;
    for (size_t i = 0; i < cases.size(); ++i) {
      threads.emplace_back([&, i] {
        served[i] = post_json(p, "/v1/score",
                              {{"task", cases[i].task}, {"motions", cases[i].motions},
                               {"image", serve::base64_encode(test::read_file(cases[i].demo + "/last.png"))}});
      });
    }
    for (auto& t : threads) t.join();
    return served;
  };
  const auto alone = send_all(Served::get().process);
  for (size_t i = 0; i < cases.size(); ++i) {
    expect_same_results(alone[i], cases[i].expected);
    EXPECT_EQ(alone[i].at("batch").at("jobs"), 1);
  }
  ServeProcess batching(w.detector_args() + " --batch-rows 64 --batch-wait-ms 300", dir);
  const auto batched = send_all(batching);
  int64_t largest_batch = 0;
  for (size_t i = 0; i < cases.size(); ++i) {
    const auto& want = cases[i].expected.at("results");
    ASSERT_EQ(batched[i].at("results").size(), want.size());
    for (size_t k = 0; k < want.size(); ++k) {
      EXPECT_NEAR(batched[i]["results"][k].at("p1").get<double>(), want[k].at("p1").get<double>(), 1e-5);
      EXPECT_NEAR(batched[i]["results"][k].at("logit_diff").get<double>(), want[k].at("logit_diff").get<double>(), 1e-5);
    }
    largest_batch = std::max(largest_batch, batched[i].at("batch").at("jobs").get<int64_t>());
  }
  EXPECT_GT(largest_batch, 1) << "five requests sent at once within the 300 ms batch wait were never batched";

  ServeProcess invariant(w.detector_args() + " --batch-rows 64 --batch-wait-ms 300 --batch-invariant", dir);
  const auto info = json::parse(invariant.client().Get("/v1/info")->body);
  EXPECT_EQ(info.at("batching").at("batch_invariant_products"), true);
  EXPECT_EQ(info.at("batching").at("exact"), true);
  auto passes = [&] { return json::parse(invariant.client().Get("/v1/health")->body).at("forward_passes").get<int64_t>(); };
  const int64_t passes_before = passes();
  const auto exact = send_all(invariant);
  largest_batch = 0;
  for (size_t i = 0; i < cases.size(); ++i) {
    expect_same_results(exact[i], cases[i].expected_invariant);
    largest_batch = std::max(largest_batch, exact[i].at("batch").at("jobs").get<int64_t>());
  }
  EXPECT_GT(largest_batch, 1) << "never batched with --batch-invariant";
  EXPECT_LT(passes() - passes_before, static_cast<int64_t>(cases.size()))
      << "the two requests of the same texts should share a forward pass";
}

TEST_F(ServeCli, RankEqualsMotifRank) {
  auto& s = Served::get();
  const std::string motion = "move up and down 3 times";
  const std::string folder = dir + "/images";
  fs::create_directories(folder);
  json candidates = json::array();
  for (size_t i = 0; i < w.demos.size(); ++i) {
    const auto name = fmt::format("demo{}.png", i);
    fs::copy_file(w.demos[i] + "/last.png", folder + "/" + name);
    candidates.push_back({{"name", name}, {"image", serve::base64_encode(test::read_file(folder + "/" + name))}});
  }
  std::string log;
  ASSERT_EQ(test::run_command(fmt::format("{} --threads 1 rank {} --task \"{}\" --motion \"{}\" --demos {} --out {}/rank.csv",
                                          test::motif_binary(), w.detector_args(), kTask, motion, folder, dir),
                              &log),
            0)
      << log;
  std::istringstream csv(test::read_file(dir + "/rank.csv"));
  std::string line;
  std::getline(csv, line);  // header
  const auto served = post_json(s.process, "/v1/rank", {{"task", kTask}, {"motion", motion}, {"candidates", candidates}});
  const auto& ranking = served.at("ranking");
  ASSERT_EQ(ranking.size(), w.demos.size());
  for (size_t i = 0; std::getline(csv, line); ++i) {
    std::vector<std::string> cells;
    std::stringstream cs(line);
    for (std::string cell; std::getline(cs, cell, ',');) cells.push_back(cell);
    ASSERT_GE(cells.size(), 4u);
    EXPECT_EQ(ranking[i].at("name"), cells[1]);
    EXPECT_EQ(ranking[i].at("p1").get<double>(), std::stod(cells[2])) << cells[1];
    EXPECT_EQ(ranking[i].at("logit_diff").get<double>(), std::stod(cells[3])) << cells[1];
  }
  const auto top = post_json(s.process, "/v1/rank", {{"task", kTask}, {"motion", motion}, {"candidates", candidates}, {"top", 1}});
  EXPECT_EQ(top.at("ranking").size(), 1u);
}

// A PNG signature and IHDR claiming 60000 x 60000 pixels: a decompression bomb's head.
std::string bomb_png() {
  std::string b("\x89PNG\r\n\x1a\n\0\0\0\x0dIHDR\0\0\xea\x60\0\0\xea\x60\x08\x02\0\0\0", 29);
  return b + std::string(64, '\0');
}

TEST_F(ServeCli, HostileRequestsGetJsonErrorsAndTheServerStaysUp) {
  ServeProcess p(w.detector_args() + " --max-body 1MiB --read-timeout 1", dir);
  const std::string png = test::read_file(w.demos[0] + "/last.png");
  const json good = {{"task", kTask}, {"motion", "move up"}, {"image", serve::base64_encode(png)}};
  auto expect_error = [&](const json& body, int status, const std::string& words) {
    const auto j = post_json(p, "/v1/score", body, status);
    EXPECT_EQ(j.at("status"), status);
    EXPECT_THAT(j.at("error").get<std::string>(), HasSubstr(words));
  };
  json b = good;
  b["image"] = serve::base64_encode(bomb_png());
  expect_error(b, 413, "60000 x 60000 pixels is over the limit");
  b["image"] = serve::base64_encode("these bytes are no image at all");
  expect_error(b, 400, "not a PNG or JPEG");
  b = good;
  b.erase("task");
  expect_error(b, 400, "'task' is missing");
  b = good;
  b.erase("motion");
  b["motions"] = std::vector<std::string>(10000, "m");
  expect_error(b, 413, "10000 motion descriptions");
  b = good;
  b["image"] = serve::base64_encode(png.substr(0, png.size() / 2));  // a truncated PNG: the header is fine
  expect_error(b, 400, "could not be decoded");

  auto c = p.client();
  auto res = c.Post("/v1/score", "{\"task\": ", "application/json");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 400);
  EXPECT_THAT(json::parse(res->body).at("error").get<std::string>(), HasSubstr("not valid JSON"));
  res = c.Post("/v1/score", std::string(2u << 20, 'x'), "application/json");  // 2 MiB > --max-body 1MiB
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 413);
  EXPECT_THAT(json::parse(res->body).at("error").get<std::string>(), HasSubstr("--max-body"));
  auto fresh = p.client();  // the 413 left the last connection with an unread body
  res = fresh.Post("/v1/score", "task=x", "application/x-www-form-urlencoded");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 415);
  res = fresh.Get("/v1/nothing");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 404);
  EXPECT_THAT(json::parse(res->body).at("error").get<std::string>(), HasSubstr("no such endpoint"));

  {  // A POST without Content-Length.
    RawClient raw(p.port());
    raw.send("POST /v1/score HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: chunked\r\n\r\n5\r\nhello\r\n0\r\n\r\n");
    const auto answer = raw.receive_all();
    EXPECT_THAT(answer, HasSubstr("411"));
    EXPECT_THAT(answer, HasSubstr("Content-Length"));
  }
  {  // A client that stops sending halfway through its body: a 400 once --read-timeout passes.
    RawClient raw(p.port());
    const auto t0 = std::chrono::steady_clock::now();
    raw.send("POST /v1/score HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: 100\r\n\r\n{\"task\"");
    const auto answer = raw.receive_all();
    const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_THAT(answer, HasSubstr("400"));
    EXPECT_THAT(answer, HasSubstr("\"error\""));
    EXPECT_LT(waited, 10.0);
  }
  // After all that, a good request is still answered.
  const auto ok = post_json(p, "/v1/score", good);
  EXPECT_EQ(ok.at("results").size(), 1u);
}

TEST_F(ServeCli, ATokenIsRequiredWhenGivenAndOpenHostsAreWarnedAbout) {
  std::ofstream(dir + "/token") << "s3cret-token\n";
  ServeProcess p(w.detector_args() + " --host 0.0.0.0 --token-file " + dir + "/token", dir);
  EXPECT_THAT(p.stderr_text(), HasSubstr("reachable from other machines"));
  auto c = p.client();
  auto res = c.Get("/v1/info");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 401);
  EXPECT_THAT(json::parse(res->body).at("error").get<std::string>(), HasSubstr("Authorization: Bearer"));
  res = c.Get("/v1/info", {{"Authorization", "Bearer wrong"}});
  EXPECT_EQ(res->status, 401);
  res = c.Get("/v1/health");
  EXPECT_EQ(res->status, 200) << "health stays open for probes";
  res = c.Get("/v1/info", {{"Authorization", "Bearer s3cret-token"}});
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
  EXPECT_EQ(json::parse(res->body).at("token_required"), true);
}

TEST_F(ServeCli, SigtermAnswersTheRequestsInFlightAndExitsZero) {
  // A long batch wait keeps the request queued when SIGTERM arrives.
  ServeProcess p(w.detector_args() + " --batch-wait-ms 1500", dir);
  json answer;
  std::thread client([&] {
    answer = post_json(p, "/v1/score", {{"task", kTask}, {"motion", "move up"},
                                        {"image", serve::base64_encode(test::read_file(w.demos[0] + "/last.png"))}});
  });
  std::this_thread::sleep_for(400ms);
  ASSERT_EQ(::kill(p.pid(), SIGTERM), 0);
  client.join();
  EXPECT_EQ(answer.at("results").size(), 1u);
  EXPECT_EQ(p.wait_exit(60s), 0) << p.stderr_text();
  EXPECT_THAT(p.stderr_text(), HasSubstr("finishing the requests in flight"));
  // Nothing listens any more.
  httplib::Client gone("127.0.0.1", p.port());
  gone.set_connection_timeout(2, 0);
  EXPECT_FALSE(gone.Get("/v1/health"));
}

// The page in a real browser: headless Chromium driven over CDP by tests/serve/page_driver.js
// uploads an image, scores three motions, and the numbers in the DOM are `motif score`'s; a picked
// demo folder scores as `motif score --demo`; a file the server refuses shows its error in words.
// The screenshot is kept in BUILD/test-artifacts/.
TEST_F(ServeCli, ThePageScoresAnUploadInHeadlessChromium) {
  auto& s = Served::get();
  const std::vector<std::string> motions = {"move up and down 3 times", "move to the left", "make a circle"};
  const std::string image = w.demos[2] + "/last.png";
  const auto expected = motif_json(
      fmt::format("score {} --image {} --task \"{}\" {} --json", w.detector_args(), image, kTask, motion_flags(motions)), dir);
  const std::string bomb = dir + "/bomb.png";
  std::ofstream(bomb, std::ios::binary) << bomb_png();
  // A stand-alone demo folder (frames/, last.png, trajectory.json), as a user would pick it.
  const std::string folder = dir + "/demo-folder";
  fs::copy(w.demos[3], folder, fs::copy_options::recursive);
  std::ofstream(folder + "/trajectory.json") << w.trajectory_of(w.demos[3]).dump();
  const auto folder_expected = motif_json(
      fmt::format("score {} --demo {} --task \"{}\" {} --json", w.detector_args(), folder, kTask, motion_flags(motions)), dir);
  const std::string artifacts = test::build_dir() + "/test-artifacts";
  fs::create_directories(artifacts);
  const std::string screenshot = artifacts + "/serve-page.png";
  fs::remove(screenshot);
  const std::string out = dir + "/driver.json";
  std::string log;
  const int rc = test::run_command(
      fmt::format("{{ node {}/tests/serve/page_driver.js --url http://127.0.0.1:{}/ --image {} --bad-image {} --task '{}' "
                  "--motions '{}' --screenshot {} --folder {} > {}; }}",
                  test::repo_root(), s.process.port(), image, bomb, kTask, json(motions).dump(), screenshot, folder, out),
      &log);
  ASSERT_EQ(rc, 0) << log;
  const auto page = json::parse(test::read_file(out));
  EXPECT_THAT(page.at("info").get<std::string>(), HasSubstr("traj at 28 px"));
  EXPECT_EQ(page.at("dropped"), "image: last.png") << "a file dropped on the page is taken";
  ASSERT_EQ(page.at("rows").size(), motions.size());
  for (size_t i = 0; i < motions.size(); ++i) {
    const auto& row = page["rows"][i];
    const auto& want = expected["results"][i];
    EXPECT_EQ(row.at("motion"), motions[i]);
    EXPECT_EQ(row.at("p1").get<double>(), want.at("p1").get<double>()) << motions[i];
    EXPECT_EQ(row.at("shown"), fmt::format("{:.4f}", want.at("p1").get<double>()));
    EXPECT_EQ(row.at("decision").get<std::string>().substr(0, 1), want.at("decision").get<int>() == 1 ? "1" : "0");
  }
  ASSERT_EQ(page.at("folder_rows").size(), motions.size());
  for (size_t i = 0; i < motions.size(); ++i) {
    EXPECT_EQ(page["folder_rows"][i].at("p1").get<double>(), folder_expected["results"][i].at("p1").get<double>())
        << "demo folder, " << motions[i];
  }
  EXPECT_GT(page.at("rendered_src_length").get<int>(), 100) << "the rendered representation is not shown";
  EXPECT_THAT(page.at("error").get<std::string>(), HasSubstr("(413)"));
  EXPECT_THAT(page.at("error").get<std::string>(), HasSubstr("over the limit"));
  EXPECT_GT(fs::file_size(screenshot), 1000u);
}

}  // namespace
}  // namespace motif
