// Benchmark (not a test) of the editor at mission scale, in headless Chromium against the real `rafcon serve`:
// the numbers of issue #16, each printed beside the small machine's (RAFCON's 99 bottles example) of the same run.
//
// Usage: RAFCON_BIN=../target/release/rafcon node bench/canvas-bench.mjs [big-5000 …]
//   BENCH_WORKLOADS=DIR   workload folders (generated there with ../shared/bench/gen_workloads.py when missing)
//   BENCH_RUNS=N          runs (a fresh server and browser each; medians are printed)
//   BENCH_SMALL=DIR       the small machine (default: the 99_bottles_of_beer example of the RAFCON venv)
//   BENCH_RUNNING=NAME    the machine run for the "while it runs" row (default big-1000)
//   BENCH_PROFILE=1       also profiles the zoom phase with CDP's Profiler and prints the functions' self time
//   BENCH_ONLY=a,b        only these measurements (zoom, pan, open, run, select, rename)
import { execFileSync } from 'node:child_process';
import { existsSync, mkdtempSync, readdirSync } from 'node:fs';
import { loadavg, tmpdir } from 'node:os';
import { join } from 'node:path';
import { GUI, RAFCON_BIN, launchBrowser, startServer } from '../e2e/harness.mjs';

const GEN = process.env.GEN_WORKLOADS ?? join(GUI, '..', '..', 'shared', 'bench', 'gen_workloads.py');
const names = process.argv.slice(2).length ? process.argv.slice(2) : ['big-5000'];
const out = process.env.BENCH_WORKLOADS ?? mkdtempSync(join(tmpdir(), 'rafcon-bench-'));
const RUNS = Number(process.env.BENCH_RUNS ?? 3);
const ONLY = process.env.BENCH_ONLY ? new Set(process.env.BENCH_ONLY.split(',')) : null;
const want = (k) => !ONLY || ONLY.has(k);
const VIEWPORT = { width: 1600, height: 1000 };

function smallMachine() {
  if (process.env.BENCH_SMALL) return process.env.BENCH_SMALL;
  const venv = process.env.RAFCON_VENV ?? join(GUI, '..', '..', '.venv-rafcon');
  const lib = join(venv, 'lib');
  const py = existsSync(lib) ? readdirSync(lib).find((d) => d.startsWith('python')) : null;
  const dir = py && join(lib, py, 'site-packages', 'rafcon', 'share', 'rafcon', 'examples', 'tutorials', '99_bottles_of_beer');
  if (!dir || !existsSync(dir)) throw new Error('set BENCH_SMALL to the folder of a small machine (RAFCON 99_bottles_of_beer)');
  return dir;
}

function workload(name) {
  if (existsSync(name)) return name;
  const [kind, ...params] = name.split('-');
  const dir = join(out, name);
  if (!existsSync(dir)) execFileSync('python3', [GEN, '--out', out, kind, ...params], { stdio: 'ignore' });
  return dir;
}

/** Opens a machine in a fresh page; resolves when its final layout is drawn. */
async function open(browser, srv) {
  const context = await browser.newContext({ viewport: VIEWPORT });
  const page = await context.newPage();
  await page.goto(srv.url);
  await page.waitForFunction(() => window.__rafconFirstPaint && window.__rafcon.store.machine, null, { timeout: 120000, polling: 20 });
  // the final layout: stored (no automatic layout pending) and drawn
  // (a server that takes longer than that to store the layout is reported as such, not as a failed run)
  await page
    .waitForFunction(() => { const m = window.__rafcon.store.machine; return m && !m.autoWins && window.__rafconDraw; }, null, { timeout: 120000, polling: 20 })
    .catch(() => {});
  const t = await page.evaluate(async () => {
    const c = window.__rafconCanvas;
    await new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r)));
    const lay = c.layout();
    return {
      firstPaint: window.__rafconFirstPaint.at,
      finalDrawn: window.__rafconFinalLayout?.at ?? (window.__rafcon.store.machine.autoWins ? NaN : window.__rafconFirstPaint.at),
      jump: window.__rafconFinalLayout?.jump ?? 0,
      autoLayoutMs: window.__rafconAutoLayoutMs ?? null,
      states: lay.nodes.length,
    };
  });
  return { context, page, open: t };
}

