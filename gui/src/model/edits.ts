// Builds protocol EDITs (docs/protocol.md section 6) from GUI gestures: new states, moves, resizes, connections, clipboard.
import { borderWidth, childPath, defaultChildRect, portSide, snapPort, type LNode, type LPort } from './layout';
import { patchMeta, type MetaPatch, type Pt } from './meta';
import { DECIDER_ID, isContainer, type ContainerType, type DataFlow, type Edit, type JsonObject, type State, type Transition } from './types';

export const DEFAULT_SCRIPT = `
def execute(self, inputs, outputs, gvm):
    self.logger.debug("Hello from {}".format(self.name))
    return "success"
`.trimStart();

export const STATE_TYPE_LABEL: Record<string, string> = {
  execution: 'Execution',
  hierarchy: 'Hierarchy',
  preemptive_concurrency: 'Preemptive concurrency',
  barrier_concurrency: 'Barrier concurrency',
  decider: 'Decider',
  library: 'Library',
};

const LETTERS = 'ABCDEFGHIJKLMNOPQRSTUVWXYZ';

/** A new state id: 6 random upper-case letters, different from every id in `taken`. */
export function newStateId(taken: Set<string>, rnd: () => number = Math.random): string {
  for (;;) {
    let id = '';
    for (let i = 0; i < 6; i++) id += LETTERS[Math.floor(rnd() * 26)];
    if (!taken.has(id)) return id;
  }
}

function baseState(id: string, name: string, kind: State['kind'], meta: JsonObject): State {
  return {
    id,
    name,
    description: null,
    outcomes: {
      '-2': { id: -2, name: 'preempted' },
      '-1': { id: -1, name: 'aborted' },
      '0': { id: 0, name: 'success' },
    },
    input_data_ports: {},
    output_data_ports: {},
    semantic_data: {},
    meta,
    kind,
  };
}

/** A fresh state of the given type as RAFCON creates it (a barrier state comes with its decider). */
export function newState(type: 'execution' | ContainerType, id: string, name: string, rel: Pt, size: Pt): State {
  const meta = patchMeta({}, { relPos: rel, size });
  if (type === 'execution') return baseState(id, name, { type: 'execution', script: DEFAULT_SCRIPT }, meta);
  const states: Record<string, State> = {};
  if (type === 'barrier_concurrency') {
    const d = defaultChildRect(0, size.x, size.y);
    states[DECIDER_ID] = baseState(DECIDER_ID, 'Decider', { type: 'decider', script: DEFAULT_SCRIPT }, patchMeta({}, { relPos: { x: d.x, y: d.y }, size: { x: d.s, y: d.s } }));
  }
  return baseState(id, name, { type, states, transitions: {}, data_flows: {}, scoped_variables: {} }, meta);
}

/** Where a new child goes: the given canvas point (inside the container) or the next default grid slot. */
export function placeNewChild(container: LNode, at: Pt | null): { rel: Pt; size: Pt } {
  const n = container.children.length;
  const d = defaultChildRect(n, container.w, container.h);
  let size = { x: d.s, y: d.s };
  const want = at ? { x: at.x - container.x - size.x / 2, y: at.y - container.y - size.y / 2 } : { x: d.x, y: d.y };
  // in free space near where it was asked for; smaller when the container is full
  for (let k = 0; k < 3; k++) {
    const rel = freeSpot(container, size, want);
    if (rel) return { rel, size };
    size = { x: size.x / 2, y: size.y / 2 };
  }
  return { rel: clampInto(container, { x: d.s, y: d.s }, want), size: { x: d.s, y: d.s } };
}

/** A position (relative to the container) inside its inner area for a box of `size`, as near `want` as allowed. */
function clampInto(c: LNode, size: Pt, want: Pt): Pt {
  const bw = c.bw;
  return { x: Math.max(bw, Math.min(c.w - bw - size.x, want.x)), y: Math.max(bw, Math.min(c.h - bw - size.y, want.y)) };
}

/**
 * The free place nearest `want` (relative to the container's top-left) for a box of `size` inside the container: it
 * overlaps no child state (with a gap of a tenth of the box around it) and no transition or data flow drawn in the
 * container; null when there is none.
 */
