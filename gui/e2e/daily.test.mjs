// End-to-end: the rough edges a daily user hits (issue #16) — menus inside the window, a big tree, the execution
// history as a tree of calls, the log view of the selected machine, the "run to" mode.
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

async function session(dirs, opts = {}) {
  const srv = await startServer(dirs);
  const gui = await openGui(browser, srv.url, opts);
  await waitFor(() => storeEval(gui.page, (s) => !!s.machine), { what: 'the machine' });
  return { srv, ...gui, close: async () => (await gui.context.close(), await srv.stop()) };
}

const mode = (page) => page.textContent('[data-testid=engine-mode]');
const clickTree = (page, path) => page.click(`[data-testid=tree-row][data-path="${path}"]`);

/**
 * Makes, in the server the page is connected to, a machine of `n` execution states side by side in the root plus one
 * hierarchy with a few children (new_machine, then one batch of add_state edits); resolves with its root id.
 */
async function wideMachine(page, n) {
  return page.evaluate(async (n) => {
    const store = window.__rafcon.store;
    const outcomes = { 0: { id: 0, name: 'success' }, '-1': { id: -1, name: 'aborted' }, '-2': { id: -2, name: 'preempted' } };
    const exec = (id, name) => ({
      id, name, description: null, outcomes, input_data_ports: {}, output_data_ports: {}, semantic_data: {}, meta: {},
      kind: { type: 'execution', script: 'def execute(self, inputs, outputs, gvm):\n    return 0\n' },
    });
    const hier = (id, name, kids) => ({
      ...exec(id, name),
      kind: { type: 'hierarchy', states: Object.fromEntries(kids.map((k) => [k.id, k])), transitions: {}, data_flows: {}, scoped_variables: {} },
    });
    const { machine_id } = await store.send('new_machine', { name: 'wide' });
    while (!store.machines.has(machine_id)) await new Promise((r) => setTimeout(r, 20));
    const root = store.machines.get(machine_id).model.root.id;
    const id = (i) => `S${String(i).padStart(5, '0')}`;
    const kids = Array.from({ length: n }, (_, i) => exec(id(i), `State ${i}`));
    kids.push(hier('INNERH', 'Inner', [exec('INNERA', 'Inner A'), exec('INNERB', 'Inner B')]));
    await store.send('edit', { machine_id, edit: { op: 'batch', edits: kids.map((state) => ({ op: 'add_state', parent: root, state })) } });
    return root;
  }, n);
}

test('the right-click menu of a state in the lower right corner lies inside the window, every item reachable; Escape closes it', async () => {
  const s = await session([fixtureFolder('counter')], { viewport: { width: 1200, height: 700 } });
  const { page } = s;
  try {
    // the state fills the view: its lower right corner is near the canvas's
    await page.evaluate(() => window.__rafconCanvas.focus('CNTDMO/INCRBB'));
    await page.waitForTimeout(300);
    const g = await nodeGeom(page, 'CNTDMO/INCRBB');
    const canvas = await page.locator('[data-testid=editor-canvas]').boundingBox();
    const corner = await canvasPoint(page, { x: g.x + g.w * 0.97, y: g.y + g.h * 0.97 });
    const at = { x: Math.min(corner.x, canvas.x + canvas.width - 5), y: Math.min(corner.y, canvas.y + canvas.height - 5) };
    assert.ok(at.y > 700 / 2, `the pointer is in the lower half (${at.y})`);
    await page.mouse.click(at.x, at.y, { button: 'right' });
    const menu = page.locator('[data-testid=context-menu]');
    await menu.waitFor();
    assert.ok(await page.isEnabled('[data-testid=context-menu] >> text=Add outcome'), 'the menu is the state’s');
    const box = await waitFor(async () => {
      const b = await menu.boundingBox();
      return b && (await menu.evaluate((e) => getComputedStyle(e).visibility)) === 'visible' ? b : null;
    }, { what: 'the menu placed' });
    assert.ok(box.x >= 0 && box.y >= 0 && box.x + box.width <= 1200 && box.y + box.height <= 700, `menu at ${JSON.stringify(box)}`);
    // every item can be seen and clicked: the last one too (scrolled into the menu's view if need be)
    const items = await menu.locator('button').count();
    assert.ok(items >= 20, `${items} items`);
    const last = menu.locator('button').last();
    await last.scrollIntoViewIfNeeded();
    const lb = await last.boundingBox();
    assert.ok(lb.y >= 0 && lb.y + lb.height <= 700, `last item at ${JSON.stringify(lb)}`);
    await page.keyboard.press('Escape');
    await menu.waitFor({ state: 'detached', timeout: 2000 });
    // Escape closed only the menu: the state stays selected
    assert.deepEqual(await storeEval(page, (x) => x.selectedStatePaths()), ['CNTDMO/INCRBB']);
  } finally {
    await s.close();
  }
});

