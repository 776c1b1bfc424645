// Specification of the automatic layout for machines without one: execution order, nesting, no overlaps.
import { describe, expect, it } from 'vitest';
import { containerFrame, executionOrder, layoutTree, quickLayout } from '../src/model/autolayout';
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

  it('makes the tree structure available to the worker without state data', () => {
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
