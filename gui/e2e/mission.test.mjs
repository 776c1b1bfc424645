// End-to-end: mission control — live highlighting, stepping, breakpoints, several browsers, link loss and recovery.
import assert from 'node:assert/strict';
import { after, before, test } from 'node:test';
import { canvasPoint, fixtureFolder, launchBrowser, nodeGeom, openGui, startServer, storeEval, waitFor } from './harness.mjs';

let browser;
before(async () => {
  browser = await launchBrowser();
});
after(async () => {
  await browser?.close();
});

async function session(name = 'counter', opts) {
  const dir = fixtureFolder(name);
  const srv = await startServer([dir], opts);
  const gui = await openGui(browser, srv.url);
  await waitFor(() => storeEval(gui.page, (s) => !!s.machine), { what: 'the machine' });
  return { dir, srv, ...gui, close: async () => (await gui.context.close(), await srv.stop()) };
}

const mode = (page) => page.textContent('[data-testid=engine-mode]');
/** After a stop the mode is STOPPED until the root has finished, then FINISHED (spec 5.10); the run ended preempted. */
const stoppedRun = async (page) =>
  /STOPPED|FINISHED/.test(await mode(page)) && (await storeEval(page, (x) => x.machine.runs.at(-1)?.outcome?.name)) === 'preempted';
const active = (page) => storeEval(page, (s) => [...s.machine.active]);

test('runs the machine with live highlighting on the canvas and in the tree, then finishes', async () => {
  const s = await session();
  const { page } = s;
  try {
    await page.click('[data-testid=exec-start]');
    // an execution state lights up in the tree and on the canvas
    await page.waitForSelector('[data-testid=tree-row].active[data-path^="CNTDMO/"]', { timeout: 10000 });
    const now = await active(page);
    assert.ok(now.includes('CNTDMO'), `active: ${now}`);
    assert.match(await mode(page), /STARTED|RUN/);
    // the selected running state shows its port values
    const running = now.find((p) => p !== 'CNTDMO');
    await page.click(`[data-testid=tree-row][data-path="${running}"]`);
    await page.waitForSelector('[data-testid=live-values]');
    await waitFor(async () => (await mode(page)) === 'FINISHED', { timeout: 30000, what: 'the end of the run' });
    assert.deepEqual(await active(page), []);
    // the execution history shows calls and returns; clicking one selects the state
    await page.click('[data-tab=execution]');
    await page.waitForSelector('[data-testid=history-item]');
    const n = await page.$$eval('[data-testid=history-item]', (l) => l.length);
    assert.ok(n >= 8, `${n} history items`);
    await page.click('[data-testid=history-item] >> nth=1');
    const sel = await storeEval(page, (x) => x.selectedStatePaths());
    assert.equal(sel.length, 1);
    // and log lines of the run arrived
    assert.ok((await storeEval(page, (x) => x.logs.length)) > 0, 'log lines');
  } finally {
    await s.close();
  }
});

test('a breakpoint toggled on the canvas holds the execution before the state; resume and stop work', async () => {
  const s = await session();
  const { page } = s;
  try {
    // right-click the state on the canvas and set the breakpoint from the context menu
    const g = await nodeGeom(page, 'CNTDMO/CHECKC');
    const at = await canvasPoint(page, { x: g.x + g.w / 2, y: g.y + g.h * 0.7 });
    await page.mouse.click(at.x, at.y, { button: 'right' });
    await page.click('[data-testid=context-menu] >> text=Set breakpoint');
    await waitFor(() => storeEval(page, (x) => x.machine.breakpoints.some((b) => b.path === 'CNTDMO/CHECKC')), { what: 'the breakpoint' });
    await page.waitForSelector('[data-testid=tree-row][data-path="CNTDMO/CHECKC"] .bp');
    await page.click('[data-testid=exec-start]');
    await waitFor(async () => (await mode(page)) === 'PAUSED', { timeout: 15000, what: 'the pause at the breakpoint' });
    const act = await active(page);
    assert.ok(!act.includes('CNTDMO/CHECKC'), 'the state did not start');
    assert.ok(act.includes('CNTDMO'), 'its parent is still active');
    await page.click('[data-testid=exec-start]'); // resumes
    await waitFor(async () => (await active(page)).includes('CNTDMO/CHECKC'), { what: 'Check running' });
    await page.click('[data-testid=exec-stop]');
    await waitFor(() => stoppedRun(page), { what: 'the stopped run' });
    // the toolbar button removes the breakpoint of the selected state again
    await page.click('[data-testid=tree-row][data-path="CNTDMO/CHECKC"]');
    await page.click('[data-testid=toggle-breakpoint]');
    await waitFor(() => storeEval(page, (x) => x.machine.breakpoints.length === 0), { what: 'no breakpoint' });
  } finally {
    await s.close();
  }
});

