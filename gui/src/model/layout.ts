// Display geometry of a machine: RAFCON's coordinates, defaults for missing layout, clamping, ports on borders, connections.
import { decodePt, portMetaKey, readElementPos, readStateMeta, readWaypoints, type MetaPatch, type PortKind, type Pt } from './meta';
import { isContainer, type DataPort, type State } from './types';

export type Side = 'top' | 'right' | 'bottom' | 'left';

export interface LPort {
  key: string;
  kind: PortKind;
  id: number | null;
  name: string;
  dataType: string | null;
  node: LNode;
  /** snapped centre in the state's own coordinates */
  rel: Pt;
  /** absolute (canvas) centre */
  x: number;
  y: number;
  side: Side;
  /** number of connections starting / ending here (for filled port symbols) */
  outs: number;
  ins: number;
}

export interface LConn {
  key: string;
  kind: 'transition' | 'data_flow';
  id: number;
  owner: LNode;
  from: LPort;
  to: LPort;
  /** [centre(A), P_A, waypoints…, P_B, centre(B)] in canvas coordinates */
  points: Pt[];
  /** number of stored waypoints (points.length - 4) */
  nWaypoints: number;
  label: string | null;
  labelPos: Pt;
  /** line width L = bw(owner) / 8 */
  lw: number;
}

export interface LNode {
  path: string;
  id: string;
  state: State;
  parent: LNode | null;
  children: LNode[];
  depth: number;
  /** top-left relative to the parent's outer top-left (displayed, i.e. clamped) */
  rel: Pt;
  x: number;
  y: number;
  w: number;
  h: number;
  bw: number;
  nameRel: Pt;
  nameSize: Pt;
  ports: LPort[];
  portByKey: Map<string, LPort>;
  conns: LConn[];
  container: boolean;
  /** part of a library's content shown inside a library state (read-only: RAFCON edits libraries separately) */
  inLibrary?: boolean;
  /** a library state whose content is drawn inside it */
  showsContent?: boolean;
  /** the layout came from meta_data.json (false: default or automatic) */
  stored: boolean;
  /** cached fitted name text (renderer) */
  nameFit?: { fs: number; lines: string[]; w: number; h: number; text: string };
}

export interface Layout {
  root: LNode;
  byPath: Map<string, LNode>;
  nodes: LNode[];
  conns: LConn[];
}

export interface LayoutOptions {
  /** transient overrides (drag previews); always win */
  preview?: Map<string, MetaPatch>;
  /** automatic layout (quick grid / ELK) */
  auto?: Map<string, MetaPatch> | null;
  /** when true the automatic layout replaces stored layout (machine judged to have none) */
  autoOverridesStored?: boolean;
  /** the content (library root state) of a library state, when it has been fetched */
  libraryContent?: (library: State) => State | null | undefined;
}

export const borderWidth = (w: number, h: number) => Math.min(w, h) / 25;

export function childPath(parent: string, id: string) {
  return parent ? `${parent}/${id}` : id;
}

export function parentPath(path: string): string | null {
  const i = path.lastIndexOf('/');
  return i < 0 ? null : path.slice(0, i);
}

export function lastId(path: string): string {
  return path.slice(path.lastIndexOf('/') + 1);
}

/** Finds the state at a path (ids joined by '/', starting with the root id). */
export function stateAt(root: State, path: string): State | null {
  const ids = path.split('/');
  if (ids[0] !== root.id) return null;
  let s: State = root;
  for (let i = 1; i < ids.length; i++) {
    if (!isContainer(s)) return null;
    const c: State | undefined = s.kind.states[ids[i]];
    if (!c) return null;
    s = c;
  }
  return s;
}

