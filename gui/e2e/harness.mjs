// Test harness: starts the real `rafcon serve` ($RAFCON_BIN, else target/debug/rafcon) and Debian's headless Chromium.
import { spawn } from 'node:child_process';
import { cpSync, existsSync, mkdtempSync, readFileSync, statSync } from 'node:fs';
import { createServer } from 'node:http';
import { extname } from 'node:path';
import { tmpdir } from 'node:os';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

const here = dirname(fileURLToPath(import.meta.url));
export const GUI = join(here, '..');
export const CHROMIUM = process.env.CHROMIUM_BIN ?? '/usr/bin/chromium';
export const FLAGS = ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking', '--disable-component-update', '--disable-sync'];
/** The server binary: $RAFCON_BIN, else the debug build of the repository. */
export const RAFCON_BIN = process.env.RAFCON_BIN ?? join(GUI, '..', 'target', 'debug', 'rafcon');
/** The machine folders of the GUI's tests (testdata/gui). */
export const FIXTURES = join(GUI, '..', 'testdata', 'gui');

/** A copy of the fixture machine folder testdata/gui/NAME in a fresh temp dir (tests edit and save it). */
export function fixtureFolder(name) {
  const dir = join(mkdtempSync(join(tmpdir(), 'rafcon-e2e-')), name);
  cpSync(join(FIXTURES, name), dir, { recursive: true });
  return dir;
}

const MIME = { '.html': 'text/html', '.js': 'text/javascript', '.css': 'text/css', '.png': 'image/png', '.svg': 'image/svg+xml' };
let staticGui = null;

/**
 * Serves gui/dist from a local HTTP server. Used with the real server until its binary embeds this build
 * (set RAFCON_GUI_FROM_SERVER=1 to load the page from `rafcon serve` itself): the page then connects its
 * WebSocket to the server named by its `ws` URL parameter.
 */
function serveDist() {
  if (staticGui) return staticGui;
  const dist = join(GUI, 'dist');
  staticGui = new Promise((resolve) => {
    const srv = createServer((req, res) => {
      const url = new URL(req.url, 'http://x');
      let p = join(dist, decodeURIComponent(url.pathname));
      if (!p.startsWith(dist) || !existsSync(p) || statSync(p).isDirectory()) p = join(dist, 'index.html');
      res.writeHead(200, { 'content-type': MIME[extname(p)] ?? 'application/octet-stream' });
      res.end(readFileSync(p));
    });
    srv.listen(0, '127.0.0.1', () => {
      srv.unref();
      resolve(`http://127.0.0.1:${srv.address().port}/`);
    });
  });
  return staticGui;
}

/** Starts the server on a free port with the given machine folders; resolves with its URL (token included). */
export function startServer(machines, { extraArgs = [] } = {}) {
  if (!existsSync(RAFCON_BIN)) throw new Error(`${RAFCON_BIN} is missing: build it with cargo build -p rafcon-cli (or set RAFCON_BIN)`);
  const args = ['serve', '--bind', '127.0.0.1:0', ...extraArgs, ...machines];
  const proc = spawn(RAFCON_BIN, args, { stdio: ['ignore', 'pipe', 'pipe'], env: { ...process.env } });
  // never leave a server behind, even when this process dies early
  const reap = () => proc.exitCode === null && proc.signalCode === null && proc.kill('SIGTERM');
  process.once('exit', reap);
  proc.once('exit', () => process.off('exit', reap));
  let err = '';
  proc.stderr.on('data', (d) => (err += d));
  return new Promise((resolve, reject) => {
    const timer = setTimeout(() => reject(new Error(`server did not start: ${err}`)), 20000);
    let out = '';
    proc.stdout.on('data', (d) => {
      out += d;
      const m = /rafcon serve: listening on (http:\/\/\S+)/.exec(out);
      if (m) {
        clearTimeout(timer);
        const url = m[1];
        const done = (url) => resolve({ url, proc, stop: () => new Promise((r) => (proc.exitCode !== null || proc.signalCode !== null ? r() : (proc.once('exit', r), proc.kill('SIGTERM')))), stderr: () => err });
        if (!process.env.RAFCON_GUI_FROM_SERVER) {
          const u = new URL(url);
          serveDist().then((base) => done(`${base}?token=${u.searchParams.get('token')}&ws=${encodeURIComponent(`ws://${u.host}/ws`)}`));
        } else done(url);
      }
    });
    proc.once('exit', (code) => {
      clearTimeout(timer);
      reject(new Error(`server exited with ${code}: ${err}`));
    });
  });
}

export function launchBrowser() {
  return chromium.launch({ executablePath: CHROMIUM, headless: true, args: FLAGS });
}

/** Opens the GUI in a new browser context and waits until it shows a connected link and a machine. */
export async function openGui(browser, url, { viewport = { width: 1400, height: 900 } } = {}) {
  const context = await browser.newContext({ viewport });
  const page = await context.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  await page.goto(url);
  await page.waitForSelector('[data-testid=link].link-connected', { timeout: 15000 });
  return { context, page, errors };
}

/** Reads the client's store (exposed on window.__rafcon for tests). */
export function storeEval(page, fn, arg) {
  return page.evaluate(([src, a]) => new Function('s', 'a', `return (${src})(s, a)`)(window.__rafcon.store, a), [fn.toString(), arg]);
}

/** Screen position (CSS px, page coordinates) of a canvas point. */
export async function canvasPoint(page, world) {
  return page.evaluate(([x, y]) => {
    const c = window.__rafconCanvas;
    const cam = c.camera();
    const r = document.querySelector('[data-testid=editor-canvas]').getBoundingClientRect();
    return { x: r.left + (x - cam.x) * cam.zoom, y: r.top + (y - cam.y) * cam.zoom };
  }, [world.x, world.y]);
}

/** Layout facts of a state path: absolute box and port centres. */
export function nodeGeom(page, path) {
  return page.evaluate((p) => {
    const s = window.__rafcon.store;
    const n = s.layout(s.machine).byPath.get(p);
    if (!n) return null;
    return { x: n.x, y: n.y, w: n.w, h: n.h, rel: n.rel, ports: Object.fromEntries(n.ports.map((q) => [q.key, { x: q.x, y: q.y, side: q.side }])) };
  }, path);
}

export async function waitFor(fn, { timeout = 10000, interval = 50, what = 'condition' } = {}) {
  const t0 = Date.now();
  for (;;) {
    const v = await fn();
    if (v) return v;
    if (Date.now() - t0 > timeout) throw new Error(`timed out waiting for ${what}`);
    await new Promise((r) => setTimeout(r, interval));
  }
}
