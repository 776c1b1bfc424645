// Automatic layout for machines without one: an instant grid layout and the input/output of the ELK layout (worker).
import { borderWidth, childPath, defaultPortPositions, portSide } from './layout';
import type { MetaPatch, Pt } from './meta';
import { isContainer, type Outcome, type State } from './types';

/** A machine structure reduced to what a layout algorithm needs (serialisable for the worker). */
export interface LayoutTree {
  path: string;
  /** leaf size; containers are sized from their children */
  w: number;
  h: number;
  children: LayoutTree[];
  /** transitions between children, as child indices (from, to) */
  edges: [number, number][];
  /** for each edge: the transition id and the outcome it starts at (waypoints, ports) */
  edgeInfo?: { id: number; outcome: number }[];
  /** outcome ids of this state (port positions for the layout algorithm) */
  outcomes?: number[];
}

export const LEAF_W = 80;
export const LEAF_H = 60;
export const GAP = 24;

function leafSize(s: State): Pt {
  const left = 1 + Object.keys(s.input_data_ports).length;
  const right = Object.keys(s.outcomes).length - 2 + Object.keys(s.output_data_ports).length;
  const h = Math.max(LEAF_H, (Math.max(left, right) + 1) * 12);
  return { x: Math.max(LEAF_W, Math.min(160, 24 + s.name.length * 5)), y: h };
}

/** Children in execution order: breadth-first along transitions from the start state, the rest in child order. */
export function executionOrder(s: State): string[] {
  if (!isContainer(s)) return [];
  const ids = Object.keys(s.kind.states);
  const next = new Map<string, string[]>();
  let start: string | null = null;
  for (const t of Object.values(s.kind.transitions)) {
    if (t.from_state === null) start = t.to_state;
    else if (t.to_state !== s.id) {
      const l = next.get(t.from_state) ?? [];
      l.push(t.to_state);
      next.set(t.from_state, l);
    }
  }
  const seen = new Set<string>();
  const order: string[] = [];
  const queue: string[] = start && s.kind.states[start] ? [start] : [];
  while (queue.length) {
    const id = queue.shift()!;
    if (seen.has(id) || !s.kind.states[id]) continue;
    seen.add(id);
    order.push(id);
    for (const n of next.get(id) ?? []) queue.push(n);
  }
  for (const id of ids) if (!seen.has(id)) order.push(id);
  return order;
}

export function layoutTree(s: State, path: string = s.id): LayoutTree {
  if (!isContainer(s)) {
    const sz = leafSize(s);
    return { path, w: sz.x, h: sz.y, children: [], edges: [], outcomes: Object.values(s.outcomes).map((o) => o.id) };
  }
  const order = executionOrder(s);
  const index = new Map(order.map((id, i) => [id, i]));
  const children = order.map((id) => layoutTree(s.kind.states[id], childPath(path, id)));
  const edges: [number, number][] = [];
  const edgeInfo: { id: number; outcome: number }[] = [];
  for (const t of Object.values(s.kind.transitions)) {
    if (t.from_state === null || t.to_state === s.id || t.from_outcome === null) continue;
    const a = index.get(t.from_state);
    const b = index.get(t.to_state);
    if (a !== undefined && b !== undefined && a !== b) {
      edges.push([a, b]);
      edgeInfo.push({ id: t.id, outcome: t.from_outcome });
    }
  }
  const empty = children.length === 0;
  return { path, w: empty ? LEAF_W * 1.5 : 0, h: empty ? LEAF_H * 1.5 : 0, children, edges, edgeInfo, outcomes: Object.values(s.outcomes).map((o) => o.id) };
}

export interface Frame {
  w: number;
  h: number;
  /** offset at which the children's bounding box starts, and the name box */
  ox: number;
  oy: number;
  nameRel: Pt;
  nameSize: Pt;
}

/**
 * The frame of a container around content of size cw×ch: room for the border band (bw = min(W,H)/25, which
 * depends on the result, hence the fixed-point iteration) and for the name at the top.
 */
export function containerFrame(cw: number, ch: number): Frame {
  const pad = GAP / 2;
  let W = cw + 2 * pad + 8;
  let H = ch + 2 * pad + 28;
  let bw = 0;
  let nameH = 20;
  for (let i = 0; i < 8; i++) {
    bw = borderWidth(W, H);
    nameH = Math.max(20, Math.min(W, H) / 8);
    W = cw + 2 * (bw + pad);
    H = ch + 2 * (bw + pad) + nameH;
  }
  bw = borderWidth(W, H);
  return { w: W, h: H, ox: bw + pad, oy: bw + pad + nameH, nameRel: { x: bw, y: bw }, nameSize: { x: W - 2 * bw, y: nameH } };
}