/** Returns a new root with the state at `path` replaced (structural sharing elsewhere). */
export function replaceStateAt(root: State, path: string, next: State): State {
  const ids = path.split('/');
  if (ids[0] !== root.id) throw new Error(`path ${path} is not in this machine`);
  const rec = (s: State, i: number): State => {
    if (i === ids.length) return next;
    if (!isContainer(s)) throw new Error(`path ${path}: ${s.id} has no children`);
    const cid = ids[i];
    const c = s.kind.states[cid];
    if (!c) throw new Error(`path ${path}: no child ${cid}`);
    // keep child order: rebuild the map in the same key order
    const states: Record<string, State> = {};
    for (const [k, v] of Object.entries(s.kind.states)) states[k] = k === cid ? rec(v, i + 1) : v;
    return { ...s, kind: { ...s.kind, states } };
  };
  return rec(root, 1);
}

/** RAFCON's grid default for the n-th child of a parent (rafcon-gui-layout.md 3.2): top-left and side. */
export function defaultChildRect(n: number, wp: number, hp: number): { x: number; y: number; s: number } {
  const m = Math.min(wp, hp) / 25;
  const s = 0.2 * Math.min(wp, hp);
  const g = 1.2 * s;
  const cols = Math.max(1, Math.floor((wp - 2 * m) / g));
  let row = Math.floor(n / cols);
  const col = n % cols;
  const rows = Math.max(1, Math.floor((hp - 2 * m - 0.5 * g) / (1.5 * g)));
  let layer = Math.floor(row / rows);
  row = row % rows;
  const step = 0.5 * m;
  let ox = Math.floor((wp - 2 * m - s - (m + (cols - 1) * g + g - s)) / step);
  let oy = Math.floor((hp - 2 * m - s - g * (1.5 * (rows - 1) + 1)) / step);
  if (!(ox > 0)) ox = 0;
  if (!(oy > 0)) oy = 0;
  const layers = Math.min(ox, oy) + 1;
  layer = layer % layers;
  return { x: m + col * g + g - s + layer * step, y: g * (1.5 * row + 1) + layer * step, s };
}

/** pos(k, len, pw) of rafcon-gui-layout.md 3.5 */
function portPos(k: number, len: number, bw: number, pw = 2 * bw) {
  return Math.min(0.5 * bw + k * pw, Math.max(len / 2, len - 0.5 * bw - pw));
}

/** Side of a point on the port track by the two diagonals (rafcon-gui-layout.md 2.5). */
export function portSide(p: Pt, w: number, h: number): Side {
  const bw = borderWidth(w, h);
  const a = { x: bw / 2, y: bw / 2 };
  const b = { x: w - bw / 2, y: h - bw / 2 };
  const c = { x: bw / 2, y: h - bw / 2 };
  const d = { x: w - bw / 2, y: bw / 2 };
  const left = (u: Pt, v: Pt) => (v.x - u.x) * (p.y - u.y) - (v.y - u.y) * (p.x - u.x) < 0;
  if (left(a, b)) return left(c, d) ? 'top' : 'right';
  return left(c, d) ? 'left' : 'bottom';
}

/** Snaps a port centre onto the track (inset bw/2) of a w×h state; keeps the side given by portSide. */
export function snapPort(p: Pt, w: number, h: number, side: Side = portSide(p, w, h)): Pt {
  const bw = borderWidth(w, h);
  const cl = (v: number, lo: number, hi: number) => (hi < lo ? (lo + hi) / 2 : Math.min(hi, Math.max(lo, v)));
  switch (side) {
    case 'left':
      return { x: bw / 2, y: cl(p.y, bw / 2, h - bw / 2) };
    case 'right':
      return { x: w - bw / 2, y: cl(p.y, bw / 2, h - bw / 2) };
    case 'top':
      return { x: cl(p.x, bw / 2, w - bw / 2), y: bw / 2 };
    case 'bottom':
      return { x: cl(p.x, bw / 2, w - bw / 2), y: h - bw / 2 };
  }
}

/** Outward normal of a side. */
export function normal(side: Side): Pt {
  switch (side) {
    case 'left':
      return { x: -1, y: 0 };
    case 'right':
      return { x: 1, y: 0 };
    case 'top':
      return { x: 0, y: -1 };
    case 'bottom':
      return { x: 0, y: 1 };
  }
}

function sortedPorts(m: Record<string, DataPort>): DataPort[] {
  return Object.values(m);
}

