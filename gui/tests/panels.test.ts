// The panels' models: the tree's rows, the call tree of a run, the log view's names, the mode shown, the states a
// canvas redraws while a machine runs.
import { describe, expect, it } from 'vitest';
import { menuPosition } from '../src/canvas/CanvasView';
import { execChanges } from '../src/canvas/controller';
import { CallTree, callTree, visibleRows } from '../src/model/calltree';
import { shownMode, type MachineState, type RunItem } from '../src/model/store';
import { namePath } from '../src/panels/LogView';
import { treeRows } from '../src/panels/StateTree';
import { exec, hier, meta } from './helpers';
import { saveDecision } from '../src/panels/ScriptEditor';
import { dragSize } from '../src/App';
import { nameHeight } from '../src/canvas/renderer';
import { computeLayout } from '../src/model/layout';

const machine = () => hier('R', null, [hier('A', null, [exec('A1', null), exec('A2', null)]), exec('B', null)]);

describe('state tree rows', () => {
  it('lists the root and its children; a folded container hides its children', () => {
    expect(treeRows(machine(), new Set(), new Set()).map((r) => r.path)).toEqual(['R', 'R/A', 'R/B']);
  });
  it('lists the children of expanded containers in order, under their parent', () => {
    const rows = treeRows(machine(), new Set(['R/A']), new Set());
    expect(rows.map((r) => [r.path, r.depth])).toEqual([['R', 0], ['R/A', 1], ['R/A/A1', 2], ['R/A/A2', 2], ['R/B', 1]]);
  });
  it('expands the ancestors of a selected state', () => {
    expect(treeRows(machine(), new Set(), new Set(['R/A'])).map((r) => r.path)).toContain('R/A/A2');
  });
});

let seq = 0;
const call = (path: string, extra: Partial<RunItem> = {}): RunItem => ({ seq: ++seq, type: 'call', path, name: path.split('/').pop()!, data: null, time: seq, ...extra });
const ret = (path: string, outcome = 'success'): RunItem => ({ seq: ++seq, type: 'return', path, name: path.split('/').pop()!, data: null, time: seq, outcome: { id: 0, name: outcome } });

describe('execution history as a tree of calls', () => {
  it('nests the calls made while a state ran inside its call, each with its return', () => {
    const roots = callTree([call('R'), call('R', { container: true }), call('R/A'), ret('R/A'), call('R/B'), ret('R/B', 'done'), ret('R'), ret('R')]);
    expect(roots).toHaveLength(1);
    const [children] = roots[0].children;
    expect(children.call.container).toBe(true);
    expect(children.children.map((c) => [c.call.path, c.ret?.outcome?.name])).toEqual([['R/A', 'success'], ['R/B', 'done']]);
    expect(roots[0].ret).not.toBeNull();
  });
  it('puts the calls of a run started inside the machine at the top and keeps a call without return open', () => {
    const roots = callTree([call('R/A/A1'), ret('R/A/A1'), call('R/A/A2')]);
    expect(roots.map((r) => r.call.path)).toEqual(['R/A/A1', 'R/A/A2']);
    expect(roots[1].ret).toBeNull();
  });
  it('a state called again (a loop) gets a node per call', () => {
    const roots = callTree([call('R'), call('R/A'), ret('R/A'), call('R/A'), ret('R/A'), ret('R')]);
    expect(roots[0].children).toHaveLength(2);
  });
  it('grows with a live run without rebuilding the nodes already there', () => {
    const items = [call('R'), call('R/A')];
    const t = new CallTree().update(items);
    const first = t.roots[0];
    items.push(ret('R/A'), call('R/B'));
    t.update(items);
    expect(t.roots[0]).toBe(first);
    expect(first.children.map((c) => c.call.path)).toEqual(['R/A', 'R/B']);
  });
  it('leaves out the children of folded calls', () => {
    const roots = callTree([call('R'), call('R/A'), ret('R/A'), ret('R'), call('S')]);
    expect(visibleRows(roots, new Set()).map((n) => n.call.path)).toEqual(['R', 'R/A', 'S']);
    expect(visibleRows(roots, new Set([roots[0].index])).map((n) => n.call.path)).toEqual(['R', 'S']);
  });
});

