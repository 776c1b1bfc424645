// Reading and writing RAFCON's meta_data.json layout (gui.editor_gaphas …) while preserving every unknown key.
import type { Json, JsonObject } from './types';

export interface Pt {
  x: number;
  y: number;
}

export const TUPLE = '__builtin__.tuple';

/** A 2-tuple object as RAFCON writes it: `{"__jsonqualname__": "__builtin__.tuple", "items": [x, y]}`. */
export function tuple(x: number, y: number): JsonObject {
  return { __jsonqualname__: TUPLE, items: [x, y] };
}

/**
 * Decodes a geometric value. RAFCON accepts only a tuple object of exactly two numbers; a plain list,
 * `{}` or anything else counts as missing (rafcon-gui-layout.md 1.2, 1.7).
 */
export function decodePt(v: Json | undefined): Pt | null {
  if (!v || typeof v !== 'object' || Array.isArray(v)) return null;
  if (v.__jsonqualname__ !== TUPLE) return null;
  const items = v.items;
  if (!Array.isArray(items) || items.length !== 2) return null;
  const [x, y] = items;
  if (typeof x !== 'number' || typeof y !== 'number' || !isFinite(x) || !isFinite(y)) return null;
  return { x, y };
}

function obj(v: Json | undefined): JsonObject | null {
  return v && typeof v === 'object' && !Array.isArray(v) ? (v as JsonObject) : null;
}

/** `meta[key].gui.editor_gaphas` or `meta.gui.editor_gaphas` (key null), or null. */
export function gaphas(value: Json | undefined, key: string | null = null): JsonObject | null {
  const meta = obj(value);
  if (!meta) return null;
  const base = key === null ? meta : obj(meta[key]);
  return obj(obj(obj(base)?.gui)?.editor_gaphas);
}

export interface StateLayoutMeta {
  relPos: Pt | null;
  size: Pt | null;
  nameRelPos: Pt | null;
  nameSize: Pt | null;
  background: [number, number, number] | null;
  showContent: boolean;
}

export function readStateMeta(value: Json | undefined): StateLayoutMeta {
  const meta = obj(value);
  const g = gaphas(meta);
  const name = obj(g?.name);
  let background: [number, number, number] | null = null;
  const bg = obj(g?.background_color);
  if (bg && bg.__jsonqualname__ === TUPLE && Array.isArray(bg.items) && bg.items.length >= 3) {
    const [r, gg, b] = bg.items;
    if (typeof r === 'number' && typeof gg === 'number' && typeof b === 'number') background = [r, gg, b];
  }
  const sc = obj(meta?.gui)?.show_content;
  return {
    relPos: decodePt(g?.rel_pos),
    size: decodePt(g?.size),
    nameRelPos: decodePt(name?.rel_pos),
    nameSize: decodePt(name?.size),
    background,
    showContent: sc === true,
  };
}

/** Port centre `rel_pos` of an element entry (`income`, `outcome0`, `input_data_port3`, …). */
export function readElementPos(meta: Json | undefined, key: string): Pt | null {
  return decodePt(gaphas(meta, key)?.rel_pos);
}

/** Waypoints of `transition<ID>` / `data_flow<ID>`; `{}` or anything invalid means none. */
export function readWaypoints(meta: Json | undefined, key: string): Pt[] {
  const w = gaphas(meta, key)?.waypoints;
  if (!Array.isArray(w)) return [];
  const out: Pt[] = [];
  for (const p of w) {
    const d = decodePt(p);
    if (d) out.push(d);
  }
  return out;
}

export function cloneJson<T>(v: T): T {
  return v === undefined ? v : (JSON.parse(JSON.stringify(v)) as T);
}

/** Returns `o[k]` as an object, creating (or replacing a non-object by) `{}`. */
function child(o: JsonObject, k: string): JsonObject {
  const c = o[k];
  if (c && typeof c === 'object' && !Array.isArray(c)) return c as JsonObject;
  const n: JsonObject = {};
  o[k] = n;
  return n;
}

/** The gui.editor_gaphas object of a (cloned) meta dictionary, created on demand. */
export function gaphasMut(meta: JsonObject, key: string | null = null): JsonObject {
  const base = key === null ? meta : child(meta, key);
  return child(child(base, 'gui'), 'editor_gaphas');
}

/** A change to apply to a state's meta data; all values in the state's own coordinates. */
export interface MetaPatch {
  relPos?: Pt;
  size?: Pt;
  nameRelPos?: Pt;
  nameSize?: Pt;
  /** element key → port centre */
  ports?: Record<string, Pt>;
  /** connection key (transition7, data_flow3) → waypoints */
  waypoints?: Record<string, Pt[]>;
}

/** Applies a patch to a copy of `meta`, keeping everything it does not touch (rafcon-gui-layout.md 5.5). */
export function patchMeta(meta: Json | undefined, patch: MetaPatch): JsonObject {
  const m: JsonObject = cloneJson(obj(meta) ?? {}) ?? {};
  const g = gaphasMut(m);
  if (patch.relPos) g.rel_pos = tuple(patch.relPos.x, patch.relPos.y);
  if (patch.size) g.size = tuple(patch.size.x, patch.size.y);
  if (patch.nameRelPos || patch.nameSize) {
    const n = child(g, 'name');
    if (patch.nameRelPos) n.rel_pos = tuple(patch.nameRelPos.x, patch.nameRelPos.y);
    if (patch.nameSize) n.size = tuple(patch.nameSize.x, patch.nameSize.y);
  }
  for (const [k, p] of Object.entries(patch.ports ?? {})) gaphasMut(m, k).rel_pos = tuple(p.x, p.y);
  for (const [k, w] of Object.entries(patch.waypoints ?? {})) gaphasMut(m, k).waypoints = w.map((p) => tuple(p.x, p.y));
  return m;
}

/** Meta element key of a port as RAFCON names it in meta_data.json. */
export function portMetaKey(kind: PortKind, id: number | null): string {
  switch (kind) {
    case 'income':
      return 'income';
    case 'outcome':
      return `outcome${id}`;
    case 'input':
      return `input_data_port${id}`;
    case 'output':
      return `output_data_port${id}`;
    case 'scoped':
      return `scoped_variable${id}`;
  }
}

export type PortKind = 'income' | 'outcome' | 'input' | 'output' | 'scoped';
