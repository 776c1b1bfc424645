// Benchmark (not a test): open-and-paint time and pan/zoom frame rate of big machines in headless Chromium.
// Usage: node bench/canvas-bench.mjs [big-1000 big-5000 …]   (workloads from ../shared/bench/gen_workloads.py)
// BENCH_WORKLOADS=DIR takes (or generates) the workload folders there instead of a fresh temp dir; BENCH_RUNS=N runs.
import { execFileSync } from 'node:child_process';
import { existsSync, mkdtempSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { GUI, REAL, launchBrowser, startServer } from '../e2e/harness.mjs';

const GEN = process.env.GEN_WORKLOADS ?? join(GUI, '..', '..', 'shared', 'bench', 'gen_workloads.py');
const names = process.argv.slice(2).length ? process.argv.slice(2) : ['big-1000', 'big-5000'];
const out = process.env.BENCH_WORKLOADS ?? mkdtempSync(join(tmpdir(), 'rafcon-bench-'));
const RUNS = Number(process.env.BENCH_RUNS ?? 3);

function workload(name) {
  const [kind, ...params] = name.split('-');
  const dir = join(out, name);
  if (!existsSync(dir)) execFileSync('python3', [GEN, '--out', out, kind, ...params], { stdio: 'ignore' });
  return dir;
}

async function measure(name, runs = RUNS) {
  const dir = workload(name);
  const results = [];
  for (let r = 0; r < runs; r++) {
    const srv = await startServer([dir]);
    const browser = await launchBrowser();
    try {
      const context = await browser.newContext({ viewport: { width: 1400, height: 900 } });
      const page = await context.newPage();
      const t0 = Date.now();
      await page.goto(srv.url);
      await page.waitForFunction(() => window.__rafconFirstPaint, null, { timeout: 60000, polling: 10 });
      // two more frames: the first paint has reached the screen
      await page.evaluate(() => new Promise((res) => requestAnimationFrame(() => requestAnimationFrame(res))));
      const wall = Date.now() - t0;
      const fp = await page.evaluate(() => ({ ...window.__rafconFirstPaint, nav: performance.getEntriesByType('navigation')[0]?.startTime ?? 0 }));
      // ELK result (runs in the worker after the first paint)
      // (only for machines without stored layout: a laid-out machine is drawn as stored)
      const auto = await page.evaluate(() => !!window.__rafcon.store.machine.autoWins);
      const elk = auto ? await page.waitForFunction(() => window.__rafconElkMs, null, { timeout: 120000, polling: 100 }).then((h) => h.jsonValue()).catch(() => null) : null;
      // the automatic layout is written into the machine (one batch edit) before navigation is measured
      await page.waitForFunction(() => !window.__rafcon.store.machine.autoWins, null, { timeout: 120000, polling: 100 }).catch(() => {});
      await page.waitForTimeout(500);
      // pan and zoom every frame for 3 s between the whole machine and 8× closer
      const nav = await page.evaluate(async () => {
        const c = window.__rafconCanvas;
        const lay = c.layout();
        const r = lay.root;
        c.fitBox(r.x, r.y, r.w, r.h);
        const base = c.camera();
        const frames = [];
        const draws = [];
        const t0 = performance.now();
        let last = t0;
        await new Promise((res) => {
          const step = (t) => {
            const k = (t - t0) / 3000;
            if (k >= 1) return res();
            const z = base.zoom * Math.pow(8, 0.5 - 0.5 * Math.cos(k * Math.PI * 4));
            const cx = r.x + r.w * (0.3 + 0.4 * k);
            const cy = r.y + r.h * (0.35 + 0.3 * Math.sin(k * Math.PI * 2));
            c.m.camera = { zoom: z, x: cx - c.vw / 2 / z, y: cy - c.vh / 2 / z };
            const d0 = performance.now();
            c.drawNow();
            draws.push(performance.now() - d0);
            frames.push(t - last);
            last = t;
            requestAnimationFrame(step);
          };
          requestAnimationFrame(step);
        });
        const el = performance.now() - t0;
        frames.shift();
        const sorted = (a) => [...a].sort((x, y) => x - y);
        const pct = (a, p) => sorted(a)[Math.min(a.length - 1, Math.floor(a.length * p))];
        return { fps: (frames.length + 1) / (el / 1000), frameMedian: pct(frames, 0.5), frameP95: pct(frames, 0.95), drawMedian: pct(draws, 0.5), drawP95: pct(draws, 0.95), drawMax: Math.max(...draws) };
      });
      // interaction latency: hit test + selection redraw at a state in the middle
      const inter = await page.evaluate(() => {
        const c = window.__rafconCanvas;
        const s = window.__rafcon.store;
        const lay = c.layout();
        const n = lay.nodes[Math.floor(lay.nodes.length / 2)];
        const t0 = performance.now();
        const h = c.hitAt({ x: n.x + n.w / 2, y: n.y + n.h / 2 });
        s.select([{ type: 'state', path: h.node?.path ?? n.path }]);
        c.drawNow();
        const t1 = performance.now();
        // a drag step: preview of a moved state (depth 3) → layout update + redraw, 20 steps
        const moved = lay.nodes.find((x) => x.depth === 3) ?? n;
        const steps = [];
        for (let i = 1; i <= 20; i++) {
          const a = performance.now();
          s.preview = new Map([[moved.path, { relPos: { x: moved.rel.x + i * 0.1, y: moved.rel.y }, size: { x: moved.w, y: moved.h } }]]);
          s.layout(s.machine);
          c.drawNow();
          steps.push(performance.now() - a);
        }
        s.preview = null;
        steps.sort((x, y) => x - y);
        return { selectMs: t1 - t0, dragStepMs: steps[10], states: lay.nodes.length };
      });
      const layoutMs = await page.evaluate(() => window.__rafconLayoutMs ?? null);
      results.push({ auto, wall, firstPaint: fp.at, drawMs: fp.drawMs, states: fp.states, elk, ...nav, ...inter, layoutMs });
      await context.close();
    } finally {
      await browser.close();
      await srv.stop();
    }
  }
  return results;
}

const rows = [];
for (const n of names) {
  const rs = await measure(n);
  for (const r of rs) console.log(JSON.stringify({ workload: n, server: REAL ? 'rafcon serve' : 'mock', ...r }));
  rows.push([n, rs]);
}
const med = (a) => [...a].sort((x, y) => x - y)[Math.floor(a.length / 2)];
console.log('\n| workload | states | open→paint (median, ms) | first draw (ms) | ELK in worker (ms) | pan/zoom fps (median) | frame p95 (ms) | draw median / p95 (ms) | select (ms) | drag step (ms) |');
console.log('|---|---|---|---|---|---|---|---|---|---|');
for (const [n, rs] of rows)
  console.log(`| ${n} | ${rs[0].states} | ${med(rs.map((r) => r.firstPaint)).toFixed(0)} | ${med(rs.map((r) => r.drawMs)).toFixed(1)} | ${rs[0].elk ? med(rs.map((r) => r.elk)).toFixed(0) : '—'} | ${med(rs.map((r) => r.fps)).toFixed(1)} | ${med(rs.map((r) => r.frameP95)).toFixed(1)} | ${med(rs.map((r) => r.drawMedian)).toFixed(1)} / ${med(rs.map((r) => r.drawP95)).toFixed(1)} | ${med(rs.map((r) => r.selectMs)).toFixed(1)} | ${med(rs.map((r) => r.dragStepMs)).toFixed(1)} |`);