/** Redraws per second while the camera zooms (wheel events on the canvas) or pans (pointer drag), for 3 s. */
function navigate(page, mode) {
  return page.evaluate(async (mode) => {
    const c = window.__rafconCanvas;
    const canvas = document.querySelector('[data-testid=editor-canvas]');
    const r = c.layout().root;
    c.fitBox(r.x, r.y, r.w, r.h);
    await new Promise((res) => requestAnimationFrame(() => requestAnimationFrame(res)));
    const rect = canvas.getBoundingClientRect();
    // the middle of the machine: zoom around it, pan across it
    const cx = rect.left + rect.width * 0.45;
    const cy = rect.top + rect.height * 0.5;
    let draws = 0;
    const drawMs = [];
    c.onFrame = (ms) => {
      draws++;
      drawMs.push(ms);
    };
    const T = 3000;
    const t0 = performance.now();
    let k = 0;
    if (mode === 'pan') canvas.dispatchEvent(new PointerEvent('pointerdown', { pointerId: 1, button: 0, buttons: 1, altKey: true, clientX: cx, clientY: cy, bubbles: true }));
    await new Promise((res) => {
      const step = () => {
        const t = performance.now() - t0;
        if (t >= T) return res();
        k++;
        if (mode === 'zoom') {
          // 30 notches in, 30 out: between the whole machine and 24× closer
          const dir = Math.floor(k / 30) % 2 === 0 ? -100 : 100;
          canvas.dispatchEvent(new WheelEvent('wheel', { deltaY: dir, clientX: cx, clientY: cy, bubbles: true, cancelable: true }));
        } else {
          const a = (t / T) * Math.PI * 4;
          canvas.dispatchEvent(new PointerEvent('pointermove', { pointerId: 1, buttons: 1, altKey: true, clientX: cx + 300 * Math.sin(a), clientY: cy + 200 * Math.sin(2 * a), bubbles: true }));
        }
        requestAnimationFrame(step);
      };
      requestAnimationFrame(step);
    });
    if (mode === 'pan') canvas.dispatchEvent(new PointerEvent('pointerup', { pointerId: 1, button: 0, clientX: cx, clientY: cy, bubbles: true }));
    const el = performance.now() - t0;
    c.onFrame = null;
    drawMs.sort((a, b) => a - b);
    return { fps: draws / (el / 1000), drawMedian: drawMs[Math.floor(drawMs.length / 2)] ?? 0, drawP95: drawMs[Math.floor(drawMs.length * 0.95)] ?? 0, stats: window.__rafconDraw };
  }, mode);
}

/** Frames per second (animation frames, canvas redraws) while the machine runs, restarted whenever it ends. */
async function running(page) {
  return page.evaluate(async () => {
    const s = window.__rafcon.store;
    const c = window.__rafconCanvas;
    const m = s.machine;
    const start = () => s.send('start', { machine_id: m.id }).catch(() => {});
    await start();
    let frames = 0;
    let draws = 0;
    let events = 0;
    const seq0 = s.lastSeq;
    c.onFrame = () => draws++;
    const t0 = performance.now();
    await new Promise((res) => {
      const step = () => {
        frames++;
        const mode = s.machine.execution.mode;
        if (mode === 'FINISHED' || mode === 'STOPPED') start();
        if (performance.now() - t0 >= 3000) return res();
        requestAnimationFrame(step);
      };
      requestAnimationFrame(step);
    });
    const el = performance.now() - t0;
    events = s.lastSeq - seq0;
    c.onFrame = null;
    await s.send('stop', { machine_id: m.id }).catch(() => {});
    return { fps: frames / (el / 1000), drawsPerS: draws / (el / 1000), eventsPerS: events / (el / 1000) };
  });
}