test('a tree of 400 states draws only the rows in view; a state selected on the canvas side is scrolled into view', async () => {
  const s = await session([fixtureFolder('counter')]);
  const { page } = s;
  try {
    const R = await wideMachine(page, 400);
    await page.waitForSelector(`[data-testid=tree-row][data-path="${R}/S00000"]`);
    assert.equal(Number(await page.getAttribute('[data-testid=state-tree]', 'data-rows')), 402);
    const drawn = await page.$$eval('[data-testid=tree-row]', (r) => r.length);
    assert.ok(drawn < 100, `${drawn} rows drawn`);
    assert.equal(await page.$(`[data-testid=tree-row][data-path="${R}/S00390"]`), null, 'a row far below is not drawn');
    // selected elsewhere (as a click on the canvas does): the tree scrolls to it, and a click there selects it
    await storeEval(page, (x, p) => x.select([{ type: 'state', path: p }]), `${R}/S00390`);
    const row = page.locator(`[data-testid=tree-row][data-path="${R}/S00390"]`);
    await row.waitFor({ timeout: 5000 });
    const rb = await row.boundingBox();
    const pb = await page.locator('.left .panelbody').boundingBox();
    assert.ok(rb.y >= pb.y && rb.y + rb.height <= pb.y + pb.height, `row ${JSON.stringify(rb)} in panel ${JSON.stringify(pb)}`);
    assert.match(await row.getAttribute('class'), /\bsel\b/);
    // scrolling the panel by hand draws the rows that come into view
    await page.locator('.left .panelbody').evaluate((e) => (e.scrollTop = 0));
    await page.waitForSelector(`[data-testid=tree-row][data-path="${R}"]`);
    const third = await page.$$eval('[data-testid=tree-row]', (r) => r[2].dataset.path);
    assert.notEqual(third, `${R}/S00390`);
    await clickTree(page, third);
    assert.deepEqual(await storeEval(page, (x) => x.selectedStatePaths()), [third]);
    // a container far down, its children folded: they appear once it is expanded
    await storeEval(page, (x, p) => x.select([{ type: 'state', path: p }]), `${R}/INNERH`);
    await page.click(`[data-testid=tree-row][data-path="${R}/INNERH"] .twisty`);
    await page.waitForSelector(`[data-testid=tree-row][data-path="${R}/INNERH/INNERB"]`);
  } finally {
    await s.close();
  }
});

test('the execution history shows a run as a tree of calls; folding a call hides the calls inside it; a run-only run is listed too', async () => {
  const s = await session([fixtureFolder('counter')]);
  const { page } = s;
  try {
    await page.click('[data-testid=exec-start]');
    await waitFor(async () => (await mode(page)) === 'FINISHED', { timeout: 30000, what: 'the end of the run' });
    await page.click('[data-tab=execution]');
    const tree = page.locator('[data-testid=call-tree]').first();
    await tree.locator('[data-testid=history-item]').first().waitFor();
    const rows = () => tree.locator('[data-testid=history-item]').evaluateAll((l) => l.map((e) => ({ path: e.dataset.path, indent: parseFloat(e.style.paddingLeft) })));
    const all = await rows();
    // the root's call on top, the calls of its children indented below it, each with the outcome it returned
    assert.equal(all[0].path, 'CNTDMO');
    const inc = all.filter((r) => r.path === 'CNTDMO/INCRBB');
    assert.ok(inc.length >= 2, `Increment called ${inc.length} times`);
    assert.ok(inc.every((r) => r.indent > all[0].indent), 'calls of children are nested in the root’s call');
    const inner = all.find((r) => r.path === 'CNTDMO/REPORT/LOGRES');
    const report = all.find((r) => r.path === 'CNTDMO/REPORT');
    assert.ok(inner.indent > report.indent, 'a grandchild is nested deeper than its parent');
    assert.match(await tree.locator('[data-testid=history-item][data-path="CNTDMO/INCRBB"] [data-testid=call-outcome]').first().textContent(), /success/);
    // folding the root's call leaves the root alone
    await tree.locator('[data-testid=call-fold]').first().click();
    await waitFor(async () => (await rows()).length === 1, { what: 'the folded tree' });
    // run only one state: the run is listed with that state's call on top
    await page.click('[data-tab=tree]');
    await clickTree(page, 'CNTDMO/CHECKC');
    await page.click('[data-testid=exec-run-only]');
    await page.click('[data-tab=execution]');
    await waitFor(async () => (await storeEval(page, (x) => x.machine.runs.length)) === 2 && (await storeEval(page, (x) => !!x.machine.runs.at(-1).finished)), { timeout: 20000, what: 'the run-only run' });
    await waitFor(async () => (await page.locator('[data-testid=run]').count()) === 2, { what: 'two runs listed' });
    const newest = page.locator('[data-testid=call-tree]').first();
    await newest.locator('[data-testid=history-item]').first().waitFor();
    const top = await newest.locator('[data-testid=history-item]').evaluateAll((l) => l.map((e) => e.dataset.path));
    assert.ok(top.includes('CNTDMO/CHECKC'), `run-only run shows ${top}`);
    assert.ok(!top.includes('CNTDMO/INITAA'), `only the state run: ${top}`);
  } finally {
    await s.close();
  }
});