export function freeSpot(c: LNode, size: Pt, want: Pt): Pt | null {
  const gap = Math.min(size.x, size.y) / 10;
  const boxes = c.children.map((ch) => ({ x0: ch.rel.x - gap, y0: ch.rel.y - gap, x1: ch.rel.x + ch.w + gap, y1: ch.rel.y + ch.h + gap }));
  // the connections' segments, relative to the container
  const segs: [Pt, Pt][] = [];
  for (const cn of c.conns)
    for (let i = 1; i < cn.points.length; i++)
      segs.push([{ x: cn.points[i - 1].x - c.x, y: cn.points[i - 1].y - c.y }, { x: cn.points[i].x - c.x, y: cn.points[i].y - c.y }]);
  const free = (p: Pt) => {
    const r = { x0: p.x, y0: p.y, x1: p.x + size.x, y1: p.y + size.y };
    for (const b of boxes) if (r.x0 < b.x1 && r.x1 > b.x0 && r.y0 < b.y1 && r.y1 > b.y0) return false;
    for (const [a, b] of segs) if (segmentHitsRect(a, b, { x0: r.x0 - gap, y0: r.y0 - gap, x1: r.x1 + gap, y1: r.y1 + gap })) return false;
    return true;
  };
  const first = clampInto(c, size, want);
  if (free(first)) return first;
  const bw = c.bw;
  const step = Math.min(size.x, size.y) / 4;
  const cands: Pt[] = [];
  for (let y = bw; y + size.y <= c.h - bw; y += step) for (let x = bw; x + size.x <= c.w - bw; x += step) cands.push({ x, y });
  cands.sort((a, b) => Math.hypot(a.x - first.x, a.y - first.y) - Math.hypot(b.x - first.x, b.y - first.y));
  return cands.find(free) ?? null;
}

/** Whether the segment a–b crosses or lies in the rectangle. */
function segmentHitsRect(a: Pt, b: Pt, r: { x0: number; y0: number; x1: number; y1: number }): boolean {
  // Liang–Barsky clipping of the segment against the rectangle
  let t0 = 0, t1 = 1;
  const dx = b.x - a.x, dy = b.y - a.y;
  const edges: [number, number][] = [[-dx, a.x - r.x0], [dx, r.x1 - a.x], [-dy, a.y - r.y0], [dy, r.y1 - a.y]];
  for (const [p, q] of edges) {
    if (p === 0) {
      if (q < 0) return false;
    } else {
      const t = q / p;
      if (p < 0) t0 = Math.max(t0, t);
      else t1 = Math.min(t1, t);
      if (t0 > t1) return false;
    }
  }
  return true;
}

export function addStateEdit(container: LNode, type: 'execution' | ContainerType, at: Pt | null, name?: string): Edit {
  const taken = new Set<string>([container.id, ...container.children.map((c) => c.id)]);
  const id = newStateId(taken);
  const { rel, size } = placeNewChild(container, at);
  const label = type === 'execution' ? 'Execution' : type === 'hierarchy' ? 'Hierarchy' : type === 'barrier_concurrency' ? 'Barrier' : 'Preemptive';
  const st = newState(type, id, name ?? `${label} ${id}`, rel, size);
  return { op: 'add_state', parent: container.path, state: st, index: container.children.length };
}

/** The layout patch that fixes a state's displayed position and size (so defaults become stored values). */
function frame(n: LNode): MetaPatch {
  return { relPos: n.rel, size: { x: n.w, y: n.h } };
}

/** Move: writes the new rel_pos (clamped into the parent's inner area) and the current size. */
export function moveEdit(n: LNode, rel: Pt): Edit {
  const p = n.parent!;
  const x = Math.max(p.bw, Math.min(p.w - p.bw - n.w, rel.x));
  const y = Math.max(p.bw, Math.min(p.h - p.bw - n.h, rel.y));
  return { op: 'set_meta', path: n.path, meta: patchMeta(n.state.meta, { ...frame(n), relPos: { x, y } }) };
}