/** Default (unsnapped, outer edge) port positions of rafcon-gui-layout.md 3.5, keyed by meta key. */
export function defaultPortPositions(s: State, w: number, h: number): Map<string, Pt> {
  const bw = borderWidth(w, h);
  const out = new Map<string, Pt>();
  out.set('income', { x: 0, y: portPos(1, h, bw) });
  const outcomes = Object.values(s.outcomes).sort((a, b) => a.id - b.id);
  let k = 0;
  for (const o of outcomes) {
    if (o.id === -1) out.set('outcome-1', { x: w - portPos(1, w, bw), y: 0 });
    else if (o.id === -2) out.set('outcome-2', { x: w - portPos(2, w, bw), y: 0 });
    else out.set(`outcome${o.id}`, { x: w, y: portPos(++k, h, bw) });
  }
  k = 0;
  for (const p of sortedPorts(s.input_data_ports)) out.set(`input_data_port${p.id}`, { x: 0, y: h - portPos(++k, h, bw) });
  k = 0;
  for (const p of sortedPorts(s.output_data_ports)) out.set(`output_data_port${p.id}`, { x: w, y: h - portPos(++k, h, bw) });
  if (isContainer(s)) {
    k = 0;
    for (const p of sortedPorts(s.kind.scoped_variables))
      out.set(`scoped_variable${p.id}`, { x: portPos(++k, w, bw, 4 * bw), y: h });
  }
  return out;
}

interface Raw {
  relPos: Pt | null;
  size: Pt | null;
  nameRelPos: Pt | null;
  nameSize: Pt | null;
  stored: boolean;
}

function rawLayout(s: State, path: string, opts: LayoutOptions): Raw {
  const st = readStateMeta(s.meta);
  const auto = opts.auto?.get(path);
  const pre = opts.preview?.get(path);
  const autoWins = !!opts.autoOverridesStored;
  const pick = (p: Pt | undefined, stored: Pt | null, a: Pt | undefined): Pt | null =>
    p ?? (autoWins ? a ?? stored : stored ?? a ?? null);
  return {
    relPos: pick(pre?.relPos, st.relPos, auto?.relPos),
    size: pick(pre?.size, st.size, auto?.size),
    nameRelPos: pick(pre?.nameRelPos, st.nameRelPos, auto?.nameRelPos),
    nameSize: pick(pre?.nameSize, st.nameSize, auto?.nameSize),
    stored: !!(st.relPos && st.size),
  };
}

function clampBox(x: number, y: number, w: number, h: number, W: number, H: number, inset: number, minSize: number) {
  const iw = Math.max(minSize, W - 2 * inset);
  const ih = Math.max(minSize, H - 2 * inset);
  w = Math.max(minSize, Math.min(w, iw));
  h = Math.max(minSize, Math.min(h, ih));
  if (x < inset) x = inset;
  else if (x + w > W - inset) x = W - inset - w;
  if (y < inset) y = inset;
  else if (y + h > H - inset) y = H - inset - h;
  return { x, y, w, h };
}

function portName(s: State, kind: PortKind, id: number | null): { name: string; dataType: string | null } {
  const k = String(id);
  switch (kind) {
    case 'income':
      return { name: '', dataType: null };
    case 'outcome':
      return { name: s.outcomes[k]?.name ?? '', dataType: null };
    case 'input':
      return { name: s.input_data_ports[k]?.name ?? '', dataType: s.input_data_ports[k]?.data_type ?? null };
    case 'output':
      return { name: s.output_data_ports[k]?.name ?? '', dataType: s.output_data_ports[k]?.data_type ?? null };
    case 'scoped':
      if (!isContainer(s)) return { name: '', dataType: null };
      return {
        name: s.kind.scoped_variables[k]?.name ?? '',
        dataType: s.kind.scoped_variables[k]?.data_type ?? null,
      };
  }
}

