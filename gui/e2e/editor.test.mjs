// End-to-end: the GUI in headless Chromium against the real server (harness.mjs): editing, files, undo/redo.
import assert from 'node:assert/strict';
import { existsSync, readdirSync, readFileSync, statSync } from 'node:fs';
import { join } from 'node:path';
import { after, before, test } from 'node:test';
import { canvasPoint, fixtureFolder, launchBrowser, nodeGeom, openGui, startServer, storeEval, waitFor } from './harness.mjs';

let browser;
before(async () => {
  browser = await launchBrowser();
});
after(async () => {
  await browser?.close();
});

/** A fresh copy of a fixture machine, a server for it and one GUI page. */
async function session(name = 'counter') {
  const dir = fixtureFolder(name);
  const srv = await startServer([dir]);
  const gui = await openGui(browser, srv.url);
  await waitFor(() => storeEval(gui.page, (s) => !!s.machine), { what: 'the machine' });
  return { dir, srv, ...gui, close: async () => (await gui.context.close(), await srv.stop()) };
}

function findFolder(dir, suffix) {
  for (const e of readdirSync(dir)) {
    const p = join(dir, e);
    if (!statSync(p).isDirectory()) continue;
    if (e.endsWith(suffix)) return p;
    const r = findFolder(p, suffix);
    if (r) return r;
  }
  return null;
}

const stateOf = (page, path) => storeEval(page, (s, p) => {
  const ids = p.split('/');
  let st = s.machine.model.root;
  for (const id of ids.slice(1)) st = st?.kind?.states?.[id];
  return st ?? null;
}, path);

async function drag(page, from, to, { steps = 8, modifiers = [] } = {}) {
  for (const k of modifiers) await page.keyboard.down(k);
  await page.mouse.move(from.x, from.y);
  await page.mouse.down();
  await page.mouse.move(to.x, to.y, { steps });
  await page.mouse.up();
  for (const k of modifiers) await page.keyboard.up(k);
}

async function clickTree(page, path) {
  await page.click(`[data-testid=tree-row][data-path="${path}"]`);
}

test('opens a machine: the tree lists its states and the canvas draws them with their connections', async () => {
  const s = await session();
  try {
    await s.page.waitForSelector('[data-testid=tree-row][data-path="CNTDMO/INITAA"]');
    const rows = await s.page.$$eval('[data-testid=tree-row]', (r) => r.map((x) => x.getAttribute('data-path')));
    assert.ok(rows.includes('CNTDMO') && rows.includes('CNTDMO/CHECKC') && rows.includes('CNTDMO/REPORT'), rows.join());
    const draw = await waitFor(() => s.page.evaluate(() => window.__rafconDraw), { what: 'a frame' });
    assert.ok(draw.states >= 5, `drew ${draw.states} states`);
    assert.ok(draw.transitions >= 5, `drew ${draw.transitions} transitions`);
    assert.ok(draw.dataFlows >= 3, `drew ${draw.dataFlows} data flows`);
    assert.equal(await s.page.textContent('[data-testid=engine-mode]'), 'STOPPED');
    assert.deepEqual(s.errors, []);
  } finally {
    await s.close();
  }
});

test('view modes: logic only hides data flows, data only hides transitions', async () => {
  const s = await session();
  try {
    await s.page.selectOption('[data-testid=view-mode]', 'logic');
    await s.page.waitForTimeout(100);
    let d = await s.page.evaluate(() => window.__rafconDraw);
    assert.equal(d.dataFlows, 0);
    assert.ok(d.transitions > 0);
    await s.page.selectOption('[data-testid=view-mode]', 'data');
    await s.page.waitForTimeout(100);
    d = await s.page.evaluate(() => window.__rafconDraw);
    assert.equal(d.transitions, 0);
    assert.ok(d.dataFlows > 0);
    // only the selected state's data flows
    await s.page.selectOption('[data-testid=view-mode]', 'both');
    await s.page.check('[data-testid=only-selected-df]');
    await clickTree(s.page, 'CNTDMO/INITAA');
    await s.page.waitForTimeout(100);
    d = await s.page.evaluate(() => window.__rafconDraw);
    assert.equal(d.dataFlows, 1, 'Init has one data flow');
  } finally {
    await s.close();
  }
});