/** The clamped frame of a state being moved to rel (preview while dragging). */
export function clampedMove(n: LNode, rel: Pt): Pt {
  const p = n.parent;
  if (!p) return { x: 0, y: 0 };
  return {
    x: Math.max(p.bw, Math.min(p.w - p.bw - n.w, rel.x)),
    y: Math.max(p.bw, Math.min(p.h - p.bw - n.h, rel.y)),
  };
}

/** New frame after dragging a corner by (dx, dy) canvas units, kept inside the parent, minimum size respected. */
export function resizedFrame(n: LNode, corner: 'nw' | 'ne' | 'sw' | 'se', dx: number, dy: number): { rel: Pt; size: Pt } {
  const p = n.parent;
  const min = p ? Math.min(p.w, p.h) / 50 : 1;
  let x0 = n.rel.x;
  let y0 = n.rel.y;
  let x1 = n.rel.x + n.w;
  let y1 = n.rel.y + n.h;
  if (corner === 'nw' || corner === 'sw') x0 = Math.min(x1 - min, x0 + dx);
  else x1 = Math.max(x0 + min, x1 + dx);
  if (corner === 'nw' || corner === 'ne') y0 = Math.min(y1 - min, y0 + dy);
  else y1 = Math.max(y0 + min, y1 + dy);
  if (p) {
    x0 = Math.max(p.bw, x0);
    y0 = Math.max(p.bw, y0);
    x1 = Math.min(p.w - p.bw, x1);
    y1 = Math.min(p.h - p.bw, y1);
  }
  if (!p) {
    x0 = 0;
    y0 = 0;
  }
  return { rel: { x: x0, y: y0 }, size: { x: x1 - x0, y: y1 - y0 } };
}

/**
 * Resize: writes position, size, the re-snapped ports (side kept, along-coordinate kept) and the name box.
 * Children keep their offsets from the top-left corner (moved with it when the top/left corner is dragged).
 */
export function resizePatch(n: LNode, rel: Pt, size: Pt): MetaPatch {
  const ports: Record<string, Pt> = {};
  for (const q of n.ports) ports[q.key] = snapPort(q.rel, size.x, size.y, q.side);
  const bw = borderWidth(size.x, size.y);
  return {
    relPos: rel,
    size,
    ports,
    nameRelPos: { x: bw, y: bw },
    nameSize: { x: size.x - 2 * bw, y: Math.min(n.nameSize.y * (size.y / n.h), 0.4 * size.y) },
  };
}

export function resizeEdit(n: LNode, rel: Pt, size: Pt): Edit {
  const dx = rel.x - n.rel.x;
  const dy = rel.y - n.rel.y;
  const edits: Edit[] = [{ op: 'set_meta', path: n.path, meta: patchMeta(n.state.meta, resizePatch(n, rel, size)) }];
  // children stay where they are on the canvas when the top/left corner moves
  if (dx || dy)
    for (const c of n.children)
      edits.push({ op: 'set_meta', path: c.path, meta: patchMeta(c.state.meta, { relPos: { x: c.rel.x - dx, y: c.rel.y - dy }, size: { x: c.w, y: c.h } }) });
  return edits.length === 1 ? edits[0] : { op: 'batch', edits: edits };
}

/** Moving a port along the border: the point is snapped onto the port track; the side follows the point. */
export function portMovePosition(n: LNode, local: Pt): Pt {
  return snapPort(local, n.w, n.h, portSide(local, n.w, n.h));
}

export function portMoveEdit(port: LPort, local: Pt): Edit {
  const n = port.node;
  const pos = portMovePosition(n, local);
  return { op: 'set_meta', path: n.path, meta: patchMeta(n.state.meta, { ports: { [port.key]: pos } }) };
}

export function waypointsEdit(owner: LNode, key: string, wps: Pt[]): Edit {
  return { op: 'set_meta', path: owner.path, meta: patchMeta(owner.state.meta, { waypoints: { [key]: wps } }) };
}

export type ConnectResult = { edit: Edit } | { error: string };