/** Time from a click on a state tree row until the state editor shows that state (and the frame after). */
async function selectInTree(page) {
  return page.evaluate(async () => {
    const s = window.__rafcon.store;
    const m = s.machine;
    // a state three levels down
    const lay = window.__rafconCanvas.layout();
    const deep = lay.nodes.filter((n) => n.depth === 3);
    const pool = deep.length ? deep : lay.nodes.filter((n) => n.parent);
    const times = [];
    for (let i = 0; i < 5; i++) {
      const target = pool[Math.floor(((i + 1) * pool.length) / 7)];
      // a sibling selected: the target's row is shown (its ancestors expanded) and scrolled into view
      const sibling = target.parent.children.find((c) => c !== target) ?? target.parent;
      s.select([{ type: 'state', path: sibling.path }]);
      await new Promise((r) => requestAnimationFrame(() => setTimeout(r, 50)));
      const row = document.querySelector(`[data-testid=tree-row][data-path="${CSS.escape(target.path)}"]`);
      if (!row) continue;
      row.scrollIntoView({ block: 'center' });
      await new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(() => setTimeout(r, 50))));
      if (!row.isConnected) continue;
      const t0 = performance.now();
      row.dispatchEvent(new MouseEvent('click', { bubbles: true }));
      await new Promise((r) => requestAnimationFrame(() => setTimeout(r, 0)));
      const shown = document.querySelector('[data-testid=state-editor] .subhead .muted')?.textContent === target.path;
      times.push(shown ? performance.now() - t0 : Infinity);
    }
    times.sort((a, b) => a - b);
    return { selectMs: times[Math.floor(times.length / 2)] };
  });
}

/** Time from Enter in the state editor's name field until the tree row shows the new name. */
async function rename(page) {
  const times = [];
  for (let i = 0; i < 3; i++) {
    const path = await page.evaluate(async (i) => {
      const s = window.__rafcon.store;
      const lay = window.__rafconCanvas.layout();
      const deep = lay.nodes.filter((n) => n.depth === 2);
      const pool = deep.length ? deep : lay.nodes.filter((n) => n.parent);
      const n = pool[Math.floor(((i + 1) * pool.length) / 5)];
      s.select([{ type: 'state', path: n.path }]);
      await new Promise((r) => requestAnimationFrame(() => setTimeout(r, 100)));
      return n.path;
    }, i);
    const name = `renamed ${i} ${Date.now() % 100000}`;
    const field = page.locator('[data-testid=state-name]');
    await field.fill(name);
    const ms = await page.evaluate(async ([path, name]) => {
      const row = () => document.querySelector(`[data-testid=tree-row][data-path="${CSS.escape(path)}"] .tname`);
      const input = document.querySelector('[data-testid=state-name]');
      const t0 = performance.now();
      input.dispatchEvent(new KeyboardEvent('keydown', { key: 'Enter', bubbles: true }));
      for (;;) {
        await new Promise((r) => requestAnimationFrame(r));
        if (row()?.textContent === name) return performance.now() - t0;
        if (performance.now() - t0 > 20000) return Infinity;
      }
    }, [path, name]);
    times.push(ms);
  }
  times.sort((a, b) => a - b);
  return { renameMs: times[1] };
}

async function profileZoom(page) {
  const cdp = await page.context().newCDPSession(page);
  await cdp.send('Profiler.enable');
  await cdp.send('Profiler.setSamplingInterval', { interval: 200 });
  await cdp.send('Profiler.start');
  const r = await navigate(page, 'zoom');
  const { profile } = await cdp.send('Profiler.stop');
  const self = new Map();
  const dt = new Map(profile.nodes.map((n) => [n.id, n]));
  const counts = new Map();
  for (const s of profile.samples) counts.set(s, (counts.get(s) ?? 0) + 1);
  let total = 0;
  for (const [id, k] of counts) {
    const n = dt.get(id);
    const key = `${n.callFrame.functionName || '(anonymous)'} ${n.callFrame.url.split('/').pop()}:${n.callFrame.lineNumber}`;
    self.set(key, (self.get(key) ?? 0) + k);
    total += k;
  }
  const top = [...self.entries()].sort((a, b) => b[1] - a[1]).slice(0, 15).map(([k, v]) => `${((100 * v) / total).toFixed(1)}% ${k}`);
  return { fps: r.fps, top };
}

