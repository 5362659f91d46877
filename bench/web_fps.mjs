// Frames per second of a built web app in headless Chromium with SwiftShader, the same way
// tests/e2e/browser.mjs measures Pendulab: requestAnimationFrame callbacks over 3 s, after the
// page has run for 3 s. For the baseline app beside Pendulab (scripts/web-size).
// Usage: PLAYWRIGHT_CORE=... node bench/web_fps.mjs DIST_DIR [WIDTHxHEIGHT, default 1280x800] [diagnose|lecture]
// For Pendulab, the traces are first filled (60 s of simulation run at once). With `diagnose`
// (Pendulab only), the workspace instead diagnoses mystery cart #12 and the frame intervals
// while it runs are reported, with the app's longest CPU time of a frame that did its work.
// With `lecture` (Pendulab only), lecture mode is switched on (the L key) first.
import { spawn } from 'node:child_process';
import http from 'node:http';
import { framesPerSecond, launch } from '../tests/e2e/chromium.mjs';

const dist = process.argv[2];
const [width, height] = (process.argv[3] || '1280x800').split('x').map(Number);
const diagnose = process.argv[4] === 'diagnose';
const lecture = process.argv[4] === 'lecture';
const { chromium } = await import(process.env.PLAYWRIGHT_CORE || 'playwright-core');
const port = 19000 + Math.floor(Math.random() * 1000);
const server = spawn('python3', ['-m', 'http.server', String(port), '--bind', '127.0.0.1', '--directory', dist], { stdio: 'ignore' });
const base = `http://127.0.0.1:${port}/`;
for (let i = 0; i < 100; i++) {
  const ok = await new Promise((resolve) => {
    http.get(base, (res) => { res.resume(); resolve(res.statusCode === 200); }).on('error', () => resolve(false));
  });
  if (ok) break;
  await new Promise((r) => setTimeout(r, 100));
}
const browser = await launch(chromium);
try {
  const page = await browser.newPage({ viewport: { width, height } });
  await page.goto(base);
  await page.waitForTimeout(3000);
  if (diagnose) {
    const state = async () => JSON.parse(await page.evaluate(() => window.wasmBindings.pendulab_state()));
    const started = Date.now();
    await page.evaluate(() => window.wasmBindings.pendulab_diagnose_mystery(12));
    const gaps = await page.evaluate(() => new Promise((resolve) => {
      const gaps = [];
      let last = performance.now();
      function tick(now) {
        gaps.push(now - last);
        last = now;
        const s = JSON.parse(window.wasmBindings.pendulab_state());
        if (s.measure_busy) requestAnimationFrame(tick); else resolve(gaps);
      }
      requestAnimationFrame(tick);
    }));
    const sorted = [...gaps].sort((a, b) => a - b);
    const at = (q) => sorted[Math.min(sorted.length - 1, Math.floor(q * sorted.length))];
    const done = await state();
    console.log(JSON.stringify({
      dist, width, height, diagnose_ms: Date.now() - started, verdict: done.verdict, frames: gaps.length,
      interval_median_ms: at(0.5), interval_p99_ms: at(0.99), interval_max_ms: sorted[sorted.length - 1],
      intervals_over_50_ms: gaps.filter((g) => g > 50).length,
      // Where they fall: frame numbers from the start of the diagnosis.
      frames_over_50_ms: gaps.flatMap((g, i) => (g > 50 ? [i] : [])),
      longest_update_ms: done.longest_working_update_ms,
      // The slowest of them, each with what the diagnosis was doing when its frame began.
      slowest_updates: done.slowest_working_updates,
    }));
  } else {
    if (lecture) {
      await page.mouse.click(width / 2, height / 2);
      await page.keyboard.press('l');
      await page.waitForTimeout(500);
    }
    await page.evaluate(() => window.wasmBindings && window.wasmBindings.pendulab_run_secs
      && window.wasmBindings.pendulab_run_secs(60));
    await page.waitForTimeout(500);
    const fps = await framesPerSecond(page);
    console.log(JSON.stringify({ dist, width, height, lecture, fps }));
  }
} finally {
  await browser.close();
  server.kill();
}
