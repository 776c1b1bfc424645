// Specification of the edit commands built from gestures (docs/protocol.md section 6, rafcon-gui-layout.md 2.6/5.1).
import { describe, expect, it } from 'vitest';
import { addStateEdit, clampedMove, connectEdit, copySelection, moveEdit, newState, pasteEdits, portMoveEdit, removeEdits, resizeEdit, resizedFrame } from '../src/model/edits';
import { computeLayout } from '../src/model/layout';
import { DECIDER_ID } from '../src/model/types';
import { bottles, exec, hier, meta, port } from './helpers';

const lay = () => computeLayout(bottles());

describe('connections drawn from port to port', () => {
  it('a child outcome to a sibling income becomes a transition owned by the parent', () => {
    const l = lay();
    const a = l.byPath.get('GLSUJY/NDIVLD')!.portByKey.get('outcome0')!;
    const b = l.byPath.get('GLSUJY/PXTKIH')!.portByKey.get('income')!;
    expect(connectEdit(a, b)).toEqual({ edit: { op: 'add_transition', container: 'GLSUJY', from_state: 'NDIVLD', from_outcome: 0, to_state: 'PXTKIH', to_outcome: null } });
  });

  it('the container income to a child income is the start transition', () => {
    const l = lay();
    const r = connectEdit(l.root.portByKey.get('income')!, l.byPath.get('GLSUJY/NDIVLD')!.portByKey.get('income')!);
    expect(r).toEqual({ edit: { op: 'add_transition', container: 'GLSUJY', from_state: null, from_outcome: null, to_state: 'NDIVLD', to_outcome: null } });
  });

  it('a child outcome to an outcome of the parent ends the parent', () => {
    const l = lay();
    const r = connectEdit(l.byPath.get('GLSUJY/PXTKIH')!.portByKey.get('outcome-1')!, l.root.portByKey.get('outcome-1')!);
    expect(r).toEqual({ edit: { op: 'add_transition', container: 'GLSUJY', from_state: 'PXTKIH', from_outcome: -1, to_state: 'GLSUJY', to_outcome: -1 } });
  });

  it('refuses mixing logical and data ports, and connections starting at the root’s outcomes', () => {
    const s = hier('R', meta([0, 0], [200, 100]), [exec('A', meta([20, 20], [40, 40]), { inputs: [port(0, 'x')] })], { outputs: [port(4, 'out')] });
    const l = computeLayout(s);
    const a = l.byPath.get('R/A')!;
    expect('error' in connectEdit(a.portByKey.get('outcome0')!, a.portByKey.get('input_data_port0')!)).toBe(true);
    expect('error' in connectEdit(l.root.portByKey.get('outcome0')!, a.portByKey.get('income')!)).toBe(true);
  });

  it('data flows: container input → child input is owned by the container, child output → container output by the parent', () => {
    const s = hier('R', meta([0, 0], [200, 100]), [exec('A', meta([20, 20], [40, 40]), { inputs: [port(0, 'x')], outputs: [port(1, 'y')] })], { inputs: [port(3, 'in')], outputs: [port(4, 'out')] });
    const l = computeLayout(s);
    const a = l.byPath.get('R/A')!;
    expect(connectEdit(l.root.portByKey.get('input_data_port3')!, a.portByKey.get('input_data_port0')!)).toEqual({ edit: { op: 'add_data_flow', container: 'R', from_state: 'R', from_key: 3, to_state: 'A', to_key: 0 } });
    expect(connectEdit(a.portByKey.get('output_data_port1')!, l.root.portByKey.get('output_data_port4')!)).toEqual({ edit: { op: 'add_data_flow', container: 'R', from_state: 'A', from_key: 1, to_state: 'R', to_key: 4 } });
  });
});

describe('moving and resizing', () => {
  it('a move writes rel_pos and size as tuples, clamped into the parent’s inner area, keeping other keys', () => {
    const l = lay();
    const n = l.byPath.get('GLSUJY/PXTKIH')!;
    const e = moveEdit(n, { x: -50, y: 10 }) as any;
    expect(e.op).toBe('set_meta');
    expect(e.path).toBe('GLSUJY/PXTKIH');
    const g = e.meta.gui.editor_gaphas;
    expect(g.rel_pos.__jsonqualname__).toBe('__builtin__.tuple');
    expect(g.rel_pos.items[0]).toBeCloseTo(86.579 / 25);
    expect(g.rel_pos.items[1]).toBe(10);
    expect(g.size.items).toEqual([30.804, 29.685]);
    expect(e.meta.outcome0).toBeDefined();
    expect(clampedMove(n, { x: 1000, y: 1000 }).x).toBeCloseTo(149.671 - 86.579 / 25 - 30.804);
  });

  it('a resize re-snaps the ports onto the new border and respects the minimum size', () => {
    const l = lay();
    const n = l.byPath.get('GLSUJY/PXTKIH')!;
    const f = resizedFrame(n, 'se', 10, -100);
    expect(f.size.y).toBeCloseTo(Math.min(149.671, 86.579) / 50);
    const e = resizeEdit(n, n.rel, { x: 40, y: 30 }) as any;
    const out = e.meta.outcome0.gui.editor_gaphas.rel_pos.items;
    expect(out[0]).toBeCloseTo(40 - 30 / 25 / 2);
    expect(out[1]).toBeCloseTo(2.968);
  });

  it('moving a port along the border writes its snapped centre', () => {
    const l = lay();
    const p = l.byPath.get('GLSUJY/PXTKIH')!.portByKey.get('outcome0')!;
    const e = portMoveEdit(p, { x: 15, y: 40 }) as any;
    const bw = 29.685 / 25;
    expect(e.meta.outcome0.gui.editor_gaphas.rel_pos.items).toEqual([15, 29.685 - bw / 2]);
  });
});

