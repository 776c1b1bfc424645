// Specification of the display geometry: RAFCON's defaults, ports on borders, clamping and connection points.
import { describe, expect, it } from 'vitest';
import { computeLayout, defaultChildRect, defaultPortPositions, needsAutoLayout, portSide, replaceStateAt, snapPort, stateAt } from '../src/model/layout';
import { bottles, exec, hier, meta, port } from './helpers';

const close = (a: { x: number; y: number }, b: [number, number], eps = 0.01) => {
  expect(Math.abs(a.x - b[0])).toBeLessThan(eps);
  expect(Math.abs(a.y - b[1])).toBeLessThan(eps);
};

describe('default child placement (rafcon-gui-layout.md 3.2)', () => {
  it('puts children of a 100×100 parent on the documented grid, 20 % of the parent, then shifts a layer', () => {
    const got = [0, 1, 2, 3, 4, 5, 6].map((n) => defaultChildRect(n, 100, 100));
    expect(got.slice(0, 6).map((r) => [r.x, r.y])).toEqual([[8, 24], [32, 24], [56, 24], [8, 60], [32, 60], [56, 60]]);
    expect(got[0].s).toBe(20);
    expect(got[6].x).toBeCloseTo(10);
    expect(got[6].y).toBeCloseTo(26);
  });
});

describe('default ports (rafcon-gui-layout.md 3.5)', () => {
  it('matches the verified 20×20 example: income, aborted, preempted, outcome 0, input', () => {
    const s = exec('L1', null, { inputs: [port(0, 'x')] });
    const d = defaultPortPositions(s, 20, 20);
    close(d.get('income')!, [0, 2]);
    close(d.get('outcome-1')!, [18, 0]);
    close(d.get('outcome-2')!, [16.4, 0]);
    close(d.get('outcome0')!, [20, 2]);
    close(d.get('input_data_port0')!, [0, 18]);
  });
});

describe('port sides and snapping (rafcon-gui-layout.md 2.5)', () => {
  it('derives the side from the diagonals of the port track', () => {
    expect(portSide({ x: 50, y: 0 }, 100, 100)).toBe('top');
    expect(portSide({ x: 100, y: 50 }, 100, 100)).toBe('right');
    expect(portSide({ x: 50, y: 100 }, 100, 100)).toBe('bottom');
    expect(portSide({ x: 0, y: 50 }, 100, 100)).toBe('left');
    expect(portSide({ x: 0, y: 0 }, 100, 100)).toBe('left');
    expect(portSide({ x: 100, y: 0 }, 100, 100)).toBe('right');
    expect(portSide({ x: 0, y: 100 }, 100, 100)).toBe('bottom');
  });

  it('puts the perpendicular coordinate on the track inset by bw/2 and keeps the other', () => {
    // 100×100: bw = 4, track at 2 and 98
    expect(snapPort({ x: 0, y: 30 }, 100, 100)).toEqual({ x: 2, y: 30 });
    expect(snapPort({ x: 100, y: 30 }, 100, 100)).toEqual({ x: 98, y: 30 });
    expect(snapPort({ x: 40, y: 100 }, 100, 100)).toEqual({ x: 40, y: 98 });
  });
});