test('creates a state and draws a transition from port to port; an invalid one is refused with the reason', async () => {
  const s = await session();
  const { page } = s;
  try {
    await clickTree(page, 'CNTDMO');
    await page.click('[data-testid=add-execution]');
    const newId = await waitFor(() => storeEval(page, (st) => Object.keys(st.machine.model.root.kind.states).find((k) => !['INITAA', 'INCRBB', 'CHECKC', 'REPORT'].includes(k))), { what: 'the new state' });
    // zoom in until the ports are large enough to be drawn and grabbed (level of detail: 4 px)
    const n = await nodeGeom(page, `CNTDMO/${newId}`);
    const init = await nodeGeom(page, 'CNTDMO/INITAA');
    await page.evaluate(([a, b]) => window.__rafconCanvas.fitBox(a.x, Math.min(a.y, b.y), b.x + b.w - a.x, Math.max(a.y + a.h, b.y + b.h) - Math.min(a.y, b.y)), [init, n]);
    await page.waitForTimeout(100);
    const from = await canvasPoint(page, n.ports.outcome0);
    const to = await canvasPoint(page, init.ports.income);
    await drag(page, from, to);
    await waitFor(() => storeEval(page, (st, id) => Object.values(st.machine.model.root.kind.transitions).some((t) => t.from_state === id && t.to_state === 'INITAA'), newId), { what: 'the new transition' });
    // Init's success outcome already has a transition: the server refuses and the GUI shows why
    const check = await nodeGeom(page, 'CNTDMO/CHECKC');
    await drag(page, await canvasPoint(page, init.ports.outcome0), await canvasPoint(page, check.ports.income));
    const alert = await page.waitForSelector('.toast.error', { timeout: 5000 });
    assert.match(await alert.textContent(), /refused/);
    const count = await storeEval(page, (st) => Object.values(st.machine.model.root.kind.transitions).filter((t) => t.from_state === 'INITAA').length);
    assert.equal(count, 1);
  } finally {
    await s.close();
  }
});

test('moves a state by dragging: rel_pos is written as a tuple in the meta data', async () => {
  const s = await session();
  const { page } = s;
  try {
    const g = await nodeGeom(page, 'CNTDMO/INITAA');
    const a = await canvasPoint(page, { x: g.x + g.w * 0.5, y: g.y + g.h * 0.7 });
    // (a move that stays clear of the snapping lines of the siblings)
    await drag(page, a, { x: a.x + 30, y: a.y + 45 });
    const meta = await waitFor(async () => {
      const st = await stateOf(page, 'CNTDMO/INITAA');
      const rp = st.meta.gui.editor_gaphas.rel_pos;
      return rp.items[0] !== 18 ? st.meta : null;
    }, { what: 'the moved position' });
    const rp = meta.gui.editor_gaphas.rel_pos;
    assert.equal(rp.__jsonqualname__, '__builtin__.tuple');
    const zoom = await page.evaluate(() => window.__rafconCanvas.camera().zoom);
    assert.ok(Math.abs(rp.items[0] - (18 + 30 / zoom)) < 0.5, `x ${rp.items[0]}`);
    assert.ok(Math.abs(rp.items[1] - (50 + 45 / zoom)) < 0.5, `y ${rp.items[1]}`);
    assert.deepEqual(meta.gui.editor_gaphas.size.items, [36, 36]);
    // a port moved along the border with Ctrl + drag
    await page.evaluate(() => window.__rafcon.actions.canvas.focus('CNTDMO/INITAA'));
    await page.waitForTimeout(50);
    const g2 = await nodeGeom(page, 'CNTDMO/INITAA');
    const inc = await canvasPoint(page, g2.ports.income);
    const target = await canvasPoint(page, { x: g2.x, y: g2.y + g2.h * 0.6 });
    await drag(page, inc, target, { modifiers: ['Control'] });
    await waitFor(async () => {
      const st = await stateOf(page, 'CNTDMO/INITAA');
      const p = st.meta.income?.gui?.editor_gaphas?.rel_pos?.items;
      return p && Math.abs(p[1] - 36 * 0.6) < 1 && Math.abs(p[0] - 36 / 25 / 2) < 1e-6;
    }, { what: 'the moved income' });
  } finally {
    await s.close();
  }
});

test('edits the script in the code editor and saves it through the server', async () => {
  const s = await session();
  const { page } = s;
  try {
    await clickTree(page, 'CNTDMO/INITAA');
    await page.waitForSelector('[data-testid=script-editor] .cm-content');
    assert.match(await page.textContent('[data-testid=script-editor] .cm-content'), /outputs\["start"\] = 0/);
    await page.click('[data-testid=script-editor] .cm-content');
    await page.keyboard.press('Control+End');
    await page.keyboard.type('\n# edited in the browser\n');
    await page.click('[data-testid=script-save]');
    await waitFor(async () => (await stateOf(page, 'CNTDMO/INITAA')).kind.script?.includes('# edited in the browser'), { what: 'the saved script' });
    // python highlighting is on
    assert.ok((await page.$$('[data-testid=script-editor] .cm-content span')).length > 3);
  } finally {
    await s.close();
  }
});