/**
 * A transition or data flow from port `a` (where the drag started) to port `b`, with the owner container
 * chosen as RAFCON does (rafcon-gui-layout.md 2.6): from an income, input port or scoped variable the owner is
 * that port's state; from an outcome or output port it is that state's parent. The server validates the rest.
 */
export function connectEdit(a: LPort, b: LPort): ConnectResult {
  const logical = (p: LPort) => p.kind === 'income' || p.kind === 'outcome';
  if (logical(a) !== logical(b)) return { error: 'a transition connects outcomes and incomes; a data flow connects data ports' };
  if (a === b) return { error: 'source and target are the same port' };
  const na = a.node;
  const owner = a.kind === 'income' || a.kind === 'input' || a.kind === 'scoped' ? na : na.parent;
  if (!owner) return { error: "the root state's outcomes and output ports cannot start a connection" };
  const nb = b.node;
  if (nb !== owner && nb.parent !== owner) return { error: `the target must be ${owner.state.name} or one of its children` };
  if (logical(a)) {
    let from_state: string | null = null;
    let from_outcome: number | null = null;
    if (a.kind === 'outcome') {
      if (na === owner) return { error: "a container's own outcome cannot start a transition inside it" };
      from_state = na.id;
      from_outcome = a.id;
    } else if (na !== owner) return { error: 'a transition cannot start at the income of a child' };
    let to_state: string;
    let to_outcome: number | null = null;
    if (b.kind === 'income') {
      if (nb === owner) return { error: 'a transition cannot end at the income of its own container' };
      to_state = nb.id;
    } else {
      if (nb !== owner) return { error: "a transition ends at a child's income or at an outcome of the container" };
      to_state = owner.id;
      to_outcome = b.id;
    }
    return { edit: { op: 'add_transition', container: owner.path, from_state, from_outcome, to_state, to_outcome } };
  }
  return {
    edit: {
      op: 'add_data_flow',
      container: owner.path,
      from_state: na === owner ? owner.id : na.id,
      // data ports have ids (only incomes and outcomes of the layout have none)
      from_key: a.id!,
      to_state: nb === owner ? owner.id : nb.id,
      to_key: b.id!,
    },
  };
}

export interface Clip {
  /** copied states with their subtrees */
  states: State[];
  transitions: Transition[];
  data_flows: DataFlow[];
}

/** Copy: the selected sibling states and the connections of their parent whose both ends are among them. */
export function copySelection(parent: State | null, states: State[]): Clip {
  const ids = new Set(states.map((s) => s.id));
  const transitions: Transition[] = [];
  const data_flows: DataFlow[] = [];
  if (parent && isContainer(parent)) {
    for (const t of Object.values(parent.kind.transitions))
      if (t.from_state && t.to_state && ids.has(t.from_state) && ids.has(t.to_state)) transitions.push(t);
    for (const f of Object.values(parent.kind.data_flows)) if (ids.has(f.from_state) && ids.has(f.to_state)) data_flows.push(f);
  }
  return { states: JSON.parse(JSON.stringify(states)), transitions, data_flows };
}

