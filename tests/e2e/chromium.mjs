// What the browser test and the frame-rate bench share: Debian's Chromium headless with
// SwiftShader (no GPU here), and the frame rate as requestAnimationFrame callbacks over 3 s.

export function launch(chromium) {
  return chromium.launch({
    executablePath: '/usr/bin/chromium',
    args: ['--no-sandbox', '--no-first-run', '--disable-background-networking', '--disable-component-update',
      '--disable-sync', '--disable-quic', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'],
  });
}

export function framesPerSecond(page) {
  return page.evaluate(() => new Promise((resolve) => {
    let frames = 0;
    const start = performance.now();
    function tick() { frames++; if (performance.now() - start < 3000) requestAnimationFrame(tick); else resolve(frames / ((performance.now() - start) / 1000)); }
    requestAnimationFrame(tick);
  }));
}