test('undo and redo with Ctrl-Z / Ctrl-Y; the modification history lists the edits', async () => {
  const s = await session();
  const { page } = s;
  try {
    await clickTree(page, 'CNTDMO/CHECKC');
    await page.fill('[data-testid=state-name]', 'Check limit');
    await page.press('[data-testid=state-name]', 'Enter');
    await waitFor(async () => (await stateOf(page, 'CNTDMO/CHECKC')).name === 'Check limit', { what: 'the rename' });
    await page.click('[data-testid=editor-canvas]', { position: { x: 5, y: 5 } });
    await page.keyboard.press('Control+z');
    await waitFor(async () => (await stateOf(page, 'CNTDMO/CHECKC')).name === 'Check', { what: 'the undo' });
    await page.keyboard.press('Control+y');
    await waitFor(async () => (await stateOf(page, 'CNTDMO/CHECKC')).name === 'Check limit', { what: 'the redo' });
    await page.click('[data-tab=history]');
    const items = await page.$$eval('[data-testid=undo-list] li', (l) => l.length);
    assert.ok(items >= 1);
    await page.waitForSelector('[data-testid=dirty]', { timeout: 5000 }); // the tab is marked as modified
  } finally {
    await s.close();
  }
});

test('saves (Ctrl-S) and reloads: the files on disk hold the edits', async () => {
  const s = await session();
  const { page, dir } = s;
  let srv2;
  try {
    await clickTree(page, 'CNTDMO/INCRBB');
    await page.fill('[data-testid=state-name]', 'Add one');
    await page.press('[data-testid=state-name]', 'Enter');
    await waitFor(async () => (await stateOf(page, 'CNTDMO/INCRBB')).name === 'Add one', { what: 'the rename' });
    const st = await stateOf(page, 'CNTDMO/INCRBB');
    const meta = structuredClone(st.meta);
    meta.gui.editor_gaphas.rel_pos = { __jsonqualname__: '__builtin__.tuple', items: [80, 60] };
    await page.evaluate((m) => window.__rafcon.store.edit('m1', { op: 'set_meta', path: 'CNTDMO/INCRBB', meta: m }), meta);
    await page.click('[data-testid=editor-canvas]', { position: { x: 5, y: 5 } });
    await page.keyboard.press('Control+s');
    await waitFor(async () => !(await page.$('[data-testid=dirty]')), { what: 'the saved mark' });
    const folder = findFolder(dir, '_INCRBB');
    assert.ok(folder, 'the state has its folder');
    const core = JSON.parse(readFileSync(join(folder, 'core_data.json'), 'utf8'));
    assert.equal(core.name, 'Add one');
    const m = JSON.parse(readFileSync(join(folder, 'meta_data.json'), 'utf8'));
    assert.deepEqual(m.gui.editor_gaphas.rel_pos, { __jsonqualname__: '__builtin__.tuple', items: [80, 60] });
    assert.ok(existsSync(join(folder, 'script.py')));
    await s.context.close();
    await s.srv.stop();
    // reload from disk with a new server
    srv2 = await startServer([dir]);
    const g = await openGui(browser, srv2.url);
    await waitFor(() => storeEval(g.page, (x) => !!x.machine), { what: 'the machine' });
    const again = await stateOf(g.page, 'CNTDMO/INCRBB');
    assert.equal(again.name, 'Add one');
    assert.deepEqual(again.meta.gui.editor_gaphas.rel_pos.items, [80, 60]);
    await g.context.close();
  } finally {
    await srv2?.stop();
    await s.srv.stop();
  }
});

test('deep machine without layout: an automatic layout keeps all 8 levels readable; focus fits a state', async () => {
  const s = await session('deep');
  const { page } = s;
  try {
    const deepest = 'LEVELA/LEVELB/LEVELC/LEVELD/LEVELE/LEVELF/LEVELG/LEAFAA';
    await waitFor(() => nodeGeom(page, deepest), { what: 'the layout' });
    await page.evaluate(() => (window.__rafconCollect = true));
    await page.evaluate(() => window.__rafcon.actions.canvas.focus('LEVELA'));
    await page.waitForTimeout(150);
    const whole = await page.evaluate(() => window.__rafconDraw);
    assert.ok(whole.drawn.includes(deepest), 'the deepest level is drawn when the whole machine is shown');
    await page.dblclick('[data-testid=editor-canvas]', { position: { x: 5, y: 5 } }).catch(() => {});
    await page.evaluate((p) => window.__rafcon.actions.canvas.focus(p), deepest);
    await page.waitForTimeout(150);
    const g = await nodeGeom(page, deepest);
    const zoom = await page.evaluate(() => window.__rafconCanvas.camera().zoom);
    const box = await page.$eval('[data-testid=editor-canvas]', (c) => c.getBoundingClientRect().toJSON());
    assert.ok(Math.max((g.w * zoom) / box.width, (g.h * zoom) / box.height) > 0.9, 'focus fits the state to the view');
  } finally {
    await s.close();
  }
});

