// Drives `motif serve`'s page in headless Chromium over the DevTools protocol (CDP on
// --remote-debugging-pipe: fds 3 and 4, NUL-separated JSON; Node's standard library only).
// Uploads an image through the page's file input, types a task and motions, clicks Score, waits
// for the bars, reads the numbers back from the DOM, keeps a screenshot; picks a demo folder and
// scores it the same way; then uploads a file the server refuses and reads the page's error
// message. Prints one JSON object on stdout.
//
//   node page_driver.js --url http://127.0.0.1:PORT/ --image A.png --bad-image B.png
//        --task T --motions '["m1", "m2"]' --screenshot OUT.png [--folder DEMO_DIR]
//        [--chromium /usr/bin/chromium]
"use strict";
const {spawn} = require("child_process");
const fs = require("fs");
const os = require("os");
const path = require("path");

const args = {};
for (let i = 2; i < process.argv.length; i += 2) args[process.argv[i].replace(/^--/, "")] = process.argv[i + 1];
const chromiumPath = args.chromium || "/usr/bin/chromium";
const profile = fs.mkdtempSync(path.join(os.tmpdir(), "motif-page-"));

const browser = spawn(chromiumPath, [
  "--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--no-first-run",
  "--disable-extensions", "--remote-debugging-pipe", "--user-data-dir=" + profile, "--window-size=1100,900",
  "about:blank",
], {stdio: ["ignore", "ignore", "pipe", "pipe", "pipe"]});
let browserLog = "";
browser.stderr.on("data", (d) => { browserLog += d; });

let nextId = 1, buffer = "";
const pending = new Map(), listeners = [];
browser.stdio[4].on("data", (chunk) => {
  buffer += chunk.toString("utf8");
  let end;
  while ((end = buffer.indexOf("\0")) >= 0) {
    const message = JSON.parse(buffer.slice(0, end));
    buffer = buffer.slice(end + 1);
    if (message.id && pending.has(message.id)) {
      const {resolve, reject} = pending.get(message.id);
      pending.delete(message.id);
      if (message.error) reject(new Error(JSON.stringify(message.error))); else resolve(message.result);
    } else if (message.method) {
      for (const l of listeners) l(message);
    }
  }
});

function send(method, params = {}, sessionId) {
  const id = nextId++;
  const message = {id, method, params};
  if (sessionId) message.sessionId = sessionId;
  browser.stdio[3].write(JSON.stringify(message) + "\0");
  return new Promise((resolve, reject) => pending.set(id, {resolve, reject}));
}
function waitForEvent(method, sessionId) {
  return new Promise((resolve) => {
    const l = (m) => {
      if (m.method === method && m.sessionId === sessionId) { listeners.splice(listeners.indexOf(l), 1); resolve(m.params); }
    };
    listeners.push(l);
  });
}
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

async function main() {
  const {targetId} = await send("Target.createTarget", {url: "about:blank"});
  const {sessionId} = await send("Target.attachToTarget", {targetId, flatten: true});
  const page = (method, params) => send(method, params, sessionId);
  const evaluate = async (expression) => {
    const r = await page("Runtime.evaluate", {expression, awaitPromise: true, returnByValue: true});
    if (r.exceptionDetails) throw new Error("page script failed: " + JSON.stringify(r.exceptionDetails));
    return r.result.value;
  };
  const waitFor = async (expression, what, ms = 60000) => {
    const t0 = Date.now();
    while (Date.now() - t0 < ms) {
      if (await evaluate(expression)) return;
      await sleep(100);
    }
    throw new Error("timed out waiting for " + what);
  };
  const upload = async (file, selector = "#image-input") => {
    const {root} = await page("DOM.getDocument", {depth: 0});
    const {nodeId} = await page("DOM.querySelector", {nodeId: root.nodeId, selector});
    await page("DOM.setFileInputFiles", {files: [path.resolve(file)], nodeId});
    await waitFor("document.getElementById('input-name').textContent.includes('" + path.basename(file) + "')",
                  "the page to take " + file);
  };
  const scoreAndRead = async () => {
    await evaluate("document.getElementById('results').innerHTML = ''");
    await evaluate("document.getElementById('score-button').click()");
    await waitFor("document.querySelectorAll('#results .result').length === " + JSON.parse(args.motions).length + " && " +
                  "!document.getElementById('score-button').disabled", "the results");
    return evaluate(`Array.from(document.querySelectorAll('#results .result')).map((r) => ({
        motion: r.cells[0].textContent, p1: Number(r.dataset.p1), shown: r.querySelector('.p1').textContent,
        decision: r.querySelector('.decision').textContent, bar: r.querySelector('.fill').style.width}))`);
  };
  await page("Page.enable");
  await page("Runtime.enable");
  await page("DOM.enable");
  const loaded = waitForEvent("Page.loadEventFired", sessionId);
  await page("Page.navigate", {url: args.url});
  await loaded;
  await waitFor("!document.getElementById('info').textContent.includes('connecting')", "/v1/info");
  const info = await evaluate("document.getElementById('info').textContent");

  // Dropped onto the drop zone (as a user drags a file from a file manager) ...
  const box = await evaluate("(() => { const r = document.getElementById('drop').getBoundingClientRect(); " +
                             "return {x: r.x + r.width / 2, y: r.y + r.height / 2}; })()");
  const dragData = {items: [], files: [path.resolve(args.image)], dragOperationsMask: 1};
  for (const type of ["dragEnter", "dragOver", "drop"]) {
    await page("Input.dispatchDragEvent", {type, x: box.x, y: box.y, data: dragData});
  }
  await waitFor("document.getElementById('input-name').textContent.includes('" + path.basename(args.image) + "')",
                "the dropped image");
  const dropped = await evaluate("document.getElementById('input-name').textContent");
  // ... and chosen through the file input: the scores below come from this one.
  await upload(args.image);
  await evaluate("document.getElementById('task').value = " + JSON.stringify(args.task));
  await evaluate("document.getElementById('motions').value = " + JSON.stringify(JSON.parse(args.motions).join("\n")));
  const rows = await scoreAndRead();
  const rendered = await evaluate("document.getElementById('rendered').src.length");
  const shot = await page("Page.captureScreenshot", {format: "png"});
  fs.writeFileSync(args.screenshot, Buffer.from(shot.data, "base64"));

  let folderRows = null;
  if (args.folder) {  // a demo folder: its trajectory.json drawn on its last.png by the server
    await upload(args.folder, "#folder-input");
    folderRows = await scoreAndRead();
  }

  await upload(args["bad-image"]);
  await evaluate("document.getElementById('score-button').click()");
  await waitFor("document.getElementById('error').style.display === 'block'", "the error message");
  const error = await evaluate("document.getElementById('error').textContent");
  return {info, dropped, rows, folder_rows: folderRows, rendered_src_length: rendered, error};
}

const watchdog = setTimeout(() => { console.error("page_driver: timed out\n" + browserLog); process.exit(3); }, 150000);
// Stops the browser and removes its profile once it has exited (it writes there until then).
function finish(code) {
  clearTimeout(watchdog);
  browser.once("exit", () => {
    try { fs.rmSync(profile, {recursive: true, force: true}); } catch (_) { /* a temp dir left behind */ }
    process.exit(code);
  });
  browser.kill("SIGKILL");
}

main().then((result) => {
  console.log(JSON.stringify(result));
  finish(0);
}).catch((err) => {
  console.error("page_driver: " + err.message + "\n" + browserLog.slice(-4000));
  finish(1);
});
