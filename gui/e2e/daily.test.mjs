// End-to-end: the rough edges a daily user hits (issue #16) — menus inside the window, a big tree, the execution
// history as a tree of calls, the log view of the selected machine, the "run to" mode.
import assert from 'node:assert/strict';
import { mkdtempSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { after, before, test } from 'node:test';
import { writeMachineFolder } from '../dev/rafcon-folder.mjs';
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

/** A machine of `n` execution states side by side in the root, plus one hierarchy with a few children. */
function wideMachine(n) {
  const outcomes = { 0: { id: 0, name: 'success' }, '-1': { id: -1, name: 'aborted' }, '-2': { id: -2, name: 'preempted' } };
  const exec = (id, name) => ({
    id, name, description: null, outcomes, input_data_ports: {}, output_data_ports: {}, semantic_data: {}, meta: {},
    kind: { type: 'execution', script: 'def execute(self, inputs, outputs, gvm):\n    return 0\n' },
  });
  const hier = (id, name, kids) => ({
    ...exec(id, name),
    kind: { type: 'hierarchy', states: Object.fromEntries(kids.map((k) => [k.id, k])), transitions: {}, data_flows: {}, scoped_variables: {} },
  });
  const id = (i) => `S${String(i).padStart(5, '0')}`;
  const kids = Array.from({ length: n }, (_, i) => exec(id(i), `State ${i}`));
  kids.push(hier('INNERH', 'Inner', [exec('INNERA', 'Inner A'), exec('INNERB', 'Inner B')]));
  const model = { root: hier('WIDERT', 'wide', kids), creation_time: '2026-01-01 12:00:00', version: null, used_rafcon_version: '2.4.0', meta: {} };
  const dir = join(mkdtempSync(join(tmpdir(), 'rafcon-e2e-')), 'wide');
  writeMachineFolder(model, dir);
  return dir;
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
  const s = await session([wideMachine(400)]);
  const { page } = s;
  try {
    await page.waitForSelector('[data-testid=tree-row][data-path="WIDERT/S00000"]');
    assert.equal(Number(await page.getAttribute('[data-testid=state-tree]', 'data-rows')), 402);
    const drawn = await page.$$eval('[data-testid=tree-row]', (r) => r.length);
    assert.ok(drawn < 100, `${drawn} rows drawn`);
    assert.equal(await page.$('[data-testid=tree-row][data-path="WIDERT/S00390"]'), null, 'a row far below is not drawn');
    // selected elsewhere (as a click on the canvas does): the tree scrolls to it, and a click there selects it
    await storeEval(page, (x) => x.select([{ type: 'state', path: 'WIDERT/S00390' }]));
    const row = page.locator('[data-testid=tree-row][data-path="WIDERT/S00390"]');
    await row.waitFor({ timeout: 5000 });
    const rb = await row.boundingBox();
    const pb = await page.locator('.left .panelbody').boundingBox();
    assert.ok(rb.y >= pb.y && rb.y + rb.height <= pb.y + pb.height, `row ${JSON.stringify(rb)} in panel ${JSON.stringify(pb)}`);
    assert.match(await row.getAttribute('class'), /\bsel\b/);
    // scrolling the panel by hand draws the rows that come into view
    await page.locator('.left .panelbody').evaluate((e) => (e.scrollTop = 0));
    await page.waitForSelector('[data-testid=tree-row][data-path="WIDERT"]');
    const third = await page.$$eval('[data-testid=tree-row]', (r) => r[2].dataset.path);
    assert.notEqual(third, 'WIDERT/S00390');
    await clickTree(page, third);
    assert.deepEqual(await storeEval(page, (x) => x.selectedStatePaths()), [third]);
    // a container far down, its children folded: they appear once it is expanded
    await storeEval(page, (x) => x.select([{ type: 'state', path: 'WIDERT/INNERH' }]));
    await page.click('[data-testid=tree-row][data-path="WIDERT/INNERH"] .twisty');
    await page.waitForSelector('[data-testid=tree-row][data-path="WIDERT/INNERH/INNERB"]');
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