function buildPorts(n: LNode, opts: LayoutOptions) {
  const s = n.state;
  const defs = defaultPortPositions(s, n.w, n.h);
  const auto = opts.auto?.get(n.path)?.ports;
  const pre = opts.preview?.get(n.path)?.ports;
  const autoWins = !!opts.autoOverridesStored;
  const add = (kind: PortKind, id: number | null) => {
    const key = portMetaKey(kind, id);
    const stored = readElementPos(s.meta, key);
    const raw = pre?.[key] ?? (autoWins ? auto?.[key] ?? stored : stored ?? auto?.[key]) ?? defs.get(key)!;
    const side = portSide(raw, n.w, n.h);
    const rel = snapPort(raw, n.w, n.h, side);
    const { name, dataType } = portName(s, kind, id);
    const p: LPort = { key, kind, id, name, dataType, node: n, rel, x: n.x + rel.x, y: n.y + rel.y, side, outs: 0, ins: 0 };
    n.ports.push(p);
    n.portByKey.set(key, p);
  };
  add('income', null);
  for (const o of Object.values(s.outcomes)) add('outcome', o.id);
  for (const p of Object.values(s.input_data_ports)) add('input', p.id);
  for (const p of Object.values(s.output_data_ports)) add('output', p.id);
  if (isContainer(s)) for (const p of Object.values(s.kind.scoped_variables)) add('scoped', p.id);
}

/** Finds a data port (input, output or scoped) of a node by id. */
export function dataPortOf(n: LNode, key: number): LPort | undefined {
  return (
    n.portByKey.get(`input_data_port${key}`) ??
    n.portByKey.get(`output_data_port${key}`) ??
    n.portByKey.get(`scoped_variable${key}`)
  );
}

/** Automatic point P_A/P_B beside a port (rafcon-gui-layout.md 2.6). */
export function connectorPoint(p: LPort, owner: LNode, lw: number): Pt {
  const nrm = normal(p.side);
  const bw = p.node.bw;
  if (p.node === owner) {
    const d = bw + bw / 2;
    return { x: p.x - nrm.x * d, y: p.y - nrm.y * d };
  }
  const head = Math.max(1.5 * bw, lw / 1.3);
  const d = head + bw / 2;
  return { x: p.x + nrm.x * d, y: p.y + nrm.y * d };
}

export function labelAnchor(points: Pt[]): Pt {
  const n = points.length;
  if (n % 2 === 1) return points[(n - 1) / 2];
  const a = points[n / 2 - 1];
  const b = points[n / 2];
  return { x: (a.x + b.x) / 2, y: (a.y + b.y) / 2 };
}

function buildConns(c: LNode, opts: LayoutOptions, all: LConn[]) {
  const s = c.state;
  if (!isContainer(s)) return;
  const byId = new Map<string, LNode>();
  for (const ch of c.children) byId.set(ch.id, ch);
  const lw = c.bw / 8;
  const pre = opts.preview?.get(c.path)?.waypoints;
  const auto = opts.auto?.get(c.path)?.waypoints;
  const ix0 = c.x + c.bw;
  const iy0 = c.y + c.bw;
  const ix1 = c.x + c.w - c.bw;
  const iy1 = c.y + c.h - c.bw;
  const mk = (kind: 'transition' | 'data_flow', id: number, from: LPort | undefined, to: LPort | undefined, label: string | null) => {
    if (!from || !to) return;
    const key = `${kind}${id}`;
    let wps = pre?.[key];
    if (!wps) {
      const stored = readWaypoints(s.meta, key);
      wps = stored.length || !auto?.[key] || !opts.autoOverridesStored ? stored : auto[key];
    }
    const pts: Pt[] = [{ x: from.x, y: from.y }, connectorPoint(from, c, lw)];
    for (const w of wps)
      pts.push({ x: Math.min(ix1, Math.max(ix0, c.x + w.x)), y: Math.min(iy1, Math.max(iy0, c.y + w.y)) });
    pts.push(connectorPoint(to, c, lw), { x: to.x, y: to.y });
    from.outs++;
    to.ins++;
    const conn: LConn = { key, kind, id, owner: c, from, to, points: pts, nWaypoints: wps.length, label, labelPos: labelAnchor(pts), lw };
    c.conns.push(conn);
    all.push(conn);
  };
  for (const t of Object.values(s.kind.transitions)) {
    const from = t.from_state === null ? c.portByKey.get('income') : byId.get(t.from_state)?.portByKey.get(`outcome${t.from_outcome}`);
    const to = t.to_state === s.id && t.to_outcome !== null ? c.portByKey.get(`outcome${t.to_outcome}`) : byId.get(t.to_state ?? '')?.portByKey.get('income');
    mk('transition', t.id, from, to, from && from.kind === 'outcome' ? from.name : null);
  }
  for (const f of Object.values(s.kind.data_flows)) {
    const fn = f.from_state === s.id ? c : byId.get(f.from_state);
    const tn = f.to_state === s.id ? c : byId.get(f.to_state);
    const from = fn && dataPortOf(fn, f.from_key);
    const to = tn && dataPortOf(tn, f.to_key);
    mk('data_flow', f.id, from, to, from ? from.name : null);
  }
}

