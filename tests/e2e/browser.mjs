// End-to-end test of the web build in headless Chromium (playwright-core, Debian's chromium).
// Run by scripts/test after `trunk build`: node tests/e2e/browser.mjs dist
// Checks that the app renders (not a blank canvas), that a key press nudges the stick, that
// the lab cart's rig, its real run, a fit, a saved model judged on the other half and the
// replay work (screenshots of each view in target/e2e/), that a URL with a preset loads it,
// that the window saves as a PNG download, and that the console shows no errors; prints
// timings and the wasm's sizes.
import { spawn } from 'node:child_process';
import http from 'node:http';
import { mkdirSync, readFileSync, readdirSync } from 'node:fs';
import { join } from 'node:path';
import { framesPerSecond, launch } from './chromium.mjs';
import { brotliCompressSync, constants as zlibConstants, gzipSync } from 'node:zlib';

const dist = process.argv[2] || 'dist';
// Where the screenshots of the views go.
const shotsDir = process.env.E2E_SHOTS || join('target', 'e2e');
// playwright-core lives in .tools (installed by scripts/test); PLAYWRIGHT_CORE points at it.
const { chromium } = await import(process.env.PLAYWRIGHT_CORE || 'playwright-core');
const port = 18000 + Math.floor(Math.random() * 1000);
const server = spawn('python3', ['-m', 'http.server', String(port), '--bind', '127.0.0.1', '--directory', dist], { stdio: 'ignore' });
const base = `http://127.0.0.1:${port}/`;
// The web build's wasm, for its raw, gzip -9 and brotli (quality 11) sizes: the app's, which
// the first frame waits for, and the diagnosis worker's, fetched when a diagnosis starts.
const wasmOf = (name) => {
  const file = readdirSync(dist).find((f) => f.startsWith(name) && f.endsWith('.wasm'));
  if (!file) throw new Error(`no ${name} wasm in ${dist}`);
  return readFileSync(join(dist, file));
};
const wasmBytes = wasmOf('pendulab-app');
const workerWasmBytes = wasmOf('pendulab-worker');

function fail(message) {
  console.error(`FAIL: ${message}`);
  process.exitCode = 1;
}

async function waitForServer() {
  for (let i = 0; i < 100; i++) {
    const ok = await new Promise((resolve) => {
      http.get(base, (res) => { res.resume(); resolve(res.statusCode === 200); }).on('error', () => resolve(false));
    });
    if (ok) return;
    await new Promise((r) => setTimeout(r, 100));
  }
  throw new Error('the static server did not start');
}

const browser = await (async () => {
  await waitForServer();
  return launch(chromium);
})();

