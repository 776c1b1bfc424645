// Hit testing on the canvas: which state, port or connection lies under a canvas point at a given zoom.
import type { LConn, LNode, LPort, Layout } from './layout';
import type { Pt } from './meta';
import { portsVisible, stateVisible } from './view';

export type Hit =
  | { type: 'port'; port: LPort }
  | { type: 'conn'; conn: LConn }
  | { type: 'state'; node: LNode }
  | { type: 'none' };

function contains(n: LNode, p: Pt, tol = 0): boolean {
  return p.x >= n.x - tol && p.x <= n.x + n.w + tol && p.y >= n.y - tol && p.y <= n.y + n.h + tol;
}

/** The chain of drawn states containing p, from the root down to the deepest one. */
export function containmentChain(layout: Layout, p: Pt, zoom: number): LNode[] {
  const chain: LNode[] = [];
  let n: LNode | null = layout.root;
  if (!contains(n, p)) return chain;
  while (n) {
    chain.push(n);
    let next: LNode | null = null;
    // later children are drawn on top
    for (let i = n.children.length - 1; i >= 0; i--) {
      const c: LNode = n.children[i];
      if (stateVisible(c, zoom) && contains(c, p)) {
        next = c;
        break;
      }
    }
    n = next;
  }
  return chain;
}

export function distToSegment(p: Pt, a: Pt, b: Pt): number {
  const dx = b.x - a.x;
  const dy = b.y - a.y;
  const l2 = dx * dx + dy * dy;
  let t = l2 ? ((p.x - a.x) * dx + (p.y - a.y) * dy) / l2 : 0;
  t = Math.max(0, Math.min(1, t));
  const x = a.x + t * dx - p.x;
  const y = a.y + t * dy - p.y;
  return Math.sqrt(x * x + y * y);
}

export function distToPolyline(p: Pt, pts: Pt[]): number {
  let d = Infinity;
  for (let i = 0; i + 1 < pts.length; i++) d = Math.min(d, distToSegment(p, pts[i], pts[i + 1]));
  return d;
}

export interface HitOptions {
  showTransitions?: boolean;
  showDataFlows?: boolean;
  /** extra tolerance in screen pixels */
  tolPx?: number;
}

/** Finds the nearest visible port within reach of p (ports of states on the containment chain and their children). */
export function portAt(layout: Layout, p: Pt, zoom: number, tolPx = 4, filter?: (p: LPort) => boolean): LPort | null {
  let best: LPort | null = null;
  let bestD = Infinity;
  const visit = (n: LNode) => {
    if (!portsVisible(n, zoom)) return;
    const reach = Math.max(n.bw * 0.75, tolPx / zoom);
    for (const q of n.ports) {
      if (filter && !filter(q)) continue;
      const d = Math.hypot(q.x - p.x, q.y - p.y);
      if (d <= reach && d < bestD) {
        best = q;
        bestD = d;
      }
    }
  };
  const rec = (n: LNode) => {
    visit(n);
    for (const c of n.children) if (stateVisible(c, zoom) && contains(c, p, Math.max(c.bw, tolPx / zoom))) rec(c);
  };
  if (contains(layout.root, p, Math.max(layout.root.bw, tolPx / zoom))) rec(layout.root);
  return best;
}

export function hitTest(layout: Layout, p: Pt, zoom: number, opts: HitOptions = {}): Hit {
  const tolPx = opts.tolPx ?? 4;
  const port = portAt(layout, p, zoom, tolPx);
  if (port) return { type: 'port', port };
  const chain = containmentChain(layout, p, zoom);
  if (chain.length === 0) return { type: 'none' };
  const deepest = chain[chain.length - 1];
  for (let i = chain.length - 1; i >= 0; i--) {
    const n = chain[i];
    for (const c of n.conns) {
      if (c.kind === 'transition' && opts.showTransitions === false) continue;
      if (c.kind === 'data_flow' && (opts.showDataFlows === false || n !== deepest)) continue;
      const tol = Math.max(c.lw * 1.5, tolPx / zoom);
      if (distToPolyline(p, c.points) <= tol) return { type: 'conn', conn: c };
    }
  }
  return { type: 'state', node: deepest };
}

/** Deepest drawn container state under p (drop target for new states and libraries). */
export function containerAt(layout: Layout, p: Pt, zoom: number): LNode | null {
  const chain = containmentChain(layout, p, zoom);
  for (let i = chain.length - 1; i >= 0; i--) if (chain[i].container && !chain[i].inLibrary) return chain[i];
  return null;
}

/** Which corner handle of a state is under p (resize). */
export function cornerAt(n: LNode, p: Pt, zoom: number): 'nw' | 'ne' | 'sw' | 'se' | null {
  const r = Math.max(n.bw, 6 / zoom);
  const corners: ['nw' | 'ne' | 'sw' | 'se', number, number][] = [
    ['se', n.x + n.w, n.y + n.h],
    ['nw', n.x, n.y],
    ['ne', n.x + n.w, n.y],
    ['sw', n.x, n.y + n.h],
  ];
  for (const [k, x, y] of corners) if (Math.abs(p.x - x) <= r && Math.abs(p.y - y) <= r) return k;
  return null;
}