function builder(opts: LayoutOptions, byPath: Map<string, LNode>, nodes: LNode[], conns: LConn[]) {
  const mkNode = (s: State, path: string, parent: LNode | null, x: number, y: number, w: number, h: number, rel: Pt, raw: Raw): LNode => {
    const bw = borderWidth(w, h);
    let nr = raw.nameRelPos ?? { x: bw, y: bw };
    let ns = raw.nameSize ?? { x: w - 2 * bw, y: 0.4 * h };
    const nb = clampBox(nr.x, nr.y, ns.x, ns.y, w, h, bw, Math.min(w, h) / 8);
    nr = { x: nb.x, y: nb.y };
    ns = { x: nb.w, y: nb.h };
    const n: LNode = {
      path, id: s.id, state: s, parent, children: [], depth: parent ? parent.depth + 1 : 0, rel, x, y, w, h, bw,
      nameRel: nr, nameSize: ns, ports: [], portByKey: new Map(), conns: [], container: isContainer(s), stored: raw.stored,
    };
    byPath.set(path, n);
    nodes.push(n);
    buildPorts(n, opts);
    return n;
  };
  const rec = (n: LNode) => {
    const s = n.state;
    if (s.kind.type === 'library') return showLibraryContent(n, opts, byPath, nodes, conns);
    if (!isContainer(s)) return;
    let i = 0;
    const minSize = Math.min(n.w, n.h) / 50;
    for (const c of Object.values(s.kind.states)) {
      const path = childPath(n.path, c.id);
      const raw = rawLayout(c, path, opts);
      let rp = raw.relPos;
      let sz = raw.size;
      if (!rp || !sz) {
        const d = defaultChildRect(i, n.w, n.h);
        rp = rp ?? { x: d.x, y: d.y };
        sz = sz ?? { x: d.s, y: d.s };
      }
      const b = clampBox(rp.x, rp.y, sz.x, sz.y, n.w, n.h, n.bw, minSize);
      const cn = mkNode(c, path, n, n.x + b.x, n.y + b.y, b.w, b.h, { x: b.x, y: b.y }, raw);
      n.children.push(cn);
      rec(cn);
      i++;
    }
    buildConns(n, opts, conns);
  };
  return { mkNode, rec };
}

/** Library nesting depth of a node (RAFCON shows the content of top-level library states only). */
function libraryDepth(n: LNode | null): number {
  let d = 0;
  for (let p = n; p; p = p.parent) if (p.state.kind.type === 'library') d++;
  return d;
}

/**
 * Draws a library's content inside a library state whose `gui.show_content` is true (rafcon-gui-layout.md 2.7, 4.5):
 * the library root fills the library state's inner area (uniformly scaled), the root itself is not drawn and its
 * connections attach to the library state's ports. Paths continue with the library root's id, as in the protocol.
 */