test('level of detail: zooming out hides children and names, zooming in around the pointer shows them again', async () => {
  const s = await session();
  const { page } = s;
  try {
    await page.evaluate(() => (window.__rafconCollect = true));
    const box = await page.$eval('[data-testid=editor-canvas]', (c) => c.getBoundingClientRect().toJSON());
    const centre = { x: box.x + box.width / 2, y: box.y + box.height / 2 };
    await page.mouse.move(centre.x, centre.y);
    const before = await page.evaluate(() => window.__rafconDraw);
    assert.ok(before.drawn.length >= 5);
    for (let i = 0; i < 40; i++) await page.mouse.wheel(0, 100);
    await page.waitForTimeout(150);
    const far = await page.evaluate(() => window.__rafconDraw);
    assert.deepEqual(far.drawn, ['CNTDMO'], 'only the root is left');
    assert.equal(far.names, 0);
    for (let i = 0; i < 40; i++) await page.mouse.wheel(0, -100);
    await page.waitForTimeout(150);
    const back = await page.evaluate(() => window.__rafconDraw);
    assert.ok(Math.abs(back.zoom - before.zoom) / before.zoom < 0.01, 'zoom returns to where it was');
    assert.equal(back.drawn.length, before.drawn.length);
  } finally {
    await s.close();
  }
});

test('resizes a state at its corner handle and adds a waypoint to a selected transition', async () => {
  const s = await session();
  const { page } = s;
  try {
    await clickTree(page, 'CNTDMO/INITAA');
    const g = await nodeGeom(page, 'CNTDMO/INITAA');
    const corner = await canvasPoint(page, { x: g.x + g.w, y: g.y + g.h });
    await drag(page, corner, { x: corner.x + 20, y: corner.y + 10 });
    const zoom = await page.evaluate(() => window.__rafconCanvas.camera().zoom);
    await waitFor(async () => {
      const sz = (await stateOf(page, 'CNTDMO/INITAA')).meta.gui.editor_gaphas.size.items;
      return Math.abs(sz[0] - (36 + 20 / zoom)) < 0.5 && Math.abs(sz[1] - (36 + 10 / zoom)) < 0.5;
    }, { what: 'the new size' });
    // select the transition Increment → Check by clicking it; its ends are shown and its handles can be dragged
    const conn = await page.evaluate(() => {
      const s = window.__rafcon.store;
      const c = s.layout(s.machine).byPath.get('CNTDMO').conns.find((x) => x.kind === 'transition' && x.from.node.id === 'INCRBB');
      return { key: c.key, a: c.points[1], b: c.points[2] };
    });
    const mid = await canvasPoint(page, { x: (conn.a.x + conn.b.x) / 2, y: (conn.a.y + conn.b.y) / 2 });
    await page.mouse.click(mid.x, mid.y);
    const sel = await storeEval(page, (x) => x.selection);
    assert.equal(sel[0]?.type, 'conn');
    assert.equal(`transition${sel[0].id}`, conn.key);
    await drag(page, mid, { x: mid.x, y: mid.y - 40 });
    await waitFor(async () => {
      const w = (await stateOf(page, 'CNTDMO')).meta[conn.key]?.gui?.editor_gaphas?.waypoints;
      return Array.isArray(w) && w.length === 1 && w[0].__jsonqualname__ === '__builtin__.tuple';
    }, { what: 'the waypoint' });
  } finally {
    await s.close();
  }
});

test('auto layout: the toolbar command lays the machine out anew as one undoable edit', async () => {
  const s = await session();
  const { page } = s;
  try {
    const before = await stateOf(page, 'CNTDMO/INITAA');
    await page.click('[data-testid=auto-layout]');
    await waitFor(async () => JSON.stringify((await stateOf(page, 'CNTDMO/INITAA')).meta) !== JSON.stringify(before.meta), { timeout: 20000, what: 'the new layout' });
    const undo = await storeEval(page, (x) => x.machine.undo.length);
    assert.equal(undo, 1, 'one edit');
    await page.click('[data-testid=undo]');
    await waitFor(async () => JSON.stringify((await stateOf(page, 'CNTDMO/INITAA')).meta) === JSON.stringify(before.meta), { what: 'the undo' });
  } finally {
    await s.close();
  }
});