async function measureOne(dir, runningDir) {
  const srv = await startServer([dir]);
  const browser = await launchBrowser();
  try {
    const { context, page, open: o } = await open(browser, srv);
    const r = { states: o.states, openToFinalMs: o.finalDrawn, firstPaintMs: o.firstPaint, jump: o.jump, autoLayoutMs: o.autoLayoutMs };
    if (want('zoom')) Object.assign(r, { zoom: await navigate(page, 'zoom') });
    if (want('pan')) Object.assign(r, { pan: await navigate(page, 'pan') });
    if (want('select')) Object.assign(r, await selectInTree(page));
    if (want('rename')) Object.assign(r, await rename(page));
    if (process.env.BENCH_PROFILE) r.profile = await profileZoom(page);
    await context.close();
    if (want('run') && runningDir) {
      const srv2 = await startServer([runningDir]);
      try {
        const { context: c2, page: p2 } = await open(browser, srv2);
        r.run = await running(p2);
        await c2.close();
      } finally {
        await srv2.stop();
      }
    }
    return r;
  } finally {
    await browser.close();
    await srv.stop();
  }
}

const med = (a) => {
  const v = a.filter((x) => typeof x === 'number' && !Number.isNaN(x)).sort((x, y) => x - y);
  return v.length ? v[Math.floor(v.length / 2)] : NaN;
};
const small = smallMachine();
const runningDir = workload(process.env.BENCH_RUNNING ?? 'big-1000');
console.log(`server: ${RAFCON_BIN}; viewport ${VIEWPORT.width}×${VIEWPORT.height}; load average ${loadavg().map((x) => x.toFixed(1)).join(' ')}`);
for (const name of names) {
  const dir = workload(name);
  const rows = [];
  for (let k = 0; k < RUNS; k++) {
    // the small machine and the big one back to back in the same run
    const s = await measureOne(small, null);
    const b = await measureOne(dir, k === 0 || want('run') ? runningDir : null);
    const la = loadavg()[0];
    console.log(JSON.stringify({ run: k + 1, load: la, small: s, big: { workload: name, ...b } }));
    if (b.profile) console.log(`profile of zooming ${name} (self time):\n  ${b.profile.top.join('\n  ')}`);
    rows.push({ s, b, la });
  }
  const ratio = (f) => med(rows.map(({ s, b }) => f(b) / f(s)));
  const line = (label, f, unit, digits = 1) => `| ${label} | ${med(rows.map(({ b }) => f(b))).toFixed(digits)} ${unit} | ${med(rows.map(({ s }) => f(s))).toFixed(digits)} ${unit} |`;
  console.log(`\n${name}: medians of ${RUNS} runs, load average ${med(rows.map((r) => r.la)).toFixed(1)}`);
  console.log(`| measured | ${name} | 99 bottles | ratio |`);
  console.log('|---|---|---|---|');
  if (want('zoom')) console.log(`${line('redraws per second while zooming', (r) => r.zoom.fps, '/s')} ${ratio((r) => r.zoom.fps).toFixed(2)}× |`);
  if (want('pan')) console.log(`${line('redraws per second while panning', (r) => r.pan.fps, '/s')} ${ratio((r) => r.pan.fps).toFixed(2)}× |`);
  if (want('zoom')) console.log(`${line('draw time while zooming, median', (r) => r.zoom.drawMedian, 'ms', 2)} |`);
  if (want('zoom')) console.log(`${line('draw time while zooming, p95', (r) => r.zoom.drawP95, 'ms', 2)} |`);
  if (want('open')) console.log(`${line('opening until the first drawing', (r) => r.firstPaintMs, 'ms', 0)} |`);
  if (want('open')) console.log(`${line('opening until the server stored the automatic layout (or the first drawing of a stored one)', (r) => r.openToFinalMs, 'ms', 0)} |`);
  if (want('open')) console.log(`${line('first drawing → final layout: largest move (share of the root)', (r) => r.jump, '', 3)} |`);
  if (want('select')) console.log(`${line('tree click until the editor shows the state', (r) => r.selectMs, 'ms')} |`);
  if (want('rename')) console.log(`${line('rename until the tree shows it', (r) => r.renameMs, 'ms')} |`);
  if (want('run')) console.log(`| frames per second while ${process.env.BENCH_RUNNING ?? 'big-1000'} runs | ${med(rows.filter((r) => r.b.run).map(({ b }) => b.run.fps)).toFixed(1)} /s (${med(rows.filter((r) => r.b.run).map(({ b }) => b.run.eventsPerS)).toFixed(0)} events/s) | | |`);
}
