// End-to-end: clipboard, grouping, state types, the state editor, libraries, global variables, logs and tabs.
import assert from 'node:assert/strict';
import { existsSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { after, before, test } from 'node:test';
import { canvasPoint, fixtureFolder, launchBrowser, nodeGeom, openGui, startServer, storeEval, waitFor } from './harness.mjs';
import { libraryFolder } from './library-fixture.mjs';

let browser;
before(async () => {
  browser = await launchBrowser();
});
after(async () => {
  await browser?.close();
});

async function session(name = 'counter', { libraries = false, workspace = false } = {}) {
  const dir = fixtureFolder(name);
  // the server gets a copy of the library folder, and the folder around the machine as a workspace
  const extraArgs = [...(libraries ? ['--library-path', `lib=${libraryFolder()}`] : []), ...(workspace ? ['--workspace', dirname(dir)] : [])];
  const srv = await startServer([dir], { extraArgs });
  const gui = await openGui(browser, srv.url);
  await waitFor(() => storeEval(gui.page, (s) => !!s.machine), { what: 'the machine' });
  return { dir, srv, ...gui, close: async () => (await gui.context.close(), await srv.stop()) };
}

const children = (page) => storeEval(page, (s) => Object.values(s.machine.model.root.kind.states).map((c) => ({ id: c.id, name: c.name, type: c.kind.type })));
const clickTree = (page, path) => page.click(`[data-testid=tree-row][data-path="${path}"]`);

test('copy and paste a state, also into another machine; group and ungroup; change a state’s type', async () => {
  const s = await session();
  const { page } = s;
  page.on('dialog', (d) => d.accept('second machine'));
  try {
    await clickTree(page, 'CNTDMO/INITAA');
    await page.keyboard.press('Control+c');
    await clickTree(page, 'CNTDMO');
    await page.keyboard.press('Control+v');
    await waitFor(async () => (await children(page)).filter((c) => c.name === 'Init').length === 2, { what: 'the pasted copy' });
    const ids = (await children(page)).filter((c) => c.name === 'Init').map((c) => c.id);
    assert.equal(new Set(ids).size, 2, 'the copy has its own id');

    // into a new machine in a second tab
    await page.click('[data-testid=new-machine]');
    await waitFor(() => storeEval(page, (x) => x.order.length === 2), { what: 'the second tab' });
    const second = await storeEval(page, (x) => x.current);
    const root2 = await storeEval(page, (x) => x.machine.model.root.id);
    await clickTree(page, root2);
    await page.keyboard.press('Control+v');
    await waitFor(async () => (await children(page)).some((c) => c.name === 'Init'), { what: 'the paste into the second machine' });
    // (the page renders the store's change on the next animation frame)
    await page.waitForSelector(`[data-testid=tab-${second}] [data-testid=dirty]`, { timeout: 5000 });

    // back to the first machine: group Init and Increment, then ungroup
    await page.click('[data-testid^=tab-] >> nth=0');
    // rubber band (Shift + drag) around Init and Increment selects both
    await page.evaluate(() => window.__rafcon.actions.canvas.focus('CNTDMO'));
    const gi = await nodeGeom(page, 'CNTDMO/INITAA');
    const gn = await nodeGeom(page, 'CNTDMO/INCRBB');
    const a = await canvasPoint(page, { x: gi.x - 2, y: gi.y - 2 });
    const b = await canvasPoint(page, { x: gn.x + gn.w + 2, y: gn.y + gn.h + 2 });
    await page.keyboard.down('Shift');
    await page.mouse.move(a.x, a.y);
    await page.mouse.down();
    await page.mouse.move(b.x, b.y, { steps: 5 });
    await page.mouse.up();
    await page.keyboard.up('Shift');
    assert.deepEqual((await storeEval(page, (x) => x.selectedStatePaths())).sort(), ['CNTDMO/INCRBB', 'CNTDMO/INITAA']);
    await page.keyboard.press('Control+g');
    const group = await waitFor(async () => (await storeEval(page, (x) => Object.values(x.machine.model.root.kind.states).find((c) => c.kind.states?.INITAA && c.kind.states?.INCRBB)?.id)), { what: 'the group' });
    await page.evaluate((g) => window.__rafcon.store.select([{ type: 'state', path: `CNTDMO/${g}` }]), group);
    await page.keyboard.press('Control+u');
    await waitFor(async () => (await children(page)).some((c) => c.id === 'INITAA'), { what: 'the ungroup' });

    // change type through the state editor
    await clickTree(page, 'CNTDMO/CHECKC');
    await page.selectOption('[data-testid=state-type]', 'hierarchy');
    await waitFor(async () => (await children(page)).find((c) => c.id === 'CHECKC').type === 'hierarchy', { what: 'the type change' });
    // and delete a state with the Delete key
    await clickTree(page, 'CNTDMO/CHECKC');
    await page.keyboard.press('Delete');
    await waitFor(async () => !(await children(page)).some((c) => c.id === 'CHECKC'), { what: 'the deletion' });
  } finally {
    await s.close();
  }
});

test('state editor: outcomes, data ports and scoped variables are added, renamed and removed', async () => {
  const s = await session();
  const { page } = s;
  try {
    await clickTree(page, 'CNTDMO/INCRBB');
    await page.click('[data-testid=add-outcome]');
    await page.click('[data-testid=add-input]');
    await page.click('[data-testid=add-output]');
    const st = () => storeEval(page, (x) => x.machine.model.root.kind.states.INCRBB);
    await waitFor(async () => {
      const v = await st();
      return Object.keys(v.outcomes).length === 4 && Object.keys(v.input_data_ports).length === 2 && Object.keys(v.output_data_ports).length === 2;
    }, { what: 'the new outcome and ports' });
    // rename the new input port and change its type and default
    const row = '[data-testid=ports-input] tr >> nth=1';
    await page.fill(`${row} >> input >> nth=0`, 'step');
    await page.press(`${row} >> input >> nth=0`, 'Enter');
    await page.fill(`${row} >> input >> nth=1`, 'float');
    await page.press(`${row} >> input >> nth=1`, 'Enter');
    await page.fill(`${row} >> input >> nth=2`, '0.5');
    await page.press(`${row} >> input >> nth=2`, 'Enter');
    await waitFor(async () => {
      const p = Object.values((await st()).input_data_ports).find((q) => q.name === 'step');
      return p && p.data_type === 'float' && p.default_value === 0.5;
    }, { what: 'the edited port' });
    // scoped variable on the root; description
    await clickTree(page, 'CNTDMO');
    await page.click('[data-testid=add-scoped]');
    await waitFor(() => storeEval(page, (x) => Object.keys(x.machine.model.root.kind.scoped_variables).length === 2), { what: 'the scoped variable' });
    await page.fill('[data-testid=state-description]', 'counts to a limit');
    await page.click('[data-testid=state-name]');
    await waitFor(() => storeEval(page, (x) => x.machine.model.root.description === 'counts to a limit'), { what: 'the description' });
    // remove the added outcome again
    await clickTree(page, 'CNTDMO/INCRBB');
    await page.click('[data-testid=outcomes] tr >> nth=1 >> button');
    await waitFor(async () => Object.keys((await st()).outcomes).length === 3, { what: 'the removed outcome' });
  } finally {
    await s.close();
  }
});

test('library manager: the library tree, and a library dragged into the machine becomes a library state', async () => {
  const s = await session('counter', { libraries: true });
  const { page } = s;
  try {
    await page.click('[data-tab=libraries]');
    await page.waitForSelector('[data-testid=library-item][data-name=patrol]');
    await page.waitForSelector('[data-testid=library-item][data-name=wait]');
    const g = await nodeGeom(page, 'CNTDMO');
    const target = await canvasPoint(page, { x: g.x + g.w * 0.45, y: g.y + g.h * 0.85 });
    const box = await page.$eval('[data-testid=editor-canvas]', (c) => c.getBoundingClientRect().toJSON());
    await page.dragAndDrop('[data-testid=library-item][data-name=patrol]', '[data-testid=editor-canvas]', { targetPosition: { x: target.x - box.x, y: target.y - box.y } });
    const lib = await waitFor(() => storeEval(page, (x) => Object.values(x.machine.model.root.kind.states).find((c) => c.kind.type === 'library')), { what: 'the library state' });
    assert.equal(lib.kind.library_name, 'patrol');
    const rel = lib.meta?.gui?.editor_gaphas?.rel_pos?.items;
    assert.ok(rel && rel[1] > g.h * 0.5, `dropped where the pointer was: ${rel}`);
    // "Show library content" from the context menu draws the library's states inside the library state
    const lg = await waitFor(() => nodeGeom(page, `CNTDMO/${lib.id}`), { what: 'the library state on the canvas' });
    const at = await canvasPoint(page, { x: lg.x + lg.w / 2, y: lg.y + lg.h / 2 });
    await page.mouse.click(at.x, at.y, { button: 'right' });
    await page.click('[data-testid=context-menu] >> text=Show library content');
    await waitFor(() => storeEval(page, (x, id) => x.machine.model.root.kind.states[id].meta?.gui?.show_content === true, lib.id), { what: 'show_content in the meta data' });
    const inner = () => storeEval(page, (x, id) => x.layout(x.machine).byPath.get(`CNTDMO/${id}`).children.map((c) => c.path), lib.id);
    await waitFor(async () => (await inner()).length === 2, { what: 'the library content' });
    // the content's connections, the data flow from the library root's scoped variable too, stay inside the box
    const out = await storeEval(page, (x, id) => {
      const l = x.layout(x.machine);
      const L = l.byPath.get(`CNTDMO/${id}`);
      const inside = (p) => p.x >= L.x - 1e-6 && p.x <= L.x + L.w + 1e-6 && p.y >= L.y - 1e-6 && p.y <= L.y + L.h + 1e-6;
      const mine = l.conns.filter((c) => c.owner === L || c.owner.path.startsWith(`${L.path}/`));
      return { flows: mine.filter((c) => c.kind === 'data_flow').length, outside: mine.filter((c) => !c.points.every(inside)).map((c) => c.key) };
    }, lib.id);
    assert.equal(out.flows, 1, 'the data flow inside the library is laid out');
    assert.deepEqual(out.outside, []);
  } finally {
    await s.close();
  }
});

test('library state: the state editor shows and edits the runtime values of its inputs and their use flags', async () => {
  const s = await session('counter', { libraries: true });
  const { page } = s;
  try {
    await page.click('[data-tab=libraries]');
    // the fixture's wait (lib/generic), not the generic/wait that ships with rafcon-rs and is mounted too
    const fixtureWait = '[data-testid=library-item][data-name=wait][data-path="lib/generic"]';
    await page.waitForSelector(fixtureWait);
    // double-click inserts into the selected container (the root)
    await page.dblclick(fixtureWait);
    const lib = await waitFor(() => storeEval(page, (x) => Object.values(x.machine.model.root.kind.states).find((c) => c.kind.type === 'library' && c.kind.library_name === 'wait' && c.kind.library_path === 'lib/generic')), { what: 'the inserted library state' });
    await page.click('[data-tab=tree]');
    await page.click(`[data-testid=tree-row][data-path="CNTDMO/${lib.id}"]`);
    const row = '[data-testid=runtime-input] [data-testid=runtime-row][data-port=duration]';
    await page.waitForSelector(row);
    assert.equal(await page.inputValue(`${row} [data-testid=runtime-value]`), '0.1', 'the library default is shown');
    const kind = () => storeEval(page, (x, id) => x.machine.model.root.kind.states[id].kind, lib.id);
    // the checkbox shows the flag the server set on insertion
    assert.equal(await page.isChecked(`${row} [data-testid=runtime-use]`), (await kind()).use_runtime_value_input_data_ports?.['0'] === true);
    // A click toggles what the checkbox shows: wait until it shows what the server has before clicking again.
    const use = `${row} [data-testid=runtime-use]`;
    const shown = (on) => waitFor(async () => (await page.isChecked(use)) === on, { what: `the checkbox ${on ? 'on' : 'off'}` });
    if (await page.isChecked(use)) {
      await page.click(use);
      await waitFor(async () => (await kind()).use_runtime_value_input_data_ports?.['0'] === false, { what: 'the use flag off' });
      await shown(false);
    }
    await page.click(use);
    await waitFor(async () => (await kind()).use_runtime_value_input_data_ports?.['0'] === true, { what: 'the use flag' });
    await shown(true);
    await page.fill(`${row} [data-testid=runtime-value]`, '2.5');
    await page.press(`${row} [data-testid=runtime-value]`, 'Enter');
    await waitFor(async () => (await kind()).input_data_port_runtime_values?.['0'] === 2.5, { what: 'the runtime value, converted to float' });
    await page.click(`${row} [data-testid=runtime-use]`);
    await waitFor(async () => (await kind()).use_runtime_value_input_data_ports?.['0'] === false, { what: 'the use flag off' });
    assert.equal((await kind()).input_data_port_runtime_values['0'], 2.5, 'the value is kept');
    assert.equal(await page.inputValue(`${row} [data-testid=runtime-value]`), '2.5');
  } finally {
    await s.close();
  }
});

test('global variables: add, edit and delete; another browser sees the changes live', async () => {
  const s = await session();
  const { page } = s;
  const b = await openGui(browser, s.srv.url);
  try {
    await page.click('[data-tab=globals]');
    await b.page.click('[data-tab=globals]');
    await page.fill('[data-testid=gv-name]', 'speed');
    await page.fill('[data-testid=gv-value]', '1.5');
    await page.click('[data-testid=gv-add]');
    await b.page.waitForSelector('[data-testid=gv-row][data-name=speed] >> text=1.5');
    await page.click('[data-testid=gv-row][data-name=speed] .gvval');
    await page.fill('[data-testid=gv-row][data-name=speed] input', '2.5');
    await page.press('[data-testid=gv-row][data-name=speed] input', 'Enter');
    await b.page.waitForSelector('[data-testid=gv-row][data-name=speed] >> text=2.5');
    await b.page.click('[data-testid=gv-row][data-name=speed] button');
    await page.waitForSelector('[data-testid=gv-row][data-name=speed]', { state: 'detached' });
  } finally {
    await b.context.close();
    await s.close();
  }
});

test('logging view: filters by level and by the selected state', async () => {
  const s = await session();
  const { page } = s;
  try {
    await page.click('[data-testid=exec-start]');
    await waitFor(async () => (await page.textContent('[data-testid=engine-mode]')) === 'FINISHED', { timeout: 30000, what: 'the end of the run' });
    const lines = () => page.$$eval('[data-testid=log-lines] .logline', (l) => l.map((x) => x.textContent));
    // the log view catches up with a burst of lines within half a second
    const all = await waitFor(async () => {
      const l = await lines();
      return l.some((x) => /finished counting/.test(x)) ? l : null;
    }, { what: 'the run’s last log line' });
    assert.ok(all.some((l) => /counting/.test(l)), all.join('\n'));
    await page.selectOption('[data-testid=log-level]', 'ERROR');
    assert.ok((await lines()).every((l) => l.startsWith('ERROR')));
    await page.selectOption('[data-testid=log-level]', 'VERBOSE');
    await page.click('[data-testid=tree-row][data-path="CNTDMO/INCRBB"]');
    await page.check('[data-testid=log-only-selected]');
    const only = await lines();
    assert.ok(only.length > 0 && only.length < all.length, `${only.length} of ${all.length}`);
    assert.ok(only.every((l) => /counting|Increment/.test(l)), only.join('\n'));
  } finally {
    await s.close();
  }
});

test('tabs: save as writes the machine to a new folder chosen in the folder dialog; open finds it there', async () => {
  const s = await session('counter', { workspace: true });
  const { page, dir } = s;
  const target = join(dirname(dir), 'saved_copy');
  try {
    await clickTree(page, 'CNTDMO/INITAA');
    await page.fill('[data-testid=state-name]', 'Init again');
    await page.press('[data-testid=state-name]', 'Enter');
    await page.waitForSelector('[data-testid=dirty]');
    // the folder dialog lists the server's folders (list_folder): it starts next to the machine's own folder
    await page.click('[data-testid=save-as]');
    await page.waitForSelector('[data-testid=file-dialog]');
    await page.waitForSelector(`[data-testid=fd-where]:has-text("${dirname(dir)}")`);
    await page.waitForSelector('[data-testid=fd-entry][data-name=counter]');
    await page.fill('[data-testid=fd-name]', 'saved_copy');
    assert.equal(await page.textContent('[data-testid=fd-target]'), target);
    await page.click('[data-testid=fd-ok]');
    await page.waitForSelector('[data-testid=dirty]', { state: 'detached', timeout: 10000 });
    assert.ok(existsSync(join(target, 'statemachine.json')));
    assert.ok(existsSync(join(target, 'core_data.json')));
    assert.equal(await storeEval(page, (x) => x.machine.path?.endsWith('saved_copy')), true);
    // the tab now stands for the copy; open the original folder again through the dialog, browsing from the
    // server's folders into the workspace, where both are listed as state machines
    await page.click('[data-testid=open-machine]');
    await page.waitForSelector('[data-testid=file-dialog]');
    await page.click(`[data-testid=fd-entry][data-name="${dirname(dir)}"]`);
    await page.waitForSelector('[data-testid=fd-entry][data-name=saved_copy]');
    await page.dblclick('[data-testid=fd-entry][data-name=counter]');
    await page.waitForSelector('[data-testid=file-dialog]', { state: 'detached' });
    await waitFor(() => storeEval(page, (x) => x.order.length === 2), { what: 'the original machine in a second tab' });
    assert.equal(await storeEval(page, (x) => x.machine.path), dir);
  } finally {
    await s.close();
  }
});