describe('log view', () => {
  it('names a state by its path of names inside the machine', () => {
    const root = machine();
    expect(namePath(root, 'R/A/A2')).toBe('a/a2');
    expect(namePath(root, 'R')).toBe('r');
  });
  it('keeps the ids of a path it cannot resolve', () => {
    expect(namePath(machine(), 'R/A/ZZ')).toBe('a/ZZ');
    expect(namePath(machine(), 'Q/A')).toBe('Q/A');
  });
});

describe('the mode shown', () => {
  const m = (mode: string, held: boolean) => ({ execution: { mode }, held }) as unknown as MachineState;
  it('shows "run to" only while the execution runs to the target', () => {
    expect(shownMode(m('RUN_TO_SELECTED_STATE', false))).toBe('RUN_TO_SELECTED_STATE');
    expect(shownMode(m('RUN_TO_SELECTED_STATE', true))).toBe('PAUSED');
  });
  it('shows other modes as they are', () => {
    expect(shownMode(m('STARTED', false))).toBe('STARTED');
    expect(shownMode(m('PAUSED', true))).toBe('PAUSED');
  });
});

describe('redrawing a running machine', () => {
  it('redraws the states entered, left and held', () => {
    const prev = { active: new Set(['R', 'R/A']), waiting: new Set<string>(), held: null };
    const next = { active: new Set(['R', 'R/B']), waiting: new Set(['R/C']), held: 'R/B' };
    expect(execChanges(prev, next).sort()).toEqual(['R/A', 'R/B', 'R/C']);
  });
  it('redraws nothing when the execution did not change', () => {
    const s = new Set(['R']);
    expect(execChanges({ active: s, waiting: new Set(), held: null }, { active: new Set(['R']), held: null })).toEqual([]);
  });
});

describe('menus stay inside the window', () => {
  it('opens at the pointer when there is room', () => {
    expect(menuPosition(100, 50, 220, 500, 1200, 800)).toEqual({ left: 100, top: 50 });
  });
  it('moves up and left when the pointer is near the lower right corner', () => {
    const p = menuPosition(1150, 700, 220, 500, 1200, 800);
    expect(p.left + 220).toBeLessThanOrEqual(1200);
    expect(p.top + 500).toBeLessThanOrEqual(800);
  });
  it('keeps the top left corner inside a window smaller than the menu', () => {
    const p = menuPosition(50, 300, 220, 900, 1200, 600);
    expect(p.top).toBeGreaterThanOrEqual(0);
  });
});

describe('saving a script two users edit', () => {
  it('saves when the server still has the text the editing began from', () => {
    expect(saveDecision('a', 'a', 'b')).toBe('save');
  });
  it('finds a conflict when someone else saved meanwhile', () => {
    expect(saveDecision('a', 'c', 'b')).toBe('conflict');
  });
  it('has nothing to save when both came to the same text', () => {
    expect(saveDecision('a', 'b', 'b')).toBe('nothing');
  });
});

describe('resizing panels', () => {
  it('follows the pointer, not below a minimum nor over three quarters of the window', () => {
    expect(dragSize(270, 100, 1600)).toBe(370);
    expect(dragSize(270, -500, 1600)).toBe(120);
    expect(dragSize(270, 5000, 1600)).toBe(1200);
  });
});

describe('container names', () => {
  it('are fitted into the band above their children', () => {
    const root = computeLayout(hier('R', meta([0, 0], [400, 300]), [exec('A', meta([20, 60], [80, 80]))]));
    expect(root.root.nameSize.y).toBeCloseTo(120);
    expect(nameHeight(root.root)).toBeLessThan(60 - root.root.nameRel.y);
  });
  it('are at most 2.5 border widths high, when no child lies under them too', () => {
    const l = computeLayout(hier('R', meta([0, 0], [400, 300]), [exec('A', meta([20, 200], [80, 80]))]));
    expect(nameHeight(l.root)).toBeCloseTo(2.5 * l.root.bw);
  });
  it('of execution states keep their name box', () => {
    const l = computeLayout(hier('R', meta([0, 0], [400, 300]), [exec('A', meta([20, 200], [80, 80]))]));
    const a = l.byPath.get('R/A')!;
    expect(nameHeight(a)).toBeCloseTo(a.nameSize.y);
  });
});