test('the log view shows the selected machine’s lines only, naming states by their names inside the machine', async () => {
  const s = await session([fixtureFolder('counter'), fixtureFolder('counter')]);
  const { page } = s;
  try {
    const ids = await storeEval(page, (x) => x.order);
    assert.equal(ids.length, 2);
    await page.click(`[data-testid=tab-${ids[0]}]`);
    await page.click('[data-testid=exec-start]');
    await waitFor(async () => (await mode(page)) === 'FINISHED', { timeout: 30000, what: 'the end of the run' });
    const lines = () => page.locator('[data-testid=log-line]').allTextContents();
    const first = await waitFor(async () => {
      const l = await lines();
      return l.some((t) => t.includes('counting')) ? l : null;
    }, { what: 'the run’s log lines' });
    // a line of the Increment state names it by name, not by its path of ids
    const counting = first.find((t) => t.includes('counting'));
    assert.match(counting, /Increment/);
    assert.doesNotMatch(counting, /CNTDMO|INCRBB/);
    // the other machine has not run: none of these lines are shown for it
    await page.click(`[data-testid=tab-${ids[1]}]`);
    await waitFor(async () => !(await lines()).some((t) => t.includes('counting')), { what: 'the other machine’s log view' });
    await page.click(`[data-testid=tab-${ids[0]}]`);
    await waitFor(async () => (await lines()).some((t) => t.includes('counting')), { what: 'the first machine’s lines again' });
  } finally {
    await s.close();
  }
});

test('"run to" shows its mode while running to the target, and paused once the execution holds there', async () => {
  const s = await session([fixtureFolder('counter')]);
  const { page } = s;
  try {
    await clickTree(page, 'CNTDMO/REPORT');
    await page.click('[data-testid=exec-run-to]');
    // Init, Increment and Check take 0.3 s each at least: the mode is shown while it runs there
    await waitFor(async () => (await mode(page)) === 'RUN_TO_SELECTED_STATE', { timeout: 5000, what: 'the run-to mode' });
    await page.waitForSelector('[data-testid=tree-row][data-path="CNTDMO/REPORT"] [data-testid=held-mark]', { timeout: 30000 });
    assert.equal(await mode(page), 'PAUSED');
    await page.click('[data-testid=exec-stop]');
    await waitFor(async () => /STOPPED|FINISHED/.test(await mode(page)), { timeout: 15000, what: 'the stop' });
  } finally {
    await s.close();
  }
});