describe('computeLayout', () => {
  it('places children relative to the parent and ports relative to their state', () => {
    const l = computeLayout(bottles());
    const sing = l.byPath.get('GLSUJY/PXTKIH')!;
    expect(sing.x).toBeCloseTo(14.576);
    expect(sing.y).toBeCloseTo(41.26);
    expect(sing.bw).toBeCloseTo(29.685 / 25);
    const out = sing.portByKey.get('outcome0')!;
    expect(out.side).toBe('right');
    close(out, [44.786, 44.228]);
  });

  it('computes the automatic connection points of the worked example (rafcon-gui-layout.md 6)', () => {
    const l = computeLayout(bottles());
    const root = l.byPath.get('GLSUJY')!;
    const t8 = root.conns.find((c) => c.key === 'transition2')!; // Sing.done → Decimate
    close(t8.points[1], [47.161, 44.228]);
    close(t8.points[2], [58.55, 44.498]);
    const start = root.conns.find((c) => c.key === 'transition1')!; // root income → Sing
    close(start.points[1], [6.926, 47.653]);
    expect(start.label).toBeNull();
    const toEnd = root.conns.find((c) => c.key === 'transition3')!; // Decimate → root outcome
    close(toEnd.points[toEnd.points.length - 2], [142.745, 72.08]);
    expect(t8.label).toBe('done');
    expect(t8.lw).toBeCloseTo(86.579 / 25 / 8);
  });

  it('forces the root to (0, 0) and gives a root without layout the size 100×100', () => {
    const l = computeLayout(hier('R', meta([30, 40], null), []));
    expect([l.root.x, l.root.y, l.root.w, l.root.h]).toEqual([0, 0, 100, 100]);
  });

  it('displays a child larger than its parent clamped into the parent’s inner area', () => {
    const l = computeLayout(hier('R', meta([0, 0], [100, 50]), [exec('C', meta([80, -10], [300, 30]))]));
    const c = l.byPath.get('R/C')!;
    const bw = 50 / 25;
    expect(c.x).toBeGreaterThanOrEqual(bw);
    expect(c.y).toBeGreaterThanOrEqual(bw);
    expect(c.x + c.w).toBeLessThanOrEqual(100 - bw + 1e-9);
    expect(c.w).toBeCloseTo(100 - 2 * bw);
  });

  it('attaches data flows to container and child ports by port id', () => {
    const s = hier('R', meta([0, 0], [200, 100]), [exec('A', meta([20, 20], [40, 40]), { inputs: [port(0, 'x')], outputs: [port(1, 'y')] })], {
      inputs: [port(3, 'in')], outputs: [port(4, 'out')], scoped: [port(5, 'sv')],
      flows: [['R', 3, 'A', 0], ['A', 1, 'R', 5], ['R', 5, 'R', 4]],
    });
    const l = computeLayout(s);
    const conns = l.root.conns.filter((c) => c.kind === 'data_flow');
    expect(conns.map((c) => [c.from.key, c.to.key])).toEqual([
      ['input_data_port3', 'input_data_port0'],
      ['output_data_port1', 'scoped_variable5'],
      ['scoped_variable5', 'output_data_port4'],
    ]);
    expect(conns[0].label).toBe('in');
    expect(l.root.portByKey.get('scoped_variable5')!.side).toBe('bottom');
  });

  it('uses preview patches over stored values (drag feedback)', () => {
    const l = computeLayout(bottles(), { preview: new Map([['GLSUJY/PXTKIH', { relPos: { x: 20, y: 30 } }]]) });
    expect(l.byPath.get('GLSUJY/PXTKIH')!.x).toBe(20);
  });
});

describe('needsAutoLayout', () => {
  it('is false for a machine laid out in RAFCON and true for one without meta data', () => {
    expect(needsAutoLayout(bottles())).toBe(false);
    expect(needsAutoLayout(hier('R', null, [exec('A', null), hier('B', null, [exec('C', null)])]))).toBe(true);
  });

  it('is true when children are as large as their parents (generated workloads with placeholder sizes)', () => {
    const s = hier('R', meta([0, 0], [120, 90]), [hier('A', meta([20, 20], [120, 90]), [exec('B', meta([20, 20], [120, 90])), exec('C', meta([160, 20], [120, 90]))])]);
    expect(needsAutoLayout(s)).toBe(true);
  });
});

describe('replaceStateAt', () => {
  it('replaces one subtree, keeps the child order and shares the untouched siblings', () => {
    const root = bottles();
    const next = replaceStateAt(root, 'GLSUJY/PXTKIH', { ...stateAt(root, 'GLSUJY/PXTKIH')!, name: 'Sing loud' });
    expect(stateAt(next, 'GLSUJY/PXTKIH')!.name).toBe('Sing loud');
    expect(Object.keys((next.kind as any).states)).toEqual(['PXTKIH', 'NDIVLD']);
    expect((next.kind as any).states.NDIVLD).toBe((root.kind as any).states.NDIVLD);
    expect(stateAt(root, 'GLSUJY/PXTKIH')!.name).toBe('pxtkih');
  });
});

describe('updateLayout (drag previews in big machines)', () => {
  it('gives the same geometry as a full layout with the preview, rebuilding only the dragged state’s container', async () => {
    const { updateLayout } = await import('../src/model/layout');
    const inner = hier('B', meta([40, 20], [100, 70]), [exec('C', meta([10, 20], [20, 20])), exec('D', meta([50, 20], [20, 20]))], { transitions: [[null, null, 'C', null], ['C', 0, 'D', null], ['D', 0, 'B', 0]] });
    const root = hier('R', meta([0, 0], [200, 120]), [exec('A', meta([10, 20], [20, 20])), inner], { transitions: [[null, null, 'A', null], ['A', 0, 'B', null]] });
    const preview = new Map([['R/B/C', { relPos: { x: 15, y: 30 } }]]);
    const full = computeLayout(root, { preview });
    const base = computeLayout(root);
    const keepA = base.byPath.get('R/A');
    const upd = updateLayout(base, { preview });
    expect(upd.byPath.get('R/A')).toBe(keepA);
    for (const p of ['R/B/C', 'R/B/D', 'R/B']) {
      const a = full.byPath.get(p)!;
      const b = upd.byPath.get(p)!;
      expect([b.x, b.y, b.w, b.h]).toEqual([a.x, a.y, a.w, a.h]);
      expect(b.ports.map((q) => [q.key, q.x, q.y, q.ins, q.outs])).toEqual(a.ports.map((q) => [q.key, q.x, q.y, q.ins, q.outs]));
    }
    expect(upd.byPath.get('R/B')!.conns.map((c) => c.points)).toEqual(full.byPath.get('R/B')!.conns.map((c) => c.points));
    expect(upd.nodes).toHaveLength(full.nodes.length);
    expect(upd.root.children[1]).toBe(upd.byPath.get('R/B'));
  });
});

