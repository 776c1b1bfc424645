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

test('breakpoints are disabled and enabled from the canvas and the tree; the held state is shown and cleared on resume', async () => {
  const s = await session();
  const { page } = s;
  const bp = () => storeEval(page, (x) => x.machine.breakpoints.find((b) => b.path === 'CNTDMO/CHECKC') ?? null);
  const menu = async (label) => {
    const g = await nodeGeom(page, 'CNTDMO/CHECKC');
    const at = await canvasPoint(page, { x: g.x + g.w / 2, y: g.y + g.h * 0.7 });
    await page.mouse.click(at.x, at.y, { button: 'right' });
    await page.click(`[data-testid=context-menu] >> text=${label}`);
  };
  try {
    await menu('Set breakpoint');
    await waitFor(async () => (await bp())?.enabled === true, { what: 'the breakpoint' });
    // disabled from the canvas: it stays, drawn as a ring in the tree
    await menu('Disable breakpoint');
    await waitFor(async () => (await bp())?.enabled === false, { what: 'the disabled breakpoint' });
    await page.waitForSelector('[data-testid=tree-row][data-path="CNTDMO/CHECKC"] [data-testid=bp].off');
    // enabled again by clicking its mark in the tree
    await page.click('[data-testid=tree-row][data-path="CNTDMO/CHECKC"] [data-testid=bp]');
    await waitFor(async () => (await bp())?.enabled === true, { what: 'the enabled breakpoint' });
    await page.waitForSelector('[data-testid=tree-row][data-path="CNTDMO/CHECKC"] [data-testid=bp].on');

    await page.click('[data-testid=exec-start]');
    await waitFor(async () => (await mode(page)) === 'PAUSED', { timeout: 15000, what: 'the pause at the breakpoint' });
    // the toolbar and the tree show which state the execution holds before
    await page.waitForSelector('[data-testid=held-info][data-breakpoint=yes] >> text=before Check', { timeout: 5000 });
    await page.waitForSelector('[data-testid=tree-row][data-path="CNTDMO/CHECKC"] [data-testid=held-mark]');
    assert.equal(await storeEval(page, (x) => x.machine.held), 'CNTDMO/CHECKC');

    // step back: the server's answer appears as a message
    await page.click('[data-testid=exec-step-back]');
    await page.waitForSelector('.toast >> text=/^step back: /', { timeout: 5000 });

    // a disabled breakpoint no longer holds: disable it, resume, and the run goes to its end
    await page.click('[data-testid=tree-row][data-path="CNTDMO/CHECKC"] [data-testid=bp]');
    await waitFor(async () => (await bp())?.enabled === false, { what: 'disabled while held' });
    await page.evaluate(() => {
      const st = window.__rafcon.store;
      window.__modes = [];
      st.subscribe(() => window.__modes.at(-1) !== st.machine.execution.mode && window.__modes.push(st.machine.execution.mode));
    });
    await page.click('[data-testid=exec-start]'); // resumes
    await page.waitForSelector('[data-testid=held-info]', { state: 'detached', timeout: 5000 });
    await page.waitForSelector('[data-testid=held-mark]', { state: 'detached' });
    await waitFor(async () => (await mode(page)) === 'FINISHED', { timeout: 30000, what: 'the end of the run past the disabled breakpoint' });
    const modes = await page.evaluate(() => window.__modes);
    assert.ok(!modes.includes('PAUSED'), `no more holds: ${modes}`);
    const checks = await storeEval(page, (x) => x.machine.runs.at(-1).items.filter((i) => i.type === 'call' && i.path === 'CNTDMO/CHECKC').length);
    assert.ok(checks >= 1, `Check ran after the resume (${checks} times)`);
  } finally {
    await s.close();
  }
});

