// Automatic layout for machines without one: a layered layout per container (bottom-up, containers sized by their
// children), fast enough to be computed before the first drawing, so that the first drawing is the final one.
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
    else if (t.to_state !== null && t.to_state !== s.id) {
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
    if (t.from_state === null || t.to_state === null || t.to_state === s.id || t.from_outcome === null) continue;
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
/** Height of a container's name box in the automatic layout: RAFCON's smallest name box, min(W, H)/8 (2.4). */
export function nameHeight(W: number, H: number): number {
  return Math.max(20, Math.min(W, H) / 8);
}

export function containerFrame(cw: number, ch: number): Frame {
  const pad = GAP / 2;
  let W = cw + 2 * pad + 8;
  let H = ch + 2 * pad + 28;
  let bw = 0;
  let nameH = 20;
  for (let i = 0; i < 8; i++) {
    bw = borderWidth(W, H);
    nameH = nameHeight(W, H);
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

/**
 * How large a child container may be in its parent's units, in leaf sizes: bigger ones are scaled down with their
 * whole content, so that every level is smaller than its parent as in RAFCON (3.2: children are 20 % of the parent)
 * and deeper levels appear as one zooms in. This keeps the number of states big enough to be drawn bounded.
 */
export const CONTAINER_LEAVES = 3;

/** Scales a point. */
const sc = (p: Pt | undefined, g: number): Pt | undefined => (p ? { x: p.x * g, y: p.y * g } : undefined);

/**
 * Lays out a machine bottom-up: each container's children are placed by `place` in the container's own units and
 * the container is sized around them (containerFrame); a child container larger than CONTAINER_LEAVES leaves is
 * scaled down into its parent. The patches are written in canvas units (RAFCON's meta data has no per-level
 * scale). Returns the size of `t`.
 */
export function applyFrames(t: LayoutTree, place: (t: LayoutTree) => Placement, out: Map<string, MetaPatch>): Pt {
  /** factor from a container's own units to its parent's */
  const scale = new Map<string, number>();
  const own = (t: LayoutTree): Pt => {
    if (!t.children.length) {
      if (!(t.w > 0)) {
        t.w = LEAF_W * 1.5;
        t.h = LEAF_H * 1.5;
      }
      return { x: t.w, y: t.h };
    }
    for (const c of t.children) {
      const sz = own(c);
      const f = c.children.length ? Math.min(1, CONTAINER_LEAVES / Math.max(sz.x / LEAF_W, sz.y / LEAF_H)) : 1;
      scale.set(c.path, f);
      c.w = sz.x * f;
      c.h = sz.y * f;
    }
    const { positions, cw, ch, waypoints } = place(t);
    const f = containerFrame(cw, ch);
    t.children.forEach((c, i) => {
      out.set(c.path, { ...(out.get(c.path) ?? {}), relPos: { x: f.ox + positions[i].x, y: f.oy + positions[i].y }, size: { x: c.w, y: c.h } });
    });
    const wps: Record<string, Pt[]> = {};
    for (const [k, pts] of Object.entries(waypoints ?? {})) wps[k] = pts.map((p) => ({ x: f.ox + p.x, y: f.oy + p.y }));
    out.set(t.path, { ...(out.get(t.path) ?? {}), nameRelPos: f.nameRel, nameSize: f.nameSize, ...(waypoints ? { waypoints: wps } : {}) });
    return { x: f.w, y: f.h };
  };
  const size = own(t);
  out.set(t.path, { ...(out.get(t.path) ?? {}), size });
  // own units → canvas units: what a container holds (its name box, waypoints, its children's frames) is scaled by
  // the product of the factors of the container and its ancestors
  const toCanvas = (t: LayoutTree, g: number) => {
    const p = out.get(t.path);
    if (p && g !== 1) {
      if (p.nameRelPos) p.nameRelPos = sc(p.nameRelPos, g);
      if (p.nameSize) p.nameSize = sc(p.nameSize, g);
      if (p.waypoints) for (const k of Object.keys(p.waypoints)) p.waypoints[k] = p.waypoints[k].map((q) => sc(q, g)!);
    }
    for (const c of t.children) {
      const q = out.get(c.path)!;
      if (g !== 1) {
        q.relPos = sc(q.relPos, g);
        q.size = sc(q.size, g);
      }
      toCanvas(c, g * (scale.get(c.path) ?? 1));
    }
  };
  toCanvas(t, 1);
  t.w = size.x;
  t.h = size.y;
  return size;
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

/** Gap between layers (room for the transitions and their labels). */
export const LAYER_GAP = 48;
/** Width / height the layout of one container aims at. */
export const ASPECT = 1.6;

/** Default (outer edge) port position of an outcome of a laid-out child, for routing. */
function outcomeY(c: LayoutTree, outcome: number): number {
  const ports = treePorts(c);
  return ports.find((p) => p.key === `outcome${outcome}`)?.y ?? c.h / 2;
}

function incomeY(c: LayoutTree): number {
  return treePorts(c).find((p) => p.key === 'income')?.y ?? c.h / 2;
}

/**
 * Layered layout of one container's children (Sugiyama-like, linear in the number of children and transitions):
 * layers by the longest path along the transitions (transitions back against the execution order are loops and do
 * not count), the order within a layer by the mean position of the predecessors, layers as columns left to right.
 * Columns taller than the container should be are split; rows of columns wider than it should be wrap. Loops and
 * transitions into a later row get waypoints around the states; the others are straight lines.
 */
export function layeredPlace(t: LayoutTree): Placement {
  const n = t.children.length;
  const layer = new Array<number>(n).fill(0);
  const preds: number[][] = t.children.map(() => []);
  const order = t.edges.map((e, i) => i).sort((a, b) => t.edges[a][0] - t.edges[b][0]);
  for (const i of order) {
    const [a, b] = t.edges[i];
    if (b > a) {
      layer[b] = Math.max(layer[b], layer[a] + 1);
      preds[b].push(a);
    }
  }
  // relax again in index order (an edge from a later-processed source may raise a target's layer)
  for (let i = 0; i < n; i++) for (const a of preds[i]) layer[i] = Math.max(layer[i], layer[a] + 1);
  const nl = n ? Math.max(...layer) + 1 : 0;
  const layers: number[][] = Array.from({ length: nl }, () => []);
  for (let i = 0; i < n; i++) layers[layer[i]].push(i);
  // order inside a layer: mean rank of the predecessors (one sweep from left to right)
  const rank = new Array<number>(n).fill(0);
  for (const l of layers) {
    const key = (i: number) => (preds[i].length ? preds[i].reduce((s, a) => s + rank[a], 0) / preds[i].length : i);
    l.sort((a, b) => key(a) - key(b) || a - b);
    l.forEach((i, k) => (rank[i] = k));
  }
  const area = t.children.reduce((s, c) => s + (c.w + LAYER_GAP) * (c.h + GAP), 0);
  const targetH = Math.max(Math.sqrt(area / ASPECT), ...t.children.map((c) => c.h));
  // columns: a layer taller than targetH is split into several columns
  const columns: number[][] = [];
  for (const l of layers) {
    let col: number[] = [];
    let h = 0;
    for (const i of l) {
      const ch = t.children[i].h;
      if (col.length && h + ch > targetH) {
        columns.push(col);
        col = [];
        h = 0;
      }
      col.push(i);
      h += ch + GAP;
    }
    if (col.length) columns.push(col);
  }
  const colW = columns.map((c) => Math.max(...c.map((i) => t.children[i].w)));
  const colH = columns.map((c) => c.reduce((s, i) => s + t.children[i].h, 0) + GAP * (c.length - 1));
  const totalW = colW.reduce((s, w) => s + w, 0) + LAYER_GAP * Math.max(0, columns.length - 1);
  const targetW = Math.max(Math.sqrt(area * ASPECT), ...colW);
  // rows of columns
  const rows: number[][] = [];
  {
    let row: number[] = [];
    let w = 0;
    const wrapW = columns.length > 4 && totalW > targetW * 2 ? targetW : Infinity;
    columns.forEach((_, k) => {
      if (row.length && w + colW[k] > wrapW) {
        rows.push(row);
        row = [];
        w = 0;
      }
      row.push(k);
      w += colW[k] + LAYER_GAP;
    });
    if (row.length) rows.push(row);
  }
  const positions: Pt[] = new Array(n);
  const where: { row: number; x0: number; x1: number }[] = new Array(n);
  const rowY: number[] = [];
  const rowH: number[] = [];
  let y = 0;
  let cw = 0;
  rows.forEach((row, r) => {
    const h = Math.max(...row.map((k) => colH[k]));
    // room below the row for the loops routed under it
    let x = 0;
    for (const k of row) {
      let yy = y + (h - colH[k]) / 2;
      for (const i of columns[k]) {
        const c = t.children[i];
        positions[i] = { x: x + (colW[k] - c.w) / 2, y: yy };
        where[i] = { row: r, x0: x, x1: x + colW[k] };
        yy += c.h + GAP;
      }
      x += colW[k] + LAYER_GAP;
    }
    cw = Math.max(cw, x - LAYER_GAP);
    rowY.push(y);
    rowH.push(h);
    y += h + 2 * LAYER_GAP;
  });
  let ch = y - 2 * LAYER_GAP;
  // waypoints: loops (against the order) run below their row, transitions into a later row through the row gap
  const waypoints: Record<string, Pt[]> = {};
  const lane = new Map<number, number>();
  t.edges.forEach(([a, b], i) => {
    const info = t.edgeInfo?.[i];
    if (!info) return;
    const A = t.children[a];
    const B = t.children[b];
    const pa = positions[a];
    const pb = positions[b];
    const ya = pa.y + outcomeY(A, info.outcome);
    const yb = pb.y + incomeY(B);
    const xa = where[a].x1 + LAYER_GAP / 3;
    const xb = where[b].x0 - LAYER_GAP / 3;
    const ra = where[a].row;
    const rb = where[b].row;
    if (b > a && ra === rb && where[b].x0 > where[a].x0) return;
    // the gap below row ra carries the route; each route its own lane
    const k = lane.get(ra) ?? 0;
    lane.set(ra, k + 1);
    const gy = rowY[ra] + rowH[ra] + LAYER_GAP * (0.3 + 0.5 * ((k * 0.618) % 1));
    ch = Math.max(ch, gy);
    waypoints[`transition${info.id}`] = [
      { x: xa, y: ya },
      { x: xa, y: gy },
      { x: xb, y: gy },
      { x: xb, y: yb },
    ];
  });
  return { positions, cw, ch, waypoints };
}

/** The automatic layout of a whole machine (meta patches by state path). */
export function quickLayout(root: State): Map<string, MetaPatch> {
  const out = new Map<string, MetaPatch>();
  const t = layoutTree(root);
  applyFrames(t, layeredPlace, out);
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