/** Places laid-out children (positions relative to their bounding box) in a container frame; returns the patches. */
export interface Placement {
  positions: Pt[];
  cw: number;
  ch: number;
  /** transition key → bend points, relative to the children's bounding box */
  waypoints?: Record<string, Pt[]>;
}

export function applyFrames(t: LayoutTree, place: (t: LayoutTree) => Placement, out: Map<string, MetaPatch>): Pt {
  if (!t.children.length && t.w > 0) return { x: t.w, y: t.h };
  for (const c of t.children) {
    const sz = applyFrames(c, place, out);
    c.w = sz.x;
    c.h = sz.y;
  }
  if (!t.children.length) {
    t.w = LEAF_W * 1.5;
    t.h = LEAF_H * 1.5;
    out.set(t.path, { ...(out.get(t.path) ?? {}), size: { x: t.w, y: t.h } });
    return { x: t.w, y: t.h };
  }
  const { positions, cw, ch, waypoints } = place(t);
  const f = containerFrame(cw, ch);
  t.children.forEach((c, i) => {
    const prev = out.get(c.path) ?? {};
    out.set(c.path, { ...prev, relPos: { x: f.ox + positions[i].x, y: f.oy + positions[i].y }, size: { x: c.w, y: c.h } });
  });
  const wps: Record<string, Pt[]> = {};
  for (const [k, pts] of Object.entries(waypoints ?? {})) wps[k] = pts.map((p) => ({ x: f.ox + p.x, y: f.oy + p.y }));
  out.set(t.path, { ...(out.get(t.path) ?? {}), size: { x: f.w, y: f.h }, nameRelPos: f.nameRel, nameSize: f.nameSize, ...(waypoints ? { waypoints: wps } : {}) });
  t.w = f.w;
  t.h = f.h;
  return { x: f.w, y: f.h };
}

/** Instant layout: children in execution order, wrapped into rows of about the square root of the total area. */
export function gridPlace(t: LayoutTree): Placement {
  const area = t.children.reduce((a, c) => a + (c.w + GAP) * (c.h + GAP), 0);
  const target = Math.max(...t.children.map((c) => c.w), Math.sqrt(area) * 1.5);
  const positions: Pt[] = [];
  let x = 0, y = 0, rowH = 0, cw = 0;
  for (const c of t.children) {
    if (x > 0 && x + c.w > target) {
      x = 0;
      y += rowH + GAP;
      rowH = 0;
    }
    positions.push({ x, y });
    x += c.w + GAP;
    rowH = Math.max(rowH, c.h);
    cw = Math.max(cw, x - GAP);
  }
  return { positions, cw, ch: y + rowH };
}

export function quickLayout(root: State): Map<string, MetaPatch> {
  const out = new Map<string, MetaPatch>();
  const t = layoutTree(root);
  applyFrames(t, gridPlace, out);
  const r = out.get(root.id) ?? {};
  out.set(root.id, { ...r, relPos: { x: 0, y: 0 } });
  return out;
}

/** Strips undefined fields so the patch map can travel to and from the worker. */
export function patchesToArray(m: Map<string, MetaPatch>): [string, MetaPatch][] {
  return [...m.entries()].map(([k, v]) => [k, JSON.parse(JSON.stringify(v))]);
}

/** Port positions (outer edge, RAFCON's defaults of 3.5) of a laid-out state, for the layout algorithm. */
export function treePorts(t: LayoutTree): { key: string; x: number; y: number; side: 'WEST' | 'EAST' | 'NORTH' | 'SOUTH' }[] {
  const outcomes: Record<string, Outcome> = {};
  for (const id of t.outcomes ?? [-2, -1, 0]) outcomes[String(id)] = { id, name: String(id) };
  const fake = { outcomes, input_data_ports: {}, output_data_ports: {}, kind: { type: 'execution', script: null } } as unknown as State;
  const d = defaultPortPositions(fake, t.w, t.h);
  const sideName = { left: 'WEST', right: 'EAST', top: 'NORTH', bottom: 'SOUTH' } as const;
  return [...d.entries()].map(([key, p]) => ({ key, x: p.x, y: p.y, side: sideName[portSide(p, t.w, t.h)] }));
}