describe('new states', () => {
  it('a barrier concurrency state comes with its decider', () => {
    const s = newState('barrier_concurrency', 'BARRIE', 'B', { x: 0, y: 0 }, { x: 50, y: 50 }) as any;
    expect(Object.keys(s.kind.states)).toEqual([DECIDER_ID]);
    expect(s.kind.states[DECIDER_ID].kind.type).toBe('decider');
  });

  it('a new state gets an id not used by its siblings and RAFCON’s default size', () => {
    const l = lay();
    const e = addStateEdit(l.root, 'execution', null) as any;
    expect(e.op).toBe('add_state');
    expect(e.parent).toBe('GLSUJY');
    expect(['GLSUJY', 'PXTKIH', 'NDIVLD']).not.toContain(e.state.id);
    expect(e.state.id).toMatch(/^[A-Z]{6}$/);
    expect(e.state.meta.gui.editor_gaphas.size.items[0]).toBeCloseTo(0.2 * 86.579);
    expect(e.state.outcomes['0'].name).toBe('success');
  });
});

describe('clipboard', () => {
  it('copies sibling states with the transitions between them and pastes with fresh ids', () => {
    const root = bottles();
    const l = computeLayout(root);
    const kids = Object.values((root.kind as any).states) as any[];
    const clip = copySelection(root, kids);
    expect(clip.transitions.map((t) => [t.from_state, t.to_state])).toEqual([['PXTKIH', 'NDIVLD']]);
    const e = pasteEdits(l.root, clip) as any;
    expect(e.op).toBe('batch');
    const adds = e.edits.filter((x: any) => x.op === 'add_state');
    expect(adds).toHaveLength(2);
    const ids = adds.map((x: any) => x.state.id);
    expect(ids).not.toContain('PXTKIH');
    const t = e.edits.find((x: any) => x.op === 'add_transition');
    expect([t.from_state, t.to_state]).toEqual(ids);
  });

  it('deleting a selection removes connections and states in one batch', () => {
    const l = lay();
    const e = removeEdits({ states: [l.byPath.get('GLSUJY/PXTKIH')!], conns: [{ owner: l.root, kind: 'transition', id: 3 }] }) as any;
    expect(e.edits).toEqual([{ op: 'remove_transition', container: 'GLSUJY', id: 3 }, { op: 'remove_state', path: 'GLSUJY/PXTKIH' }]);
    expect(removeEdits({ states: [l.root], conns: [] })).toBeNull();
  });
});

describe('group and ungroup keep the states where they are (rafcon-gui-layout.md 3.8)', () => {
  it('group: the frame is the bounding box grown by bw(parent), 2.5·bw at the top; children move into it', async () => {
    const { groupEdit, ungroupEdit } = await import('../src/model/edits');
    const l = lay();
    const sing = l.byPath.get('GLSUJY/PXTKIH')!;
    const dec = l.byPath.get('GLSUJY/NDIVLD')!;
    const e = groupEdit(l.root, [sing, dec], 'GROUPA') as any;
    expect(e.edits[0]).toEqual({ op: 'group', container: 'GLSUJY', states: ['PXTKIH', 'NDIVLD'], scoped_variables: [], new_state_id: 'GROUPA', name: 'Group' });
    const m = l.root.bw;
    const frame = e.edits[1].meta.gui.editor_gaphas;
    expect(frame.rel_pos.items[0]).toBeCloseTo(14.576 - m);
    expect(frame.rel_pos.items[1]).toBeCloseTo(41.26 - 2.5 * m);
    const singMeta = e.edits[2];
    expect(singMeta.path).toBe('GLSUJY/GROUPA/PXTKIH');
    // same canvas position: group origin + new rel_pos = old rel_pos
    expect(frame.rel_pos.items[0] + singMeta.meta.gui.editor_gaphas.rel_pos.items[0]).toBeCloseTo(14.576);
    expect(singMeta.meta.outcome0).toBeDefined();
    // ungroup of a container moves its children back by its rel_pos
    const s = hier('R', meta([0, 0], [200, 100]), [hier('G', meta([50, 20], [100, 60]), [exec('A', meta([10, 15], [20, 20]))])]);
    const u = ungroupEdit(computeLayout(s).byPath.get('R/G')!) as any;
    expect(u.edits[0]).toEqual({ op: 'ungroup', path: 'R/G' });
    expect(u.edits[1].path).toBe('R/A');
    expect(u.edits[1].meta.gui.editor_gaphas.rel_pos.items).toEqual([60, 35]);
  });
});

