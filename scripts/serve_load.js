// Load test for `motif serve` (Node's standard library only): C concurrent clients, each sending
// R /v1/score requests back to back over a kept-alive connection; prints one JSON line with the
// requests/s and the p50/p90/p99/max latency (ms), and the batches the server formed.
//   node scripts/serve_load.js --port P --image FILE --clients C --requests R [--motions 1] [--token T]
"use strict";
const fs = require("fs");
const http = require("http");

const args = {clients: "4", requests: "20", motions: "1", host: "127.0.0.1"};
for (let i = 2; i < process.argv.length; i += 2) args[process.argv[i].replace(/^--/, "")] = process.argv[i + 1];
const clients = Number(args.clients), perClient = Number(args.requests), motionCount = Number(args.motions);
const motions = Array.from({length: motionCount}, (_, i) => ["move up and down", "move to the left",
    "make a circle", "move down", "stay still"][i % 5] + (i >= 5 ? " " + i : ""));
const body = JSON.stringify({task: "shake the bottle", motions, image: fs.readFileSync(args.image).toString("base64")});
const headers = {"Content-Type": "application/json", "Content-Length": Buffer.byteLength(body)};
if (args.token) headers.Authorization = "Bearer " + args.token;
const agent = new http.Agent({keepAlive: true, maxSockets: clients});

function once() {
  return new Promise((resolve, reject) => {
    const t0 = process.hrtime.bigint();
    const req = http.request({host: args.host, port: Number(args.port), path: "/v1/score", method: "POST", headers, agent},
      (res) => {
        let text = "";
        res.on("data", (d) => { text += d; });
        res.on("end", () => {
          const ms = Number(process.hrtime.bigint() - t0) / 1e6;
          if (res.statusCode !== 200) return reject(new Error("HTTP " + res.statusCode + ": " + text));
          resolve({ms, jobs: JSON.parse(text).batch.jobs});
        });
      });
    req.on("error", reject);
    req.end(body);
  });
}

async function client(latencies, batchJobs) {
  for (let i = 0; i < perClient; ++i) {
    const r = await once();
    latencies.push(r.ms);
    batchJobs.push(r.jobs);
  }
}

(async () => {
  await once();  // warm-up: the first request pays one-time costs
  const latencies = [], batchJobs = [];
  const t0 = process.hrtime.bigint();
  await Promise.all(Array.from({length: clients}, () => client(latencies, batchJobs)));
  const seconds = Number(process.hrtime.bigint() - t0) / 1e9;
  latencies.sort((a, b) => a - b);
  const q = (p) => latencies[Math.min(latencies.length - 1, Math.floor(p * latencies.length))];
  console.log(JSON.stringify({
    clients, requests: latencies.length, motions_per_request: motionCount, seconds,
    requests_per_second: latencies.length / seconds, p50_ms: q(0.5), p90_ms: q(0.9), p99_ms: q(0.99),
    max_ms: latencies[latencies.length - 1],
    mean_batch_jobs: batchJobs.reduce((a, b) => a + b, 0) / batchJobs.length,
  }));
  agent.destroy();
})().catch((e) => { console.error("serve_load: " + e.message); process.exit(1); });