function showLibraryContent(n: LNode, opts: LayoutOptions, byPath: Map<string, LNode>, nodes: LNode[], conns: LConn[]) {
  if (!readStateMeta(n.state.meta).showContent || libraryDepth(n) > 1) return;
  const content = opts.libraryContent?.(n.state);
  if (!content || !isContainer(content)) return;
  const inner = computeLayout(content, { libraryContent: () => null });
  const r = inner.root;
  const iw = n.w - 2 * n.bw;
  const ih = n.h - 2 * n.bw;
  const f = Math.min(iw / r.w, ih / r.h);
  const ox = n.x + n.bw + (iw - r.w * f) / 2;
  const oy = n.y + n.bw + (ih - r.h * f) / 2;
  const T = (p: Pt): Pt => ({ x: ox + p.x * f, y: oy + p.y * f });
  n.showsContent = true;
  const prefix = `${n.path}/`;
  const moved = new Set<LPort>();
  const movePort = (q: LPort) => {
    if (moved.has(q)) return;
    moved.add(q);
    const t = T(q);
    q.x = t.x;
    q.y = t.y;
  };
  const graft = (c: LNode, parent: LNode) => {
    const t = T(c);
    c.x = t.x;
    c.y = t.y;
    c.w *= f;
    c.h *= f;
    c.bw *= f;
    c.rel = { x: c.x - parent.x, y: c.y - parent.y };
    c.nameRel = { x: c.nameRel.x * f, y: c.nameRel.y * f };
    c.nameSize = { x: c.nameSize.x * f, y: c.nameSize.y * f };
    c.depth = parent.depth + 1;
    c.parent = parent;
    c.path = prefix + c.path;
    c.inLibrary = true;
    for (const q of c.ports) {
      movePort(q);
      q.rel = { x: q.x - c.x, y: q.y - c.y };
    }
    byPath.set(c.path, c);
    nodes.push(c);
    for (const ch of c.children) graft(ch, c);
  };
  for (const c of r.children) {
    graft(c, n);
    n.children.push(c);
  }
  // the root's ports that the library state has no counterpart of (its scoped variables) move with the content, so
  // that connections ending there stay inside the library state's box
  for (const q of r.ports) movePort(q);
  // connections inside the content (owned by the library root or deeper), scaled
  for (const c of inner.conns) {
    c.points = c.points.map(T);
    c.lw *= f;
    c.labelPos = T(c.labelPos);
    // the library root's own ports are the library state's ports
    if (c.from.node === r) c.from = n.portByKey.get(c.from.key) ?? c.from;
    if (c.to.node === r) c.to = n.portByKey.get(c.to.key) ?? c.to;
    if (c.owner === r) {
      c.owner = n;
      const last = c.points.length - 1;
      c.points[0] = { x: c.from.x, y: c.from.y };
      c.points[last] = { x: c.to.x, y: c.to.y };
      if (c.from.node === n) c.points[1] = connectorPoint(c.from, n, c.lw);
      if (c.to.node === n) c.points[last - 1] = connectorPoint(c.to, n, c.lw);
      c.labelPos = labelAnchor(c.points);
      if (c.from.node === n) c.from.outs++;
      if (c.to.node === n) c.to.ins++;
      n.conns.push(c);
    }
    conns.push(c);
  }
}

/**
 * Computes the display layout of a whole machine. Stored values are used where valid; missing ones come from
 * the automatic layout or RAFCON's defaults; children are displayed clamped into their parent's inner area.
 */
export function computeLayout(root: State, opts: LayoutOptions = {}): Layout {
  const byPath = new Map<string, LNode>();
  const nodes: LNode[] = [];
  const conns: LConn[] = [];
  const b = builder(opts, byPath, nodes, conns);
  const rr = rawLayout(root, root.id, opts);
  const rsize = rr.size ?? { x: 100, y: 100 };
  const rootNode = b.mkNode(root, root.id, null, 0, 0, rsize.x, rsize.y, { x: 0, y: 0 }, rr);
  b.rec(rootNode);
  return { root: rootNode, byPath, nodes, conns };
}