describe('snapping while moving', () => {
  it('aligns a moved state with a sibling’s edge within the tolerance and leaves it alone farther away', async () => {
    const { snapMove } = await import('../src/model/edits');
    const l = computeLayout(hier('R', meta([0, 0], [200, 100]), [exec('A', meta([20, 20], [40, 40])), exec('B', meta([100, 50], [20, 20]))]));
    const b = l.byPath.get('R/B')!;
    expect(snapMove(b, { x: 100, y: 20.8 }, 1).y).toBe(20); // top edges aligned
    expect(snapMove(b, { x: 100, y: 39.5 }, 1).y).toBe(40); // bottom edges aligned
    expect(snapMove(b, { x: 100, y: 47 }, 1).y).toBe(47); // nothing near
    expect(snapMove(b, { x: 4.6, y: 47 }, 1).x).toBe(4); // the parent's inner edge (bw = 4)
  });
});

describe('new and pasted states land in free space', () => {
  const rectOf = (e: any) => {
    const g = (e.state ?? e).meta.gui.editor_gaphas;
    return { x: g.rel_pos.items[0], y: g.rel_pos.items[1], w: g.size.items[0], h: g.size.items[1] };
  };
  const overlaps = (a: { x: number; y: number; w: number; h: number }, b: { x: number; y: number; w: number; h: number }) =>
    a.x < b.x + b.w && a.x + a.w > b.x && a.y < b.y + b.h && a.y + a.h > b.y;

  it('a state added where another one is lies beside it, not on it', () => {
    const s = hier('R', meta([0, 0], [400, 300]), [exec('A', meta([150, 100], [80, 80]))]);
    const l = computeLayout(s);
    const a = l.byPath.get('R/A')!;
    // asked for the middle of A
    const e: any = addStateEdit(l.root, 'execution', { x: a.x + 40, y: a.y + 40 });
    const r = rectOf(e);
    expect(overlaps(r, { x: 150, y: 100, w: 80, h: 80 })).toBe(false);
    expect(r.x >= l.root.bw && r.y >= l.root.bw && r.x + r.w <= 400 - l.root.bw && r.y + r.h <= 300 - l.root.bw).toBe(true);
  });

  it('a state added without a place avoids every child and the transitions between them', () => {
    const kids = [exec('A', meta([12, 12], [60, 60])), exec('B', meta([200, 12], [60, 60]))];
    const s = hier('R', meta([0, 0], [300, 200]), kids, { transitions: [['A', 0, 'B', null]] });
    const l = computeLayout(s);
    const e: any = addStateEdit(l.root, 'execution', null);
    const r = rectOf(e);
    for (const k of l.root.children) expect(overlaps(r, { x: k.rel.x, y: k.rel.y, w: k.w, h: k.h })).toBe(false);
    // the transition runs from A's right side to B's left side at y ≈ 12..72: the new state is not on that band
    const t = l.root.conns.find((c) => c.kind === 'transition')!;
    const ys = t.points.slice(1, -1).map((p) => p.y - l.root.y);
    expect(r.y > Math.max(...ys) || r.y + r.h < Math.min(...ys)).toBe(true);
  });

  it('pasted states keep their arrangement and move off the states they were copied from', () => {
    const s = hier('R', meta([0, 0], [400, 300]), [exec('A', meta([20, 20], [60, 60])), exec('B', meta([100, 20], [60, 60]))]);
    const l = computeLayout(s);
    const clip = copySelection(s, [l.byPath.get('R/A')!.state, l.byPath.get('R/B')!.state]);
    const e: any = pasteEdits(l.root, clip);
    const [a, b] = e.edits.filter((x: any) => x.op === 'add_state').map(rectOf);
    expect(b.x - a.x).toBeCloseTo(80);
    expect(b.y - a.y).toBeCloseTo(0);
    for (const k of l.root.children) for (const r of [a, b]) expect(overlaps(r, { x: k.rel.x, y: k.rel.y, w: k.w, h: k.h })).toBe(false);
  });
});