/** Paste into a container: fresh ids for clashing states, positions shifted when pasting beside the originals. */
export function pasteEdits(target: LNode, clip: Clip, at: Pt | null = null): Edit {
  if (!isContainer(target.state)) throw new Error('paste needs a container state');
  const taken = new Set<string>([target.id, ...target.children.map((c) => c.id)]);
  const idMap = new Map<string, string>();
  const edits: Edit[] = [];
  // bounding box of the pasted states, to place them at the pointer or keep them inside the target
  let x0 = Infinity, y0 = Infinity;
  for (const s of clip.states) {
    const g = (s.meta as any)?.gui?.editor_gaphas;
    const rp = g?.rel_pos?.items;
    if (Array.isArray(rp)) {
      x0 = Math.min(x0, rp[0]);
      y0 = Math.min(y0, rp[1]);
    }
  }
  let x1 = -Infinity, y1 = -Infinity;
  for (const s of clip.states) {
    const g = (s.meta as any)?.gui?.editor_gaphas;
    const rp = g?.rel_pos?.items, sz = g?.size?.items;
    if (Array.isArray(rp) && Array.isArray(sz)) {
      x1 = Math.max(x1, rp[0] + sz[0]);
      y1 = Math.max(y1, rp[1] + sz[1]);
    }
  }
  let shift: Pt = { x: 0, y: 0 };
  if (isFinite(x0)) {
    // the pasted states keep their arrangement, moved as one box to the free place nearest the pointer (or the
    // place they were copied from)
    const want = at ? { x: at.x - target.x, y: at.y - target.y } : { x: x0, y: y0 };
    const box = { x: isFinite(x1) ? x1 - x0 : 0, y: isFinite(y1) ? y1 - y0 : 0 };
    const spot = box.x > 0 && box.y > 0 ? freeSpot(target, box, want) : null;
    const to = spot ?? (at ? want : { x: 2 * target.bw, y: 2 * target.bw });
    shift = { x: to.x - x0, y: to.y - y0 };
  }
  let idx = target.children.length;
  for (const s of clip.states) {
    const id = taken.has(s.id) ? newStateId(taken) : s.id;
    taken.add(id);
    idMap.set(s.id, id);
    const copy: State = JSON.parse(JSON.stringify(s));
    copy.id = id;
    const g = (copy.meta as any)?.gui?.editor_gaphas;
    const rp = g?.rel_pos?.items;
    if (Array.isArray(rp) && g.size?.items) {
      const w = g.size.items[0], h = g.size.items[1];
      const x = Math.max(target.bw, Math.min(target.w - target.bw - w, rp[0] + shift.x));
      const y = Math.max(target.bw, Math.min(target.h - target.bw - h, rp[1] + shift.y));
      copy.meta = patchMeta(copy.meta, { relPos: { x, y } });
    }
    if (isContainer(copy)) renameInner(copy, s.id, id);
    edits.push({ op: 'add_state', parent: target.path, state: copy, index: idx++ });
  }
  for (const t of clip.transitions)
    edits.push({ op: 'add_transition', container: target.path, from_state: idMap.get(t.from_state!)!, from_outcome: t.from_outcome, to_state: idMap.get(t.to_state!)!, to_outcome: t.to_outcome });
  for (const f of clip.data_flows)
    edits.push({ op: 'add_data_flow', container: target.path, from_state: idMap.get(f.from_state)!, from_key: f.from_key, to_state: idMap.get(f.to_state)!, to_key: f.to_key });
  return edits.length === 1 ? edits[0] : { op: 'batch', edits: edits };
}

/** A container's own transitions/data flows name it by id; keep them consistent when its id changes. */
function renameInner(s: State, oldId: string, newId: string) {
  if (!isContainer(s) || oldId === newId) return;
  for (const t of Object.values(s.kind.transitions)) if (t.to_state === oldId) t.to_state = newId;
  for (const f of Object.values(s.kind.data_flows)) {
    if (f.from_state === oldId) f.from_state = newId;
    if (f.to_state === oldId) f.to_state = newId;
  }
}

export function removeEdits(sel: { states: LNode[]; conns: { owner: LNode; kind: string; id: number }[] }): Edit | null {
  const edits: Edit[] = [];
  for (const c of sel.conns)
    edits.push(c.kind === 'transition' ? { op: 'remove_transition', container: c.owner.path, id: c.id } : { op: 'remove_data_flow', container: c.owner.path, id: c.id });
  for (const n of sel.states) if (n.parent) edits.push({ op: 'remove_state', path: n.path });
  if (!edits.length) return null;
  return edits.length === 1 ? edits[0] : { op: 'batch', edits: edits };
}

/** Smallest non-negative id not used by the given ports (RAFCON's rule for new port ids). */
export function freeId(used: number[]): number {
  const s = new Set(used);
  let i = 0;
  while (s.has(i)) i++;
  return i;
}

export function uniqueName(base: string, used: string[]): string {
  if (!used.includes(base)) return base;
  for (let i = 1; ; i++) if (!used.includes(`${base}_${i}`)) return `${base}_${i}`;
}

export { childPath };