/**
 * Applies preview patches (a drag in progress) to an existing layout of the same model by rebuilding only the
 * containers whose children are previewed, so that dragging stays fast in big machines. The given layout is
 * updated in place and must not be used without the preview afterwards (recompute it instead).
 */
export function updateLayout(base: Layout, opts: LayoutOptions): Layout {
  const targets: LNode[] = [];
  for (const p of opts.preview?.keys() ?? []) {
    const n = base.byPath.get(p);
    if (!n) continue;
    const t = n.parent ?? n;
    if (!t.parent) return computeLayout(base.root.state, opts);
    if (!targets.includes(t)) targets.push(t);
  }
  const top = targets.filter((t) => !targets.some((o) => o !== t && t.path.startsWith(o.path + '/')));
  const byPath = base.byPath;
  for (const t of top) {
    const drop = (n: LNode) => {
      byPath.delete(n.path);
      n.children.forEach(drop);
    };
    drop(t);
    const fresh: LNode[] = [];
    const b = builder(opts, byPath, fresh, []);
    const nn = b.mkNode(t.state, t.path, t.parent, t.x, t.y, t.w, t.h, t.rel, { relPos: t.rel, size: { x: t.w, y: t.h }, nameRelPos: t.nameRel, nameSize: t.nameSize, stored: t.stored });
    b.rec(nn);
    // the container's own ports keep the connection counts of its parent's connections
    for (const q of nn.ports) {
      const o = t.portByKey.get(q.key);
      if (o) {
        q.ins += o.ins - countEnds(t, q.key, 'in');
        q.outs += o.outs - countEnds(t, q.key, 'out');
      }
    }
    const siblings = t.parent!.children;
    siblings[siblings.indexOf(t)] = nn;
  }
  const nodes: LNode[] = [];
  const conns: LConn[] = [];
  const walk = (n: LNode) => {
    nodes.push(n);
    for (const c of n.conns) conns.push(c);
    n.children.forEach(walk);
  };
  walk(base.root);
  return { root: base.root, byPath, nodes, conns };
}

/** How many of a container's own connections end ('in') or start ('out') at one of its ports. */
function countEnds(n: LNode, key: string, dir: 'in' | 'out'): number {
  let k = 0;
  for (const c of n.conns) if ((dir === 'in' ? c.to : c.from).node === n && (dir === 'in' ? c.to : c.from).key === key) k++;
  return k;
}

/** Counts states whose stored layout is missing or does not fit into the parent (signals "no real layout"). */
export function layoutQuality(root: State): { total: number; bad: number } {
  let total = 0;
  let bad = 0;
  const rm = readStateMeta(root.meta);
  const rec = (s: State, W: number, H: number) => {
    if (!isContainer(s)) return;
    const bw = borderWidth(W, H);
    for (const c of Object.values(s.kind.states)) {
      total++;
      const m = readStateMeta(c.meta);
      if (!m.relPos || !m.size) {
        bad++;
        rec(c, 0.2 * Math.min(W, H), 0.2 * Math.min(W, H));
        continue;
      }
      // RAFCON files often hold children slightly outside their parent (shown clamped): tolerate 10 %
      const tx = 0.1 * W;
      const ty = 0.1 * H;
      if (m.size.x > W - 2 * bw + tx || m.size.y > H - 2 * bw + ty || m.relPos.x < -tx || m.relPos.y < -ty || m.relPos.x + m.size.x > W + tx || m.relPos.y + m.size.y > H + ty)
        bad++;
      rec(c, m.size.x, m.size.y);
    }
  };
  const rs = rm.size ?? { x: 100, y: 100 };
  if (!rm.size) bad++;
  total++;
  rec(root, rs.x, rs.y);
  return { total, bad };
}

/** A machine gets an automatic layout when most of its states have none (or one that cannot be displayed). */
export function needsAutoLayout(root: State): boolean {
  const q = layoutQuality(root);
  return q.bad / q.total > 0.3;
}

/** Converts a canvas point to a point relative to a node's top-left. */
export function toLocal(n: LNode, p: Pt): Pt {
  return { x: p.x - n.x, y: p.y - n.y };
}

export { decodePt };