test('step mode: each step into runs one more state', async () => {
  const s = await session();
  const { page } = s;
  try {
    await page.click('[data-testid=exec-step-into]');
    await waitFor(async () => /STEP|FORWARD|PAUSED/.test(await mode(page)), { what: 'step mode' });
    const seen = new Set();
    for (let i = 0; i < 4; i++) {
      await page.click('[data-testid=exec-step-into]');
      await page.waitForTimeout(900);
      for (const p of await storeEval(page, (x) => x.machine.runs.at(-1)?.items.map((it) => it.path) ?? [])) seen.add(p);
    }
    assert.ok(seen.has('CNTDMO/INITAA'), [...seen].join());
    assert.ok(seen.size >= 3, `states seen: ${[...seen]}`);
    assert.notEqual(await mode(page), 'FINISHED');
    await page.click('[data-testid=exec-stop]');
    await waitFor(() => stoppedRun(page), { what: 'the stopped run' });
  } finally {
    await s.close();
  }
});

test('two browsers on one server see each other’s edits and the same execution, live', async () => {
  const s = await session();
  const b = await openGui(browser, s.srv.url);
  try {
    await waitFor(() => storeEval(b.page, (x) => !!x.machine), { what: 'second client' });
    // A renames, B sees it
    await s.page.click('[data-testid=tree-row][data-path="CNTDMO/INITAA"]');
    await s.page.fill('[data-testid=state-name]', 'Start counting');
    await s.page.press('[data-testid=state-name]', 'Enter');
    await b.page.waitForSelector('[data-testid=tree-row][data-path="CNTDMO/INITAA"] >> text=Start counting', { timeout: 10000 });
    // B adds an outcome at the same time as A edits a description: both edits survive
    await b.page.click('[data-testid=tree-row][data-path="CNTDMO/CHECKC"]');
    await Promise.all([
      b.page.click('[data-testid=add-outcome]'),
      s.page.fill('[data-testid=state-description]', 'counts up').then(() => s.page.click('[data-testid=state-name]')),
    ]);
    await waitFor(() => storeEval(s.page, (x) => Object.keys(x.machine.model.root.kind.states.CHECKC.outcomes).length === 5), { what: 'A sees B’s outcome' });
    await waitFor(() => storeEval(b.page, (x) => x.machine.model.root.kind.states.INITAA.description === 'counts up'), { what: 'B sees A’s description' });
    // A starts, B sees the running states
    await s.page.click('[data-testid=exec-start]');
    await b.page.waitForSelector('[data-testid=tree-row].active[data-path^="CNTDMO/"]', { timeout: 10000 });
    assert.match(await b.page.textContent('[data-testid=engine-mode]'), /STARTED|RUN/);
    await b.page.click('[data-testid=exec-stop]');
    await waitFor(() => stoppedRun(s.page), { what: 'A sees B’s stop' });
  } finally {
    await b.context.close();
    await s.close();
  }
});

test('the connection indicator shows link loss and recovers by itself; events missed meanwhile arrive', async () => {
  const s = await session();
  const { page } = s;
  try {
    assert.match(await page.textContent('[data-testid=link]'), /connected/);
    await page.evaluate(() => window.__rafcon.client.dropLink());
    await page.waitForSelector('[data-testid=link].link-reconnecting', { timeout: 5000 });
    await page.waitForSelector('[data-testid=link].link-connected', { timeout: 15000 });
    // a second client edits while this one is away: it catches up after reconnecting
    const other = await openGui(browser, s.srv.url);
    await page.evaluate(() => {
      // simulate a longer outage: block reconnects for a while
      const c = window.__rafcon.client;
      c.__open = c.open;
      c.open = function () {
        setTimeout(() => c.__open.call(c), 1500);
      };
      c.dropLink();
    });
    await page.waitForSelector('[data-testid=link].link-reconnecting', { timeout: 5000 });
    await other.page.evaluate(() => window.__rafcon.store.edit('m1', { op: 'set_name', path: 'CNTDMO/CHECKC', name: 'Checked while away' }));
    await page.waitForSelector('[data-testid=link].link-connected', { timeout: 15000 });
    await waitFor(() => storeEval(page, (x) => x.machine.model.root.kind.states.CHECKC.name === 'Checked while away'), { what: 'the missed edit' });
    await other.context.close();
  } finally {
    await s.close();
  }
});