test('the side panels and the log panel are resized by dragging their edge and folded, and keep that after a reload', async () => {
  const s = await session([fixtureFolder('counter')], { viewport: { width: 1400, height: 800 } });
  const { page } = s;
  try {
    const width = async (sel) => (await page.locator(sel).boundingBox()).width;
    const left0 = await width('[data-testid=panel-left]');
    const canvas0 = await width('[data-testid=editor-canvas]');
    const sp = await page.locator('[data-testid=split-left]').boundingBox();
    await page.mouse.move(sp.x + sp.width / 2, sp.y + 200);
    await page.mouse.down();
    await page.mouse.move(sp.x + sp.width / 2 + 150, sp.y + 200, { steps: 5 });
    await page.mouse.up();
    const left1 = await width('[data-testid=panel-left]');
    assert.ok(Math.abs(left1 - left0 - 150) < 3, `left panel ${left0} → ${left1}`);
    // the log panel taller: dragged up by 200 px
    const h0 = (await page.locator('[data-testid=panel-bottom]').boundingBox()).height;
    const sb = await page.locator('[data-testid=split-bottom]').boundingBox();
    await page.mouse.move(sb.x + 300, sb.y + sb.height / 2);
    await page.mouse.down();
    await page.mouse.move(sb.x + 300, sb.y + sb.height / 2 - 200, { steps: 5 });
    await page.mouse.up();
    const h1 = (await page.locator('[data-testid=panel-bottom]').boundingBox()).height;
    assert.ok(Math.abs(h1 - h0 - 200) < 3, `log panel ${h0} → ${h1}`);
    // folding the right panel gives its room to the canvas
    await page.click('[data-testid=fold-right]');
    await waitFor(async () => (await width('[data-testid=panel-right]')) < 30, { what: 'the folded right panel' });
    await waitFor(async () => (await width('[data-testid=editor-canvas]')) > canvas0 - 150 + 250, { what: 'the wider canvas' });
    // after a reload the sizes are as the user left them
    await page.reload();
    await page.waitForSelector('[data-testid=link].link-connected');
    assert.ok(Math.abs((await width('[data-testid=panel-left]')) - left1) < 3);
    assert.ok((await width('[data-testid=panel-right]')) < 30);
    await page.click('[data-testid=fold-right]');
    await waitFor(async () => (await width('[data-testid=panel-right]')) > 200, { what: 'the unfolded right panel' });
  } finally {
    await s.close();
  }
});

test('a panel detached into a window of its own works there, and selecting in it selects in the main window', async () => {
  const s = await session([fixtureFolder('counter')], { viewport: { width: 1400, height: 800 } });
  const { page } = s;
  try {
    const [popup] = await Promise.all([page.waitForEvent('popup'), page.click('[data-testid=detach-left]')]);
    await popup.waitForSelector('[data-testid=detached-left]');
    // the main window gives the panel's room to the canvas
    await waitFor(async () => (await page.locator('[data-testid=panel-left]').boundingBox()).width < 30, { what: 'the folded panel' });
    // the tree in the detached window: a click there selects the state in the main window too
    await popup.waitForSelector('[data-testid=tree-row][data-path="CNTDMO/CHECKC"]', { timeout: 15000 });
    await popup.click('[data-testid=tree-row][data-path="CNTDMO/CHECKC"]');
    await waitFor(async () => JSON.stringify(await storeEval(page, (x) => x.selectedStatePaths())) === '["CNTDMO/CHECKC"]', { what: 'the selection in the main window' });
    assert.equal(await page.inputValue('[data-testid=state-name]'), 'Check');
    // and the other way round
    await clickTreeOrCanvas(page, 'CNTDMO/INITAA');
    await popup.waitForSelector('[data-testid=tree-row].sel[data-path="CNTDMO/INITAA"]', { timeout: 5000 });
    await popup.close();
  } finally {
    await s.close();
  }
});

/** Selects a state in the main window as a click on the canvas does. */
async function clickTreeOrCanvas(page, path) {
  const g = await nodeGeom(page, path);
  const at = await canvasPoint(page, { x: g.x + g.w / 2, y: g.y + g.h * 0.8 });
  await page.mouse.click(at.x, at.y);
  await waitFor(async () => (await storeEval(page, (x) => x.selectedStatePaths()))[0] === path, { what: `${path} selected on the canvas` });
}

