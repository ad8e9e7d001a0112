// Drives Debian's headless chromium (/usr/bin/chromium) with puppeteer-core against a running
// lcdr-viewer: loads the page, collects console errors and page errors, samples what the page
// shows (#lcdr-test) and takes a screenshot. Prints one JSON object on stdout.
//   node e2e.mjs --url http://127.0.0.1:PORT/ --screenshot FILE [--seconds S] [--browser PATH]
import puppeteer from 'puppeteer-core';

const arg = (name, fallback) => {
  const i = process.argv.indexOf(`--${name}`);
  return i > 0 && i + 1 < process.argv.length ? process.argv[i + 1] : fallback;
};
const url = arg('url');
const shot = arg('screenshot');
const seconds = Number(arg('seconds', '6'));
const browserPath = arg('browser', '/usr/bin/chromium');
if (!url || !shot || !(seconds > 0)) {
  console.error('usage: node e2e.mjs --url URL --screenshot FILE [--seconds S] [--browser PATH]');
  process.exit(2);
}

const consoleErrors = [];
const samples = [];
const browser = await puppeteer.launch({
  executablePath: browserPath,
  headless: true,
  // Root in CI: no sandbox. WebGL on the CPU (SwiftShader): there is no GPU.
  args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist',
         '--window-size=1280,800', '--no-first-run', '--disable-extensions'],
  defaultViewport: { width: 1280, height: 800, deviceScaleFactor: 1 },
});
let code = 0;
try {
  const page = await browser.newPage();
  page.on('console', (m) => { if (m.type() === 'error') consoleErrors.push(m.text()); });
  page.on('pageerror', (e) => consoleErrors.push(`pageerror: ${e.message}`));
  page.on('requestfailed', (r) => consoleErrors.push(`requestfailed: ${r.url()} ${r.failure() && r.failure().errorText}`));
  await page.goto(url, { waitUntil: 'load', timeout: 90000 });
  await page.waitForFunction(() => {
    const t = document.getElementById('lcdr-test').textContent;
    return t && JSON.parse(t).frames > 0;
  }, { timeout: 60000 });
  // The caller waits for this line (e.g. to start a mission while the page watches).
  process.stderr.write('e2e: page ready\n');
  const t0 = Date.now();
  while (Date.now() - t0 < seconds * 1000) {
    await new Promise((r) => setTimeout(r, 500));
    const s = await page.$eval('#lcdr-test', (e) => e.textContent);
    samples.push(JSON.parse(s));
  }
  await page.screenshot({ path: shot });
} catch (e) {
  consoleErrors.push(`driver: ${e.message}`);
  code = 1;
} finally {
  await browser.close();
}
process.stdout.write(JSON.stringify({ console_errors: consoleErrors, samples, screenshot: shot }) + '\n');
process.exit(code);