const runPaths = (page) => storeEval(page, (x) => x.machine.runs.at(-1)?.items.map((it) => it.path) ?? []);

test('run to, run only and start from the selected state', async () => {
  const s = await session();
  const { page } = s;
  try {
    // run to: execution holds before Report
    await page.click('[data-testid=tree-row][data-path="CNTDMO/REPORT"]');
    await page.click('[data-testid=exec-run-to]');
    await waitFor(async () => (await mode(page)) === 'PAUSED', { timeout: 20000, what: 'the hold before Report' });
    let paths = await runPaths(page);
    assert.ok(paths.includes('CNTDMO/CHECKC'), paths.join());
    assert.ok(!paths.includes('CNTDMO/REPORT'), 'Report has not started');
    await page.click('[data-testid=exec-stop]');
    await waitFor(async () => /STOPPED|FINISHED/.test(await mode(page)), { what: 'stopped' });
    const runs = () => storeEval(page, (x) => x.machine.runs.length);
    const finishedRun = async (n) => (await runs()) > n && (await storeEval(page, (x) => x.machine.runs.at(-1).finished !== null));
    // run only: just Check runs
    await page.click('[data-testid=tree-row][data-path="CNTDMO/CHECKC"]');
    let n = await runs();
    await page.click('[data-testid=exec-run-only]');
    await waitFor(() => finishedRun(n), { timeout: 20000, what: 'the single run' });
    paths = await runPaths(page);
    assert.ok(paths.includes('CNTDMO/CHECKC'), paths.join());
    assert.ok(!paths.includes('CNTDMO/INITAA') && !paths.includes('CNTDMO/REPORT'), paths.join());
    await waitFor(async () => /STOPPED|FINISHED/.test(await mode(page)), { what: 'the end of the single run' });
    // start from Check: Init is skipped, the rest runs to the end
    n = await runs();
    await page.click('[data-testid=exec-start-from]');
    await waitFor(async () => (await runs()) > n && (await runPaths(page)).includes('CNTDMO/REPORT'), { timeout: 20000, what: 'Report after Check' });
    paths = await runPaths(page);
    assert.ok(!paths.includes('CNTDMO/INITAA'), paths.join());
    await page.click('[data-testid=exec-stop]');
  } finally {
    await s.close();
  }
});

test('roles: a viewer watches but can neither edit nor control the execution', async () => {
  const { writeFileSync, mkdtempSync } = await import('node:fs');
  const { tmpdir } = await import('node:os');
  const { join } = await import('node:path');
  const tf = join(mkdtempSync(join(tmpdir(), 'rafcon-tokens-')), 'tokens');
  writeFileSync(tf, '# roles for the e2e test\nviewer viewer0123456789\noperator operator0123456789\n');
  const dir = fixtureFolder('counter');
  const srv = await startServer([dir], { extraArgs: ['--token-file', tf] });
  const viewerUrl = srv.url.replace(/token=[^&]+/, 'token=viewer0123456789');
  const v = await openGui(browser, viewerUrl);
  const e = await openGui(browser, srv.url);
  try {
    await waitFor(() => storeEval(v.page, (x) => !!x.machine), { what: 'the machine' });
    assert.equal(await v.page.textContent('[data-testid=role]'), 'viewer');
    assert.equal(await v.page.isDisabled('[data-testid=exec-start]'), true);
    assert.equal(await v.page.isDisabled('[data-testid=add-execution]'), true);
    await v.page.click('[data-testid=tree-row][data-path="CNTDMO/INITAA"]');
    await v.page.fill('[data-testid=state-name]', 'not allowed');
    await v.page.press('[data-testid=state-name]', 'Enter');
    await v.page.waitForSelector('.toast.error');
    // the editor's changes still reach the viewer
    await waitFor(() => storeEval(e.page, (x) => !!x.machine), { what: 'the editor' });
    await e.page.evaluate(() => window.__rafcon.store.edit('m1', { op: 'set_name', path: 'CNTDMO/CHECKC', name: 'Check by editor' }));
    await waitFor(() => storeEval(v.page, (x) => x.machine.model.root.kind.states.CHECKC.name === 'Check by editor'), { what: 'the viewer sees the edit' });
    assert.equal(await storeEval(v.page, (x) => x.machine.model.root.kind.states.INITAA.name), 'Init');
  } finally {
    await v.context.close();
    await e.context.close();
    await srv.stop();
  }
});