test('the script editor indents Python by 4 spaces and can take the whole window', async () => {
  const s = await session([fixtureFolder('counter')], { viewport: { width: 1280, height: 720 } });
  const { page } = s;
  try {
    await clickTree(page, 'CNTDMO/INCRBB');
    const editor = page.locator('[data-testid=script-editor] .cm-content');
    await editor.waitFor();
    await editor.click();
    await page.keyboard.press('Control+End');
    await page.keyboard.press('Tab');
    const doc = () => page.locator('[data-testid=script-editor] .cm-content').evaluate((e) => e.cmView?.view?.state.doc.toString() ?? [...e.querySelectorAll('.cm-line')].map((l) => l.textContent).join('\n'));
    const lines = (await doc()).split('\n');
    assert.equal(lines.at(-1), '    ', `last line ${JSON.stringify(lines.at(-1))}`);
    // the editor keeps the focus: typing goes on in it
    await page.keyboard.type('pass');
    assert.equal((await doc()).split('\n').at(-1), '    pass');
    const small = await page.locator('[data-testid=script-editor]').boundingBox();
    await page.click('[data-testid=script-maximize]');
    const big = await page.locator('[data-testid=script-editor]').boundingBox();
    assert.ok(big.width > 1200 && big.height > 600, `maximized editor ${JSON.stringify(big)} (was ${JSON.stringify(small)})`);
    await page.keyboard.press('Escape');
    await waitFor(async () => (await page.locator('[data-testid=script-editor]').boundingBox()).width < 600, { what: 'the editor back in the panel' });
  } finally {
    await s.close();
  }
});

/** A second page on the same server: another user (its own client name). */
async function secondUser(s) {
  const b = await openGui(browser, s.srv.url);
  await waitFor(() => storeEval(b.page, (x) => !!x.machine), { what: 'the machine in the second page' });
  return b;
}