try {
  const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
  const errors = [];
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  page.on('pageerror', (e) => errors.push(String(e)));
  const state = async () => JSON.parse(await page.evaluate(() => window.wasmBindings.pendulab_state()));

  const started = Date.now();
  await page.goto(base);
  await page.waitForFunction(() => window.wasmBindings && window.wasmBindings.pendulab_state
    && window.wasmBindings.pendulab_state() !== 'null', null, { timeout: 60000 });
  const firstFrameMs = Date.now() - started;

  // Frames per second with the simulation running, traces filling and the locus live.
  await page.waitForTimeout(1000);
  const fps = await framesPerSecond(page);

  // Rendered, not blank: a page of text, plots and the cart compresses far worse than a
  // uniform canvas (about 5 KB at this size).
  const shot = await page.screenshot();
  if (shot.length < 30000) fail(`the canvas looks blank (${shot.length} bytes of PNG)`);

  // The app's own CPU time per frame (eframe's measure of the update, without the painting):
  // sampled over 3 s while it runs, to tell the app's cost from software rendering's.
  const updateMs = [];
  for (let k = 0; k < 15; k++) {
    const u = (await state()).update_ms;
    if (typeof u === 'number') updateMs.push(u);
    await page.waitForTimeout(200);
  }
  updateMs.sort((a, b) => a - b);
  const updateMedianMs = updateMs.length ? updateMs[Math.floor(updateMs.length / 2)] : null;

  // The same with the traces full (60 s of simulation run at once), as the goal states it.
  await page.evaluate(() => window.wasmBindings.pendulab_run_secs(60));
  await page.waitForTimeout(500);
  const fpsFullTraces = await framesPerSecond(page);
  const full = await state();
  if (!(full.time_secs > 60)) fail(`the run did not reach 60 s: ${JSON.stringify(full)}`);

  // File → Save window (PNG): eframe's screenshot of the canvas arrives as a download, a PNG
  // of the canvas's size that is not blank.
  const [download] = await Promise.all([
    page.waitForEvent('download', { timeout: 30000 }),
    page.evaluate(() => window.wasmBindings.pendulab_save_window_png()),
  ]);
  const png = readFileSync(await download.path());
  const signature = png.subarray(0, 8).toString('hex');
  if (signature !== '89504e470d0a1a0a') fail(`the saved window is not a PNG (${signature})`);
  const pngWidth = png.readUInt32BE(16);
  const pngHeight = png.readUInt32BE(20);
  if (pngWidth !== 1280 || pngHeight !== 800) fail(`the saved window is ${pngWidth} x ${pngHeight}, not 1280 x 800`);
  if (png.length < 30000) fail(`the saved window looks blank (${png.length} bytes)`);
  if (download.suggestedFilename() !== 'pendulab-window.png') fail(`saved as ${download.suggestedFilename()}`);

  // Keyboard: Space pauses, the right arrow nudges the stick by +0.15 rad/s. The canvas takes
  // the focus directly (a click could land on a widget and press it); each check polls the
  // app's state for a few seconds, since a frame in software rendering takes 100 to 300 ms.
  const waitForState = async (predicate, timeoutMs) => {
    const deadline = Date.now() + timeoutMs;
    for (;;) {
      const s = await state();
      if (predicate(s) || Date.now() > deadline) return s;
      await page.waitForTimeout(100);
    }
  };
  const before = await state();
  if (!before.playing) fail('the app did not start playing');
  await page.focus('#the_canvas_id');
  await page.keyboard.press('Space');
  const paused = await waitForState((s) => !s.playing, 5000);
  if (paused.playing) fail('Space did not pause');
  await page.keyboard.press('ArrowRight');
  const nudged = await waitForState(
    (s) => s.angular_velocity_rad_per_s - paused.angular_velocity_rad_per_s > 0.1, 5000);
  const kick = nudged.angular_velocity_rad_per_s - paused.angular_velocity_rad_per_s;
  if (!(kick > 0.1)) fail(`the arrow key did not nudge the stick (change ${kick} rad/s)`);

  // The measurement workspace diagnoses a mystery cart over frames: the frame intervals
  // before and while it runs are reported (not asserted: software rendering sets the pace).
  const intervals = (ms) => page.evaluate((ms) => new Promise((resolve) => {
    const gaps = [];
    let last = performance.now();
    const start = last;
    function tick(now) { gaps.push(now - last); last = now; if (now - start < ms) requestAnimationFrame(tick); else resolve(gaps); }
    requestAnimationFrame(tick);
  }), ms);
  const summary = (gaps) => {
    const sorted = [...gaps].sort((a, b) => a - b);
    return { frames: gaps.length, median_ms: sorted[Math.floor(sorted.length / 2)], max_ms: sorted[sorted.length - 1] };
  };
  const idle = summary(await intervals(2000));
  // As a user does: the workspace opens (its diagnosis workers start loading), a record is
  // loaded and its figures drawn, then Diagnose. The time is the diagnosis's, from the button
  // to the verdict.
  const openedAt = Date.now();
  await page.evaluate(() => window.wasmBindings.pendulab_measure('open'));
  const workspaceOpen = await waitForState((s) => s.diagnosis_helpers_ready >= 1, 30000);
  const helpersReadyMs = Date.now() - openedAt;
  if (!(workspaceOpen.diagnosis_helpers_ready >= 1)) fail(`no diagnosis worker loaded: ${JSON.stringify(workspaceOpen)}`);
  await page.evaluate(() => window.wasmBindings.pendulab_load_mystery(12));
  const loaded = await waitForState((s) => !s.measure_pending, 30000);
  if (loaded.measure_pending) fail(`the mystery cart's figures did not finish: ${JSON.stringify(loaded)}`);
  const framesBefore = loaded.frames_drawn;
  const diagnoseStarted = Date.now();
  await page.evaluate(() => window.wasmBindings.pendulab_measure('diagnose'));
  const during = [];
  const updateDiagnosingMs = [];
  let diagnosed = await state();
  while (Date.now() - diagnoseStarted < 180000) {
    during.push(...await intervals(1000));
    diagnosed = await state();
    if (!diagnosed.measure_busy) break;
    if (typeof diagnosed.update_ms === 'number') updateDiagnosingMs.push(diagnosed.update_ms);
  }
  const diagnoseMs = Date.now() - diagnoseStarted;
  // The app's own frames over the diagnosis (drawn only as often as it needs while the
  // workers fit: src/app/mod.rs, HELPERS_FRAME_SECS).
  const framesDrawnDiagnosing = diagnosed.frames_drawn - framesBefore;
  if (diagnosed.measure_busy) fail('the diagnosis did not finish in 180 s');
  if (diagnosed.workspace !== 'Measurement' || !diagnosed.measure_source.startsWith('mystery cart')) {
    fail(`the workspace did not open the mystery cart: ${JSON.stringify(diagnosed)}`);
  }
  if (!diagnosed.measure_fits || !(diagnosed.measure_fits.fit_x > 50)) fail(`no fit shown: ${JSON.stringify(diagnosed)}`);
  // The candidates were fitted in the diagnosis's workers, off the page's thread.
  if (!(diagnosed.diagnosis_helpers >= 1)) fail(`no diagnosis worker started: ${JSON.stringify(diagnosed)}`);
  // And the diagnosis is the native one: the verdict and the candidates' ranking and fits of
  // the bundled carts' reference (tests/diagnosis_reference.rs), within its 0.1 point.
  const reference = JSON.parse(readFileSync('tests/reference/diagnoses.json', 'utf8'))['12'];
  const candidates = diagnosed.diagnosis_candidates || [];
  const differs = candidates.length !== reference.candidates.length || candidates.some(([id, fits], k) => {
    const [refId, refFits] = reference.candidates[k];
    return id !== refId || fits.some((f, j) => !(Math.abs(f - refFits[j]) <= 0.1));
  });
  if (diagnosed.verdict !== reference.verdict || differs) {
    fail(`the browser's diagnosis is not the native one: ${JSON.stringify(diagnosed.verdict)} ${JSON.stringify(candidates)} against ${JSON.stringify(reference)}`);
  }
  const diagnosing = summary(during);
  // The diagnosis at a glance, above the figures, in view at 1280 x 800.
  mkdirSync(shotsDir, { recursive: true });
  await page.waitForTimeout(400);
  const diagnosisShot = (await page.screenshot({ path: join(shotsDir, 'diagnosis.png') })).length;
  // The app's own CPU per frame while it diagnoses (its share of the frame interval; the
  // rest is the software renderer): the work a frame takes is bounded by its budget (8 to
  // 24 ms, from the idle time of the frame before: `frame_budget::frame_budget_secs`).
  const diagnosingUpdate = updateDiagnosingMs.length ? summary(updateDiagnosingMs) : null;
  // And the longest of them over every frame of the diagnosis (the app keeps it).
  const longestDiagnosingUpdateMs = diagnosed.longest_working_update_ms;
  // The slowest of them, each with the time its work's steps took and what they were doing.
  const slowestDiagnosingUpdates = diagnosed.slowest_working_updates;

  // The closed-loop and diagnose bench workloads in wasm, for the ratio to native.
  const wasmClosedLoopMs = await page.evaluate(() => window.wasmBindings.pendulab_bench_closed_loop(5));
  const wasmDiagnoseMs = await page.evaluate(() => window.wasmBindings.pendulab_bench_diagnose());
  if (!(wasmClosedLoopMs > 0) || !(wasmDiagnoseMs > 0)) fail(`wasm benches failed: ${wasmClosedLoopMs}, ${wasmDiagnoseMs}`);

  // A real rig in the browser: the Rig panel on the lab cart, its bundled 1 kHz run opened,
  // fitted on its first half, the model saved (a download) and loaded back against the
  // second half, and the lab's experiment replayed; each view screenshotted into
  // target/e2e/ (checked not blank) for a reader to look at.
  // The workspace's controls scroll (egui's scroll area, by the mouse wheel over them): to
  // the top, then down by `down` points, before a screenshot.
  const scrollControls = async (down) => {
    await page.mouse.move(250, 500);
    await page.mouse.wheel(0, -5000);
    await page.waitForTimeout(300);
    if (down > 0) await page.mouse.wheel(0, down);
  };
  const view = async (name) => {
    await page.waitForTimeout(400);
    const png = await page.screenshot({ path: join(shotsDir, `${name}.png`) });
    if (png.length < 30000) fail(`the ${name} view looks blank (${png.length} bytes of PNG)`);
    return png.length;
  };
  const waitIdle = async (what, timeoutMs) => {
    const s = await waitForState((s) => !s.measure_busy, timeoutMs);
    if (s.measure_busy) fail(`${what} did not finish in ${timeoutMs / 1000} s`);
    return s;
  };
  const rigMessage = await page.evaluate(() => window.wasmBindings.pendulab_use_rig('enme403'));
  const onRig = await waitForState((s) => s.rig === 'enme403', 5000);
  if (rigMessage !== 'ok' || onRig.drive !== 'gear') fail(`the lab cart's rig is not in use: ${rigMessage} ${JSON.stringify(onRig)}`);
  await page.evaluate(() => window.wasmBindings.pendulab_run_secs(2));
  const shots = { diagnosis: diagnosisShot, rig_panel: await view('rig-panel') };
  // Opening it: the page fetches the CSV, the app reads it (24 589 rows), predicts it with the
  // white box and analyses the residuals; timed from the button to the record in the state.
  const openStarted = Date.now();
  await page.evaluate(() => window.wasmBindings.pendulab_open_real_run());
  await waitForState((s) => s.measure_samples > 20000, 30000);
  const openRealRunMs = Date.now() - openStarted;
  const opened = await waitIdle('the real run\'s figures', 60000);
  if (!(opened.measure_samples > 20000) || !opened.measure_fits) fail(`the real run did not open: ${JSON.stringify(opened)}`);
  // The frames with the 1 kHz record on screen and nothing pending: the plots draw it
  // decimated (`app::lines`), so a frame costs about what an idle one does.
  await page.waitForTimeout(1000);
  const realRunIdle = summary(await intervals(3000));
  const realRunUpdates = [];
  for (let k = 0; k < 10; k++) {
    const u = (await state()).update_ms;
    if (typeof u === 'number') realRunUpdates.push(u);
    await page.waitForTimeout(200);
  }
  const realRunUpdate = realRunUpdates.length ? summary(realRunUpdates) : null;
  shots.real_run = await view('real-run');
  // Panning the x plot (all the workspace's time plots follow): the frames' intervals while
  // dragging, and the app's CPU time in each (its update and painting, as eframe measures it;
  // the rest of an interval is the browser's renderer).
  const framesAndUpdates = () => page.evaluate(() => new Promise((resolve) => {
    const gaps = [];
    const updates = [];
    let last = performance.now();
    const start = last;
    function tick(now) {
      gaps.push(now - last);
      last = now;
      const u = window.wasmBindings.pendulab_update_ms();
      if (Number.isFinite(u)) updates.push(u);
      if (now - start < 2500) requestAnimationFrame(tick); else resolve({ gaps, updates });
    }
    requestAnimationFrame(tick);
  }));
  // Zooming into the x plot and out again (Ctrl and the wheel): each step a new scale, so
  // each frame simplifies every line anew (`app::lines::memory` keeps them only while the
  // scale stays).
  const zoomFrames = framesAndUpdates();
  await page.mouse.move(950, 170);
  await page.keyboard.down('Control');
  for (let k = 1; k <= 30; k++) {
    await page.mouse.wheel(0, k <= 15 ? -60 : 60);
    await page.waitForTimeout(50);
  }
  await page.keyboard.up('Control');
  const zoomed = await zoomFrames;
  // Dragging the x plot `pixels` a step, 30 steps, from (x, y).
  const pan = async (x, y, pixels) => {
    const frames = framesAndUpdates();
    await page.mouse.move(x, y);
    await page.mouse.down();
    for (let k = 1; k <= 30; k++) {
      await page.mouse.move(x - pixels * k, y);
      await page.waitForTimeout(50);
    }
    await page.mouse.up();
    return frames;
  };
  const panned = await pan(950, 170, 10);
  const realRunPanning = summary(panned.gaps);
  const realRunPanningUpdate = summary(panned.updates);
  // The same pan in a window of a quarter of the pixels: what the renderer's share of a frame
  // is (it fills every pixel on the CPU here), against the app's, which hardly changes.
  await page.setViewportSize({ width: 640, height: 400 });
  await page.waitForTimeout(500);
  const pannedSmall = await pan(475, 85, 5);
  await page.setViewportSize({ width: 1280, height: 800 });
  await page.waitForTimeout(500);
  await page.evaluate(() => window.wasmBindings.pendulab_measure('first_half'));
  const fitStarted = Date.now();
  await page.evaluate(() => window.wasmBindings.pendulab_measure('fit'));
  const fitted = await waitIdle('the fit of the first half', 180000);
  const fitMs = Date.now() - fitStarted;
  if (!fitted.measure_has_fitted) fail(`the first half was not fitted: ${JSON.stringify(fitted)}`);
  shots.fitted = await view('fitted-first-half');
  // An effect added to the ledger: the residual plot keeps its scale and shows the last
  // model's residual behind the new one (screenshots before, above, and after).
  const added = await page.evaluate(() => window.wasmBindings.pendulab_measure('add:constant_force'));
  if (added !== 'ok') fail(`the effect was not added: ${added}`);
  await page.evaluate(() => window.wasmBindings.pendulab_measure('fit'));
  await waitIdle('the fit with the constant force', 180000);
  shots.effect_added = await view('effect-added');
  const [modelDownload] = await Promise.all([
    page.waitForEvent('download', { timeout: 30000 }),
    page.evaluate(() => window.wasmBindings.pendulab_measure('save_model')),
  ]);
  const modelText = readFileSync(await modelDownload.path(), 'utf8');
  const saved = JSON.parse(modelText);
  if (saved.format !== 'pendulab-model-1' || !(saved.fitted.length > 0)) fail(`the saved model is not one: ${modelText.slice(0, 200)}`);
  await page.evaluate(() => window.wasmBindings.pendulab_measure('second_half'));
  await page.evaluate(() => window.wasmBindings.pendulab_measure('white_box'));
  await waitIdle('the white box on the second half', 60000);
  await page.evaluate((text) => window.wasmBindings.pendulab_drop_file('pendulab-model.json', text), modelText);
  const crossed = await waitForState((s) => s.measure_loaded_model === 'pendulab-model.json' && !s.measure_busy, 60000);
  if (crossed.measure_loaded_model !== 'pendulab-model.json' || crossed.measure_stretch !== 'SecondHalf') {
    fail(`the saved model was not judged on the second half: ${JSON.stringify(crossed)}`);
  }
  await scrollControls(5000);
  shots.cross_validation = await view('cross-validation');
  await scrollControls(0);
  // The replay on the rig's stated facts (a model fitted for prediction on half the run may
  // not balance in a free run: BENCHMARKS.md, "Replaying the real run").
  await page.evaluate(() => window.wasmBindings.pendulab_measure('whole'));
  await page.evaluate(() => window.wasmBindings.pendulab_measure('white_box'));
  await waitIdle('the white box on the whole run', 60000);
  const replayStarted = Date.now();
  await page.evaluate(() => window.wasmBindings.pendulab_measure('replay'));
  const replayed = await waitForState((s) => s.replay_fits !== null, 60000);
  const replayMs = Date.now() - replayStarted;
  if (!replayed.replay_fits || !(replayed.replay_fits[0] > 50)) fail(`the replay did not run: ${JSON.stringify(replayed)}`);
  await scrollControls(400);
  shots.replay = await view('replay');
  await scrollControls(0);
  const realRun = {
    open_ms: openRealRunMs, frames_idle: realRunIdle, frames_panning: realRunPanning, update_ms_panning: realRunPanningUpdate,
    frames_panning_640x400: summary(pannedSmall.gaps), update_ms_panning_640x400: summary(pannedSmall.updates),
    frames_zooming: summary(zoomed.gaps), update_ms_zooming: summary(zoomed.updates), update_ms_idle: realRunUpdate, fit_first_half_ms: fitMs,
    held_out_prediction: crossed.measure_fits, held_out_segment_fit: crossed.measure_segment_fits,
    replay_ms: replayMs, replay_fits: replayed.replay_fits, screenshots: shots,
  };

  // A link with a preset opens that cart.
  await page.goto(`${base}?preset=brass-30cm`);
  await page.waitForFunction(() => window.wasmBindings && window.wasmBindings.pendulab_state
    && window.wasmBindings.pendulab_state() !== 'null', null, { timeout: 60000 });
  const linked = await state();
  if (linked.preset !== 'brass-30cm' || Math.abs(linked.stick_length_m - 0.3) > 1e-9) {
    fail(`the URL preset did not load: ${JSON.stringify(linked)}`);
  }
  // Bad links: refused with a message, the app runs on (no panic).
  for (const [query, words] of [['?params=%7B%22cart%22%3A', 'link refused'], ['?preset=thesis-2m', 'thesis-2m']]) {
    await page.goto(`${base}${query}`);
    await page.waitForFunction(() => window.wasmBindings && window.wasmBindings.pendulab_state
      && window.wasmBindings.pendulab_state() !== 'null', null, { timeout: 60000 });
    const refused = await state();
    if (!refused.message || !refused.message.includes(words)) fail(`${query}: no message with "${words}": ${JSON.stringify(refused)}`);
    if (await page.evaluate(() => window.wasmBindings.pendulab_has_panicked())) fail(`${query}: the app panicked`);
  }
  if (await page.evaluate(() => window.wasmBindings.pendulab_has_panicked())) fail('the app panicked');
  if (errors.length > 0) fail(`console errors: ${errors.join(' | ')}`);
  console.log(JSON.stringify({
    first_frame_ms: firstFrameMs, fps, fps_full_traces: fpsFullTraces, update_median_ms: updateMedianMs, saved_png_bytes: png.length,
    wasm_bytes: wasmBytes.length, wasm_gzip_bytes: gzipSync(wasmBytes, { level: 9 }).length,
    wasm_brotli_bytes: brotliCompressSync(wasmBytes, { params: { [zlibConstants.BROTLI_PARAM_QUALITY]: 11 } }).length,
    worker_wasm_bytes: workerWasmBytes.length,
    worker_wasm_brotli_bytes: brotliCompressSync(workerWasmBytes, { params: { [zlibConstants.BROTLI_PARAM_QUALITY]: 11 } }).length,
    screenshot_bytes: shot.length, nudge_rad_per_s: kick,
    wasm_closed_loop_10s_ms: wasmClosedLoopMs, wasm_diagnose_ms: wasmDiagnoseMs,
    diagnosis_helpers_ready_ms: helpersReadyMs, diagnose_ms: diagnoseMs, frames_drawn_diagnosing: framesDrawnDiagnosing, diagnose_verdict: diagnosed.verdict, diagnosis_helpers: diagnosed.diagnosis_helpers, frames_idle: idle, frames_diagnosing: diagnosing,
    update_ms_diagnosing: diagnosingUpdate, longest_update_ms_diagnosing: longestDiagnosingUpdateMs,
    slowest_updates_diagnosing: slowestDiagnosingUpdates,
    real_run: realRun,
  }));
} finally {
  await browser.close();
  server.kill();
}
