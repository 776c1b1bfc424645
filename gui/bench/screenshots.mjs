// Takes the README screenshots (gui/screenshots/*.png) against the real server (RAFCON_BIN, else target/debug/rafcon).
// Usage: node bench/screenshots.mjs            → editor.png, running.png, replay.png, problems.png, big-1000.png,
//                                                big-1000-zoom.png
//        node bench/screenshots.mjs --only NAME… → just those of the above
//        node bench/screenshots.mjs DIR NAME   → NAME.png of any machine folder or model JSON
import { execFileSync } from 'node:child_process';
import { existsSync, mkdirSync, mkdtempSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { GUI, fixtureFolder, launchBrowser, openGui, startServer } from '../e2e/harness.mjs';

const out = join(GUI, 'screenshots');
mkdirSync(out, { recursive: true });
const browser = await launchBrowser();

async function shot(machine, name, prepare, opts = {}) {
  const srv = await startServer([machine], opts);
  try {
    const { page, errors, context } = await openGui(browser, srv.url);
    await page.waitForFunction(() => window.__rafcon.store.machine && !window.__rafcon.store.machine.autoWins, null, { timeout: 120000 }).catch(() => {});
    await page.waitForTimeout(500);
    if (prepare) await prepare(page);
    await page.waitForTimeout(300);
    const file = join(out, `${name}.png`);
    await page.screenshot({ path: file });
    console.log('wrote', file, errors.length ? `page errors: ${errors.join('; ')}` : '');
    await context.close();
  } finally {
    await srv.stop();
  }
}

const only = process.argv[2] === '--only' ? new Set(process.argv.slice(3)) : null;
const wanted = (name) => !only || only.has(name);

try {
  if (process.argv[2] && !only) await shot(process.argv[2], process.argv[3] ?? 'shot');
  else {
    if (wanted('editor')) await shot(fixtureFolder('counter'), 'editor', async (page) => {
      await page.click('[data-testid=tree-row][data-path="CNTDMO/INCRBB"]');
      await page.waitForSelector('[data-testid=script-editor] .cm-content');
      await page.evaluate(() => window.__rafcon.actions.canvas.focus('CNTDMO'));
    });
    if (wanted('running')) await shot(fixtureFolder('counter'), 'running', async (page) => {
      // a breakpoint on Report: the run holds before it, with the loop's states run and their values shown
      await page.click('[data-testid=tree-row][data-path="CNTDMO/REPORT"]');
      await page.click('[data-testid=toggle-breakpoint]');
      await page.click('[data-testid=exec-start]');
      await page.waitForSelector('[data-testid=held-info]', { timeout: 30000 });
      await page.click('[data-testid=tree-row][data-path="CNTDMO/CHECKC"]');
      await page.click('[data-tab=execution]');
      await page.evaluate(() => window.__rafcon.actions.canvas.focus('CNTDMO'));
      await page.waitForTimeout(300);
    });
    if (wanted('replay')) await shot(fixtureFolder('counter'), 'replay', async (page) => {
      // a finished run replayed: item 7 of its history, Check has just returned "again"
      await page.click('[data-testid=exec-start]');
      await page.waitForFunction(() => window.__rafcon.store.machine.execution.mode === 'FINISHED', null, { timeout: 30000 });
      await page.click('[data-tab=execution]');
      await page.click('[data-testid=replay-start]');
      for (let i = 0; i < 6; i++) await page.click('[data-testid=replay-next]');
      await page.evaluate(() => window.__rafcon.actions.canvas.focus('CNTDMO'));
    });
    if (wanted('problems')) await shot(fixtureFolder('counter'), 'problems', async (page) => {
      // an outcome added to Check that nothing leads on from: a warning in the Problems tab and on the canvas
      await page.click('[data-testid=tree-row][data-path="CNTDMO/CHECKC"]');
      await page.click('[data-testid=add-outcome]');
      await page.waitForSelector('[data-testid=problem-count]', { timeout: 5000 });
      await page.click('[data-tab=problems]');
      await page.evaluate(() => window.__rafcon.actions.canvas.focus('CNTDMO'));
    });
    const wl = mkdtempSync(join(tmpdir(), 'rafcon-shots-'));
    const gen = join(GUI, '..', '..', 'shared', 'bench', 'gen_workloads.py');
    if (existsSync(gen) && (wanted('big-1000') || wanted('big-1000-zoom'))) {
      execFileSync('python3', [gen, '--out', wl, 'big', '1000'], { stdio: 'ignore' });
      if (wanted('big-1000')) await shot(join(wl, 'big-1000'), 'big-1000');
      if (wanted('big-1000-zoom')) await shot(join(wl, 'big-1000'), 'big-1000-zoom', async (page) => {
        await page.evaluate(() => {
          const s = window.__rafcon.store;
          const lay = s.layout(s.machine);
          const deep = lay.nodes.filter((n) => n.depth === 4 && n.container)[0] ?? lay.nodes.at(-1);
          s.select([{ type: 'state', path: deep.path }]);
          window.__rafcon.actions.canvas.focus(deep.parent.path);
        });
      });
    }
  }
} finally {
  await browser.close();
}