describe('library content (rafcon-gui-layout.md 2.7 and 4.5)', () => {
  const content = hier('LIBROOT', meta([0, 0], [100, 60]), [exec('GO', meta([10, 20], [30, 30])), exec('LOOK', meta([55, 20], [30, 30]))], { transitions: [[null, null, 'GO', null], ['GO', 0, 'LOOK', null], ['LOOK', 0, 'LIBROOT', 0]] });
  const lib = (show: boolean) => ({
    ...exec('LIBST', { gui: { editor_gaphas: { rel_pos: { __jsonqualname__: '__builtin__.tuple', items: [20, 20] }, size: { __jsonqualname__: '__builtin__.tuple', items: [50, 30] } }, show_content: show } }),
    kind: { type: 'library' as const, library_path: 'robot', library_name: 'patrol', version: '0.1', input_data_port_runtime_values: {}, use_runtime_value_input_data_ports: {}, output_data_port_runtime_values: {}, use_runtime_value_output_data_ports: {} },
  });
  const machine = (show: boolean) => hier('R', meta([0, 0], [200, 100]), [lib(show)]);

  it('draws the content inside the library state when show_content is set, under library paths', () => {
    const l = computeLayout(machine(true), { libraryContent: () => content });
    const L = l.byPath.get('R/LIBST')!;
    const go = l.byPath.get('R/LIBST/LIBROOT/GO')!;
    expect(L.showsContent).toBe(true);
    expect(go.inLibrary).toBe(true);
    expect(go.x).toBeGreaterThanOrEqual(L.x + L.bw);
    expect(go.x + go.w).toBeLessThanOrEqual(L.x + L.w - L.bw + 1e-9);
    expect(go.w / 30).toBeCloseTo(Math.min((50 - 2 * L.bw) / 100, (30 - 2 * L.bw) / 60));
    // the library root's start transition now starts at the library state's income
    const start = L.conns.find((c) => c.to.node === go)!;
    expect(start.from).toBe(L.portByKey.get('income'));
  });

  it('keeps the data flows of the content inside the library state, also those from the library root’s scoped variables', () => {
    const withScoped = hier('LIBROOT', meta([0, 0], [100, 60]), [exec('GO', meta([10, 20], [30, 30]), { inputs: [port(1, 'x')] })], {
      scoped: [port(5, 'counter')],
      flows: [['LIBROOT', 5, 'GO', 1]],
    });
    const l = computeLayout(machine(true), { libraryContent: () => withScoped });
    const L = l.byPath.get('R/LIBST')!;
    const flow = l.conns.find((c) => c.kind === 'data_flow')!;
    expect(flow).toBeDefined();
    for (const p of flow.points) {
      expect(p.x).toBeGreaterThanOrEqual(L.x - 1e-9);
      expect(p.x).toBeLessThanOrEqual(L.x + L.w + 1e-9);
      expect(p.y).toBeGreaterThanOrEqual(L.y - 1e-9);
      expect(p.y).toBeLessThanOrEqual(L.y + L.h + 1e-9);
    }
  });

  it('shows nothing inside when show_content is off or the content has not arrived', () => {
    expect(computeLayout(machine(false), { libraryContent: () => content }).byPath.has('R/LIBST/LIBROOT/GO')).toBe(false);
    expect(computeLayout(machine(true), { libraryContent: () => null }).byPath.has('R/LIBST/LIBROOT/GO')).toBe(false);
  });
});

describe('needsAutoLayout tolerance', () => {
  it('keeps a RAFCON layout whose children stick out of their parent a little', () => {
    const s = hier('R', meta([0, 0], [100, 100]), [exec('A', meta([-3, 10], [30, 30])), exec('B', meta([75, 10], [30, 30])), exec('C', meta([40, 90], [20, 15]))]);
    expect(needsAutoLayout(s)).toBe(false);
  });
});