test('state status colours: a finished state waits (yellow) until its successor is chosen, running states are green', async () => {
  const s = await session();
  const { page } = s;
  try {
    // record every status the client shows for Init while the machine runs
    await page.evaluate(() => {
      const st = window.__rafcon.store;
      window.__seen = [];
      st.subscribe(() => {
        const m = st.machine;
        const k = m.active.has('CNTDMO/INITAA') ? 'active' : m.waiting.has('CNTDMO/INITAA') ? 'waiting' : 'inactive';
        if (window.__seen.at(-1) !== k) window.__seen.push(k);
      });
    });
    await page.click('[data-testid=exec-start]');
    await waitFor(async () => (await mode(page)) === 'FINISHED', { timeout: 30000, what: 'the end of the run' });
    const seen = await page.evaluate(() => window.__seen);
    assert.ok(seen.includes('active'), seen.join());
    assert.equal(seen.at(-1), 'inactive', `nothing stays coloured after the run: ${seen}`);
    assert.equal(await storeEval(page, (x) => x.machine.active.size + x.machine.waiting.size), 0);
    // the tree row class follows the same state
    await page.waitForSelector('[data-testid=tree-row].active', { state: 'detached' });
  } finally {
    await s.close();
  }
});

test('execution history: “from here” sends start_from_history with the item and shows the server’s answer', async () => {
  const s = await session();
  const { page } = s;
  const sent = [];
  page.on('websocket', (ws) => ws.on('framesent', (f) => typeof f.payload === 'string' && f.payload.includes('start_from_history') && sent.push(JSON.parse(f.payload))));
  try {
    // the websocket opened before the listener: reconnect so that its frames are seen
    await page.reload();
    await page.waitForSelector('[data-testid=link].link-connected', { timeout: 15000 });
    await page.click('[data-testid=exec-start]');
    await waitFor(async () => (await mode(page)) === 'FINISHED', { timeout: 30000, what: 'the end of the run' });
    await page.click('[data-tab=execution]');
    const check = '[data-testid=history-item]:has-text("Check") [data-testid=history-start-from]';
    await page.waitForSelector(check, { timeout: 10000 });
    const runs = await storeEval(page, (x) => x.machine.runs.length);
    await page.click(`${check} >> nth=0`);
    await waitFor(() => sent.length > 0, { what: 'the command' });
    assert.equal(sent[0].machine_id, await storeEval(page, (x) => x.machine.id));
    assert.equal(typeof sent[0].item, 'number', 'the history item id is sent as the server gave it');
    assert.equal(typeof sent[0].run_id, 'string');
    // either a new run starts from Check (Init is not run again) or the server's refusal is shown
    const outcome = await waitFor(
      async () => ((await storeEval(page, (x, n) => x.machine.runs.length > n, runs)) ? 'run' : (await page.$('.toast >> text=/^start from history: /')) ? 'refused' : null),
      { timeout: 15000, what: 'a new run or the server’s answer' },
    );
    if (outcome === 'run') {
      // the new run holds right before Check (protocol.md); resumed, it runs on to the end without Init
      await page.waitForSelector('[data-testid=held-info] >> text=before Check', { timeout: 15000 });
      await page.click('[data-testid=exec-start]');
      await waitFor(async () => (await mode(page)) === 'FINISHED', { timeout: 30000, what: 'the end of the run from the history' });
      const paths = await storeEval(page, (x) => x.machine.runs.at(-1).items.map((i) => i.path));
      assert.ok(paths.includes('CNTDMO/CHECKC') && !paths.includes('CNTDMO/INITAA'), paths.join());
    }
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
    // the toolbar names the state the step holds before
    await page.waitForSelector('[data-testid=held-info][data-breakpoint=no] >> text=before', { timeout: 5000 });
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
    // as in RAFCON, the engine's mode stays RUN_TO_SELECTED_STATE while it holds; the toolbar shows PAUSED then
    await waitFor(
      async () =>
        (await storeEval(page, (x) => x.machine.execution.mode)) === 'RUN_TO_SELECTED_STATE' &&
        (await storeEval(page, (x) => x.machine.held)) === 'CNTDMO/REPORT' &&
        (await mode(page)) === 'PAUSED',
      { timeout: 20000, what: 'the hold before Report' },
    );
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

test('a script that adds a state to its machine while it runs: the tree, the canvas and the history show it, and it is nobody’s to undo', async () => {
  const s = await session('self_editing');
  const { page } = s;
  try {
    await page.click('[data-testid=exec-start]');
    await waitFor(async () => (await mode(page)) === 'FINISHED', { timeout: 30000, what: 'the end of the run' });
    assert.equal(await storeEval(page, (x) => x.machine.runs.at(-1)?.outcome?.name), 'success', 'the added state led to the outcome');
    const row = await page.waitForSelector('[data-testid=tree-row]:has-text("Added")', { timeout: 5000 });
    const path = await row.getAttribute('data-path');
    assert.match(path, /^SELFED\/\w+$/);
    assert.ok(await nodeGeom(page, path), 'the added state is drawn on the canvas');
    assert.ok(await storeEval(page, (x) => x.logs.some((l) => /the added state ran/.test(l.message))), 'the added state ran in this run');
    await page.waitForSelector('[data-testid=dirty]', { timeout: 5000 });
    await page.click('[data-tab=history]');
    await page.waitForSelector('text=— the running machine', { timeout: 5000 });
    const edits = await storeEval(page, (x) => x.machine.mods.filter((m) => m.by === 'script').length);
    assert.equal(edits, 3, 'add_state and two add_transition calls');
    // the running machine's edits belong to no user's undo
    assert.equal(await storeEval(page, (x) => x.machine.undo.length), 0);
    assert.equal(await page.isDisabled('[data-testid=hist-undo]'), true);
  } finally {
    await s.close();
  }
});

test('replays a finished run on the canvas item by item: the states active then light up, with their values then', async () => {
  const s = await session();
  const { page } = s;
  try {
    await page.click('[data-testid=exec-start]');
    await waitFor(async () => (await mode(page)) === 'FINISHED', { timeout: 30000, what: 'the end of the run' });
    await page.click('[data-tab=execution]');
    await page.click('[data-testid=replay-start]');
    await page.waitForSelector('[data-testid=replay-bar]');
    const n = await storeEval(page, (x) => x.replay.items.length);
    assert.ok(n >= 8, `${n} items`);
    assert.match(await page.textContent('[data-testid=replay-position]'), new RegExp(`^1 / ${n}: → counter demo`));
    assert.deepEqual(await storeEval(page, (x) => [...x.shown(x.machine).active]), ['CNTDMO'], 'at the first item only the root runs');
    // forward to the first call of Increment: it is active in the tree, selected, and shows the inputs it had
    for (let i = 0; i < n; i++) {
      const it = await storeEval(page, (x) => x.replay.items[x.replay.index]);
      if (it.type === 'call' && it.path === 'CNTDMO/INCRBB') break;
      await page.click('[data-testid=replay-next]');
    }
    await page.waitForSelector('[data-testid=history-item].current');
    await page.click('[data-tab=tree]');
    await page.waitForSelector('[data-testid=tree-row].active[data-path="CNTDMO/INCRBB"]');
    assert.deepEqual(await storeEval(page, (x) => x.selectedStatePaths()), ['CNTDMO/INCRBB']);
    assert.deepEqual(await storeEval(page, (x) => x.shown(x.machine).values.get('CNTDMO/INCRBB').inputs), { n: 0 });
    // the slider's end: the run is over, nothing is active
    await page.fill('[data-testid=replay-slider]', String(n - 1));
    await waitFor(async () => (await storeEval(page, (x) => x.replay.index)) === n - 1, { what: 'the last item' });
    assert.deepEqual(await storeEval(page, (x) => [...x.shown(x.machine).active]), []);
    assert.equal(await page.$('[data-testid=tree-row].active'), null);
    // ending the replay shows the live execution again; a new run ends a replay by itself
    await page.click('[data-testid=replay-end]');
    await page.waitForSelector('[data-testid=replay-bar]', { state: 'detached' });
    await page.click('[data-tab=execution]');
    await page.click('[data-testid=replay-start]');
    await page.waitForSelector('[data-testid=replay-bar]');
    await page.click('[data-testid=exec-start]');
    await page.waitForSelector('[data-testid=replay-bar]', { state: 'detached', timeout: 10000 });
    await waitFor(async () => (await mode(page)) === 'FINISHED', { timeout: 30000, what: 'the end of the second run' });
  } finally {
    await s.close();
  }
});
