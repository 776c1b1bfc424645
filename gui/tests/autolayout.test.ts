// Specification of the automatic layout for machines without one: execution order, nesting, no overlaps.
import { describe, expect, it } from 'vitest';
import { containerFrame, executionOrder, layeredPlace, layoutTree, quickLayout, type LayoutTree } from '../src/model/autolayout';
import { computeLayout, type LNode } from '../src/model/layout';
import { exec, hier } from './helpers';

function deep(levels: number): any {
  let s: any = exec('LEAF', null);
  for (let d = levels - 1; d >= 1; d--) s = hier(`L${d}`, null, [s, exec(`S${d}`, null)], { transitions: [[null, null, s.id, null], [s.id, 0, `S${d}`, null]] });
  return s;
}

describe('executionOrder', () => {
  it('follows the transitions from the start state, then the remaining children', () => {
    const s = hier('R', null, [exec('C', null), exec('B', null), exec('A', null), exec('X', null)], { transitions: [[null, null, 'A', null], ['A', 0, 'B', null], ['B', 0, 'C', null]] });
    expect(executionOrder(s)).toEqual(['A', 'B', 'C', 'X']);
  });
});

describe('quickLayout', () => {
  const root = deep(8);
  const auto = quickLayout(root);
  const l = computeLayout(root, { auto, autoOverridesStored: true });

  it('gives every state of an 8-level machine a frame inside its parent’s inner area, untouched by clamping', () => {
    expect(l.nodes).toHaveLength(15);
    for (const n of l.nodes) {
      if (!n.parent) continue;
      const p = auto.get(n.path)!;
      expect(n.rel.x).toBeCloseTo(p.relPos!.x);
      expect(n.rel.y).toBeCloseTo(p.relPos!.y);
      expect(n.w).toBeCloseTo(p.size!.x);
    }
  });

  it('keeps siblings apart and below the parent’s name', () => {
    const overlap = (a: LNode, b: LNode) => a.x < b.x + b.w && b.x < a.x + a.w && a.y < b.y + b.h && b.y < a.y + a.h;
    for (const n of l.nodes) {
      for (let i = 0; i < n.children.length; i++) {
        for (let j = i + 1; j < n.children.length; j++) expect(overlap(n.children[i], n.children[j])).toBe(false);
        expect(n.children[i].y).toBeGreaterThanOrEqual(n.y + n.nameRel.y + n.nameSize.y - 1e-9);
      }
    }
  });

  it('reduces the machine to its structure (no state data)', () => {
    const t = layoutTree(root);
    expect(JSON.parse(JSON.stringify(t)).children).toHaveLength(2);
  });
});

describe('containerFrame', () => {
  it('leaves room for the border band that the frame’s own size implies', () => {
    const f = containerFrame(500, 300);
    const bw = Math.min(f.w, f.h) / 25;
    expect(f.ox).toBeGreaterThan(bw);
    expect(f.ox + 500).toBeLessThan(f.w - bw);
    expect(f.oy + 300).toBeLessThan(f.h - bw);
  });
});

function flat(n: number, edges: [number, number][], w = 80, h = 60): LayoutTree {
  return {
    path: 'R',
    w: 0,
    h: 0,
    children: Array.from({ length: n }, (_, i) => ({ path: `R/C${i}`, w, h, children: [], edges: [], outcomes: [-2, -1, 0] })),
    edges,
    edgeInfo: edges.map((_, i) => ({ id: i + 1, outcome: 0 })),
  };
}

describe('layeredPlace', () => {
  it('puts each state of a chain one layer to the right of its predecessor', () => {
    const p = layeredPlace(flat(3, [[0, 1], [1, 2]]));
    expect(p.positions[1].x).toBeGreaterThan(p.positions[0].x + 80);
    expect(p.positions[2].x).toBeGreaterThan(p.positions[1].x + 80);
  });

  it('stacks states without transitions between them (concurrent branches) in columns, not overlapping', () => {
    const p = layeredPlace(flat(12, []));
    for (let i = 0; i < 12; i++)
      for (let j = i + 1; j < 12; j++) {
        const a = p.positions[i], b = p.positions[j];
        expect(a.x < b.x + 80 && b.x < a.x + 80 && a.y < b.y + 60 && b.y < a.y + 60).toBe(false);
      }
    // about RAFCON's editor proportions, not one endless column
    expect(p.cw / p.ch).toBeGreaterThan(0.5);
    expect(p.cw / p.ch).toBeLessThan(4);
  });

  it('routes a loop back to an earlier state around the states, with waypoints below them', () => {
    const p = layeredPlace(flat(3, [[0, 1], [1, 2], [2, 0]]));
    const wps = p.waypoints!['transition3'];
    expect(wps).toHaveLength(4);
    expect(wps[1].y).toBeGreaterThan(Math.max(...p.positions.map((q) => q.y + 60)));
    expect(p.waypoints!['transition1']).toBeUndefined();
  });

  it('wraps a long chain into rows so that the container keeps a readable shape', () => {
    const edges: [number, number][] = Array.from({ length: 39 }, (_, i) => [i, i + 1]);
    const p = layeredPlace(flat(40, edges));
    expect(p.cw / p.ch).toBeLessThan(6);
    expect(p.ch).toBeGreaterThan(2 * 60);
  });

  it('places every one of 20,000 states (400 containers of 50 chained children) inside its container', () => {
    // the time it takes is measured by gui/bench/canvas-bench.mjs (autoLayoutMs), not asserted here
    const children: LayoutTree[] = Array.from({ length: 400 }, (_, k) => {
      const t = flat(50, Array.from({ length: 49 }, (_, i) => [i, i + 1] as [number, number]));
      return { ...t, path: `R/K${k}`, children: t.children.map((c) => ({ ...c, path: `R/K${k}/${c.path}` })) };
    });
    let placed = 0;
    for (const c of children) {
      const p = layeredPlace(c);
      p.positions.forEach((q, i) => {
        expect(q.x >= 0 && q.y >= 0 && q.x + c.children[i].w <= p.cw + 1e-6 && q.y + c.children[i].h <= p.ch + 1e-6).toBe(true);
        placed++;
      });
    }
    expect(placed).toBe(20000);
  });
});