test('draws a data flow from an output port to an input port of a sibling', async () => {
  const s = await session();
  const { page } = s;
  try {
    const inc = await nodeGeom(page, 'CNTDMO/INCRBB');
    const rep = await nodeGeom(page, 'CNTDMO/REPORT');
    await page.evaluate(([a, b]) => window.__rafconCanvas.fitBox(a.x, Math.min(a.y, b.y), b.x + b.w - a.x, Math.max(a.y + a.h, b.y + b.h) - Math.min(a.y, b.y)), [inc, rep]);
    await page.waitForTimeout(100);
    const a = await nodeGeom(page, 'CNTDMO/INCRBB');
    const b = await nodeGeom(page, 'CNTDMO/REPORT');
    await drag(page, await canvasPoint(page, a.ports.output_data_port1), await canvasPoint(page, b.ports.input_data_port0));
    await waitFor(() => storeEval(page, (st) => Object.values(st.machine.model.root.kind.data_flows).some((f) => f.from_state === 'INCRBB' && f.from_key === 1 && f.to_state === 'REPORT' && f.to_key === 0)), { what: 'the new data flow' });
  } finally {
    await s.close();
  }
});

test('re-targets a selected transition by dragging its end to another income', async () => {
  const s = await session();
  const { page } = s;
  try {
    const conn = await page.evaluate(() => {
      const s = window.__rafcon.store;
      const c = s.layout(s.machine).byPath.get('CNTDMO').conns.find((x) => x.kind === 'transition' && x.from.node.id === 'INITAA');
      return { id: c.id, a: c.points[1], b: c.points[2], to: { x: c.to.x, y: c.to.y } };
    });
    const mid = await canvasPoint(page, { x: (conn.a.x + conn.b.x) / 2, y: (conn.a.y + conn.b.y) / 2 });
    await page.mouse.click(mid.x, mid.y);
    assert.equal((await storeEval(page, (x) => x.selection))[0]?.id, conn.id);
    const check = await nodeGeom(page, 'CNTDMO/CHECKC');
    await drag(page, await canvasPoint(page, conn.to), await canvasPoint(page, check.ports.income));
    await waitFor(() => storeEval(page, (x, id) => x.machine.model.root.kind.transitions[id]?.to_state === 'CHECKC', conn.id), { what: 'the re-targeted transition' });
  } finally {
    await s.close();
  }
});

test('problems: an outcome nothing leads on from shows in the Problems tab and on the tree row; undo clears it', async () => {
  const s = await session();
  const { page } = s;
  try {
    await page.click('[data-tab=problems]');
    await page.waitForSelector('[data-testid=no-problems]');
    assert.equal(await page.$('[data-testid=problem-count]'), null, 'no count while there are none');
    await page.click('[data-tab=tree]');
    await clickTree(page, 'CNTDMO/CHECKC');
    await page.click('[data-testid=add-outcome]');
    await page.waitForSelector('[data-testid=tree-row][data-path="CNTDMO/CHECKC"] [data-testid=problem-mark]', { timeout: 5000 });
    assert.equal(await page.textContent('[data-testid=problem-count]'), '1');
    assert.deepEqual(await storeEval(page, (x) => x.machine.problems.map((p) => [p.severity, p.code])), [['warning', 'outcome-unconnected']]);
    await clickTree(page, 'CNTDMO/INITAA');
    // the Problems tab lists it with the state's names; clicking it selects the state
    await page.click('[data-tab=problems]');
    const item = await page.waitForSelector('[data-testid=problem][data-code=outcome-unconnected]');
    assert.equal(await item.getAttribute('data-path'), 'CNTDMO/CHECKC');
    assert.match(await item.textContent(), /Check/, 'names the state');
    await item.click();
    assert.deepEqual(await storeEval(page, (x) => x.selectedStatePaths()), ['CNTDMO/CHECKC']);
    await page.click('[data-testid=editor-canvas]', { position: { x: 5, y: 5 } });
    await page.keyboard.press('Control+z');
    await page.waitForSelector('[data-testid=no-problems]', { timeout: 5000 });
    assert.equal(await page.$('[data-testid=problem-count]'), null);
  } finally {
    await s.close();
  }
});