/**
 * Group sibling states into a new hierarchy state, with RAFCON's layout (rafcon-gui-layout.md 3.8): the new
 * state's frame is the bounding box of the grouped states grown by bw(parent) left, right and bottom and by
 * 2.5·bw(parent) at the top, clamped to the parent; the children keep their size and canvas position.
 */
export function groupEdit(parent: LNode, nodes: LNode[], newId?: string): Edit {
  const taken = new Set<string>([parent.id, ...parent.children.map((c) => c.id)]);
  const id = newId ?? newStateId(taken);
  const m = parent.bw;
  let x0 = Math.min(...nodes.map((n) => n.rel.x)) - m;
  let y0 = Math.min(...nodes.map((n) => n.rel.y)) - 2.5 * m;
  let x1 = Math.max(...nodes.map((n) => n.rel.x + n.w)) + m;
  let y1 = Math.max(...nodes.map((n) => n.rel.y + n.h)) + m;
  x0 = Math.max(parent.bw, x0);
  y0 = Math.max(parent.bw, y0);
  x1 = Math.min(parent.w - parent.bw, x1);
  y1 = Math.min(parent.h - parent.bw, y1);
  const edits: Edit[] = [
    { op: 'group', container: parent.path, states: nodes.map((n) => n.id), scoped_variables: [], new_state_id: id, name: 'Group' },
    { op: 'set_meta', path: `${parent.path}/${id}`, meta: patchMeta({}, { relPos: { x: x0, y: y0 }, size: { x: x1 - x0, y: y1 - y0 } }) },
  ];
  const gw = x1 - x0;
  const gh = y1 - y0;
  const gbw = borderWidth(gw, gh);
  for (const n of nodes) {
    // pushed inside when the frame was clamped at the parent's border
    const x = Math.max(gbw, Math.min(gw - gbw - n.w, n.rel.x - x0));
    const y = Math.max(gbw, Math.min(gh - gbw - n.h, n.rel.y - y0));
    edits.push({ op: 'set_meta', path: `${parent.path}/${id}/${n.id}`, meta: patchMeta(n.state.meta, { relPos: { x, y }, size: { x: n.w, y: n.h } }) });
  }
  return { op: 'batch', edits: edits };
}

/** Ungroup: the children move into the parent, keeping their size; their rel_pos is shifted by the state's rel_pos. */
export function ungroupEdit(n: LNode): Edit {
  const p = n.parent!;
  const edits: Edit[] = [{ op: 'ungroup', path: n.path }];
  for (const c of n.children)
    edits.push({ op: 'set_meta', path: `${p.path}/${c.id}`, meta: patchMeta(c.state.meta, { relPos: { x: c.rel.x + n.rel.x, y: c.rel.y + n.rel.y }, size: { x: c.w, y: c.h } }) });
  return edits.length === 1 ? edits[0] : { op: 'batch', edits: edits };
}

/**
 * Snaps a state being moved to its siblings and to its parent's inner edges, as RAFCON's guides do: left, right
 * and centre lines (x) and top, bottom and centre lines (y) within `tol` canvas units.
 */
export function snapMove(n: LNode, rel: Pt, tol: number): Pt {
  const p = n.parent;
  if (!p) return rel;
  const xs: number[] = [p.bw, p.w - p.bw - n.w, p.w / 2 - n.w / 2];
  const ys: number[] = [p.bw, p.h - p.bw - n.h, p.h / 2 - n.h / 2];
  for (const s of p.children) {
    if (s === n) continue;
    xs.push(s.rel.x, s.rel.x + s.w - n.w, s.rel.x + s.w / 2 - n.w / 2, s.rel.x + s.w, s.rel.x - n.w);
    ys.push(s.rel.y, s.rel.y + s.h - n.h, s.rel.y + s.h / 2 - n.h / 2, s.rel.y + s.h, s.rel.y - n.h);
  }
  const pick = (v: number, cands: number[]) => {
    let best = v;
    let d = tol;
    for (const c of cands)
      if (Math.abs(c - v) <= d) {
        d = Math.abs(c - v);
        best = c;
      }
    return best;
  };
  return clampedMove(n, { x: pick(rel.x, xs), y: pick(rel.y, ys) });
}