test('two users editing one script: the second save finds the first one’s and shows both instead of writing over it', async () => {
  const s = await session([fixtureFolder('counter')]);
  const b = await secondUser(s);
  try {
    const script = (page) => storeEval(page, (x) => x.machine.model.root.kind.states.INCRBB.kind.script);
    const typeAtEnd = async (page, text) => {
      const ed = page.locator('[data-testid=script-editor] .cm-content');
      await ed.waitFor();
      await ed.click();
      await page.keyboard.press('Control+End');
      await page.keyboard.type(text);
    };
    for (const p of [s.page, b.page]) await clickTree(p, 'CNTDMO/INCRBB');
    await typeAtEnd(s.page, '# from A\n');
    await typeAtEnd(b.page, '# from B\n');
    await b.page.click('[data-testid=script-save]');
    await waitFor(async () => (await script(s.page)).includes('# from B'), { what: 'B’s save reaching A' });
    await s.page.click('[data-testid=script-save]');
    await s.page.waitForSelector('[data-testid=script-conflict]');
    assert.match(await s.page.textContent('[data-testid=conflict-theirs]'), /# from B/);
    assert.match(await s.page.textContent('[data-testid=conflict-mine]'), /# from A/);
    // nothing was written over B's text
    await s.page.waitForTimeout(300);
    assert.ok(!(await script(b.page)).includes('# from A'), 'B’s script is kept');
    // A decides to keep theirs… no: to write A's text
    await s.page.click('[data-testid=conflict-keep-mine]');
    await waitFor(async () => (await script(b.page)).includes('# from A'), { what: 'A’s text saved' });
  } finally {
    await b.context.close();
    await s.close();
  }
});

test('undo takes back the user’s own edits, not another user’s; the history says who did what, naming states by name', async () => {
  const s = await session([fixtureFolder('counter')]);
  const b = await secondUser(s);
  try {
    await clickTree(s.page, 'CNTDMO/INCRBB');
    await s.page.fill('[data-testid=state-name]', 'Count up');
    await s.page.press('[data-testid=state-name]', 'Enter');
    await waitFor(async () => (await storeEval(b.page, (x) => x.machine.mods.length)) >= 1, { what: 'the edit reaching B' });
    // B's history names A as the one who renamed the state, and the state by its names; it is not B's to undo
    await b.page.click('[data-tab=history]');
    const entry = await b.page.textContent('[data-testid=mods-list] li:last-child');
    const aName = await storeEval(s.page, (x) => x.me);
    assert.ok(entry.includes(aName), `B's history entry: ${entry}`);
    assert.match(entry, /rename "[^"]*\/Increment" to "Count up"/);
    assert.doesNotMatch(entry, /CNTDMO|INCRBB/);
    assert.equal(await b.page.$$eval('[data-testid=undo-list] li', (l) => l.length), 0, 'B has no edit of its own');
    assert.equal(await b.page.isDisabled('[data-testid=hist-undo]'), true);
    await b.page.locator('[data-testid=editor-canvas]').click({ position: { x: 5, y: 5 } });
    await b.page.keyboard.press('Control+z');
    await b.page.waitForTimeout(500);
    assert.equal(await storeEval(s.page, (x) => x.machine.model.root.kind.states.INCRBB.name), 'Count up', 'B’s Ctrl-Z did not undo A’s edit');
    // A's own history says "you", and A's undo takes the rename back
    await s.page.click('[data-tab=history]');
    assert.match(await s.page.textContent('[data-testid=mods-list] li:last-child'), /\(you\)/);
    await s.page.click('[data-testid=hist-undo]');
    await waitFor(async () => (await storeEval(b.page, (x) => x.machine.model.root.kind.states.INCRBB.name)) === 'Increment', { what: 'A’s undo' });
  } finally {
    await b.context.close();
    await s.close();
  }
});

test('two named users: A’s undo takes back A’s rename beneath B’s new state, which stays; B’s undo removes B’s state', async () => {
  const { writeFileSync, mkdtempSync } = await import('node:fs');
  const { tmpdir } = await import('node:os');
  const { join } = await import('node:path');
  const tf = join(mkdtempSync(join(tmpdir(), 'rafcon-tokens-')), 'tokens');
  writeFileSync(tf, '# two users\neditor ada-token-0123456789 Ada\neditor bob-token-0123456789 Bob\n');
  const srv = await startServer([fixtureFolder('counter')], { extraArgs: ['--token-file', tf] });
  const open = async (token) => {
    const gui = await openGui(browser, srv.url.replace(/token=[^&]+/, `token=${token}`));
    await waitFor(() => storeEval(gui.page, (x) => !!x.machine), { what: 'the machine' });
    return gui;
  };
  const a = await open('ada-token-0123456789');
  const b = await open('bob-token-0123456789');
  const states = (page) => storeEval(page, (x) => Object.keys(x.machine.model.root.kind.states).sort().join());
  const name = (page) => storeEval(page, (x) => x.machine.model.root.kind.states.INCRBB.name);
  try {
    assert.equal(await storeEval(a.page, (x) => x.me), 'Ada', 'the token’s user');
    assert.equal(await storeEval(b.page, (x) => x.me), 'Bob');
    const before = await states(b.page);
    // A renames a state
    await clickTree(a.page, 'CNTDMO/INCRBB');
    await a.page.fill('[data-testid=state-name]', 'Count up');
    await a.page.press('[data-testid=state-name]', 'Enter');
    await waitFor(async () => (await name(b.page)) === 'Count up', { what: 'A’s rename reaching B' });
    // B adds a state
    await clickTree(b.page, 'CNTDMO');
    await b.page.click('[data-testid=add-execution]');
    await waitFor(async () => (await states(a.page)) !== before, { what: 'B’s new state reaching A' });
    const withB = await states(a.page);
    // A's Ctrl+Z reverts A's rename only: B's state stays
    await a.page.locator('[data-testid=editor-canvas]').click({ position: { x: 5, y: 5 } });
    await a.page.keyboard.press('Control+z');
    await waitFor(async () => (await name(b.page)) === 'Increment', { what: 'A’s undo' });
    assert.equal(await states(a.page), withB, 'B’s state stays after A’s undo');
    assert.equal(await states(b.page), withB);
    // the history panel says who did what, by the states' names
    await a.page.click('[data-tab=history]');
    const rows = await a.page.$$eval('[data-testid=mods-list] li', (l) => l.map((x) => x.textContent));
    assert.ok(rows.some((r) => /^add ExecutionState "[^"]+" to "[^"]+" — Bob$/.test(r)), rows.join(' | '));
    assert.ok(!rows.some((r) => /Count up/.test(r)), 'A’s undone rename left the history');
    assert.match(await a.page.textContent('[data-testid=redo-list] li'), /rename "[^"]*\/Increment" to "Count up"/);
    // B's undo removes B's state
    await b.page.click('[data-tab=history]');
    await b.page.click('[data-testid=hist-undo]');
    await waitFor(async () => (await states(a.page)) === before, { what: 'B’s undo' });
    assert.equal(await name(a.page), 'Increment');
  } finally {
    await a.context.close();
    await b.context.close();
    await srv.stop();
  }
});

test('a new state added to a container lands in free space, not on its states or transitions', async () => {
  const s = await session([fixtureFolder('counter')]);
  const { page } = s;
  try {
    await clickTree(page, 'CNTDMO');
    const before = await storeEval(page, (x) => Object.keys(x.machine.model.root.kind.states));
    for (let i = 0; i < 3; i++) {
      const n = before.length + i;
      await page.click('[data-testid=add-execution]');
      await waitFor(async () => (await storeEval(page, (x) => Object.keys(x.machine.model.root.kind.states).length)) === n + 1, { what: 'the new state' });
    }
    const boxes = await storeEval(page, (x) => {
      const l = x.layout(x.machine);
      return l.root.children.map((c) => ({ id: c.id, x: c.x, y: c.y, w: c.w, h: c.h }));
    });
    const added = boxes.filter((b) => !before.includes(b.id));
    assert.equal(added.length, 3);
    for (const a of added)
      for (const o of boxes)
        if (o !== a) assert.ok(a.x + a.w <= o.x || o.x + o.w <= a.x || a.y + a.h <= o.y || o.y + o.h <= a.y, `${a.id} overlaps ${o.id}`);
  } finally {
    await s.close();
  }
});

const overlap = (a, b) => a.x0 < b.x1 - 1e-9 && b.x0 < a.x1 - 1e-9 && a.y0 < b.y1 - 1e-9 && b.y0 < a.y1 - 1e-9;

test('a container’s name is drawn above its children, also when a child is moved up under it', async () => {
  const s = await session([fixtureFolder('counter')], { viewport: { width: 1400, height: 900 } });
  const { page } = s;
  try {
    await page.evaluate(() => (window.__rafconCollect = true));
    await page.evaluate(() => window.__rafcon.actions.canvas.focus('CNTDMO'));
    await page.waitForTimeout(300);
    // the user drags Init up to the top of the container, into the name's box
    const root = await nodeGeom(page, 'CNTDMO');
    const init = await nodeGeom(page, 'CNTDMO/INITAA');
    const from = await canvasPoint(page, { x: init.x + init.w / 2, y: init.y + init.h / 2 });
    const to = await canvasPoint(page, { x: init.x + init.w / 2, y: root.y + root.h * 0.12 + init.h / 2 });
    await page.mouse.move(from.x, from.y);
    await page.mouse.down();
    await page.mouse.move(to.x, to.y, { steps: 8 });
    await page.mouse.up();
    await waitFor(async () => (await nodeGeom(page, 'CNTDMO/INITAA')).y < init.y - 1, { what: 'Init moved up' });
    await page.waitForTimeout(300);
    const d = await page.evaluate(() => window.__rafconDraw);
    const name = d.texts.find((t) => t.kind === 'name' && t.path === 'CNTDMO');
    assert.ok(name, 'the root’s name is drawn');
    const kids = await storeEval(page, (x) => x.layout(x.machine).root.children.map((c) => ({ path: c.path, x0: c.x, y0: c.y, x1: c.x + c.w, y1: c.y + c.h })));
    for (const k of kids) assert.ok(!overlap(name, k), `the name ${JSON.stringify(name)} runs into ${k.path} ${JSON.stringify(k)}`);
    // and it is not drawn larger than the band the automatic layout leaves for a name (2.5 border widths)
    assert.ok(name.y1 - name.y0 <= ((2.5 * Math.min(root.w, root.h)) / 25) * 1.2, `name height ${name.y1 - name.y0}`);
  } finally {
    await s.close();
  }
});

test('the values shown after a run leave the port names readable', async () => {
  const s = await session([fixtureFolder('counter')], { viewport: { width: 1400, height: 900 } });
  const { page } = s;
  try {
    await page.evaluate(() => (window.__rafconCollect = true));
    const frame = async () => {
      await page.evaluate(() => window.__rafcon.actions.canvas.focus('CNTDMO'));
      await page.waitForTimeout(300);
      return page.evaluate(() => window.__rafconDraw);
    };
    let d;
    // after a run the data ports show their last values beside their names
    await page.click('[data-testid=exec-start]');
    await waitFor(async () => (await mode(page)) === 'FINISHED', { timeout: 30000, what: 'the end of the run' });
    await clickTree(page, 'CNTDMO/INCRBB');
    d = await frame();
    const values = d.texts.filter((t) => t.kind === 'value');
    const labels = d.texts.filter((t) => t.kind === 'label');
    assert.ok(values.length >= 2, `${values.length} values drawn`);
    for (const v of values)
      for (const l of labels) if (l.path === v.path) assert.ok(!overlap(v, l), `the value of ${v.path} ${v.key} covers the name of ${l.key}`);
  } finally {
    await s.close();
  }
});
