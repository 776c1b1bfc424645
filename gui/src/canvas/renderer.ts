// Draws a machine on an HTML canvas as RAFCON's gaphas editor does: nested boxes, ports on borders, connections, LOD, culling.
import type { LConn, LNode, LPort, Layout } from '../model/layout';
import { normal } from '../model/layout';
import type { Pt } from '../model/meta';
import { nameVisible, portsVisible, stateVisible, type Camera } from '../model/view';

export const COLORS = {
  base: '#2d323c',
  background: '#23272e',
  border: '#4f5560',
  outline: '#747981',
  selBorder: '#2896ff',
  selOutline: '#0063c1',
  activeBorder: '#5b8d4f',
  activeOutline: '#94e480',
  waitBorder: '#dfe480',
  waitOutline: '#6e737d',
  name: '#ffffff',
  label: '#ffffff',
  outcome: '#ababa9',
  aborted: '#f21000',
  preempted: '#359dff',
  data: '#ffd24d',
  scopedText: '#121921',
  transition: '#93969c',
  transitionSel: '#c9ced8',
  dataLine: '#6c5e3c',
  dataLineSel: '#ffd24d',
  handleFill: '#2896ff',
  handleBorder: '#373c47',
  wpFill: '#c9ced8',
  valueBg: '#ced3dc',
  breakpoint: '#e0302a',
  problemError: '#e0302a',
  problemWarning: '#e8a317',
};

export const FONT = '"Source Sans Pro", "DejaVu Sans", Arial, sans-serif';

export interface DrawOptions {
  selectedStates: Set<string>;
  selectedConn: string | null; // `${ownerPath}|${key}`
  active: Set<string>;
  /** states waiting for their successor (WAIT_FOR_NEXT_STATE) */
  waiting?: Set<string>;
  held: string | null;
  /** enabled breakpoints (red dots) */
  breakpoints: Set<string>;
  /** disabled breakpoints (red rings) */
  disabledBreakpoints?: Set<string>;
  /** states with problems (a triangle in the lower left corner), by the worst severity */
  problems?: Map<string, 'error' | 'warning'>;
  showTransitions: boolean;
  showDataFlows: boolean;
  onlySelectedDataFlows: boolean;
  hover: LNode | null;
  hoverPort: LPort | null;
  draft: { from: Pt; to: Pt; kind: 'transition' | 'data_flow' } | null;
  /** port values of executed states, by path */
  values?: Map<string, { inputs?: Record<string, unknown>; outputs?: Record<string, unknown> }>;
  band?: { a: Pt; b: Pt } | null;
  dpr: number;
}

export interface DrawStats {
  states: number;
  names: number;
  ports: number;
  conns: number;
  transitions: number;
  dataFlows: number;
}

const wordWidth = new Map<string, number>();
let measureCtx: CanvasRenderingContext2D | OffscreenCanvasRenderingContext2D | null = null;

/** Width of a text at font size 1 (measured once at 100 px on a context of its own, and cached). */
export function textWidth(ctx: CanvasRenderingContext2D, s: string): number {
  let w = wordWidth.get(s);
  if (w === undefined) {
    if (!measureCtx) {
      measureCtx = typeof OffscreenCanvas !== 'undefined' ? new OffscreenCanvas(1, 1).getContext('2d') : ctx;
      if (!measureCtx) measureCtx = ctx;
    }
    if (measureCtx !== ctx) measureCtx.font = measureCtx.font.startsWith('100px') ? measureCtx.font : `100px ${FONT}`;
    const prev = measureCtx === ctx ? ctx.font : null;
    if (prev !== null) ctx.font = `100px ${FONT}`;
    w = measureCtx.measureText(s).width / 100;
    if (prev !== null) ctx.font = prev;
    if (wordWidth.size > 50000) wordWidth.clear();
    wordWidth.set(s, w);
  }
  return w;
}

function wrap(ctx: CanvasRenderingContext2D, words: string[], fs: number, maxW: number): string[] | null {
  const space = textWidth(ctx, ' ') * fs;
  const lines: string[] = [];
  let cur = '';
  let curW = 0;
  for (const w of words) {
    const ww = textWidth(ctx, w) * fs;
    if (ww > maxW) return null;
    if (cur && curW + space + ww > maxW) {
      lines.push(cur);
      cur = w;
      curW = ww;
    } else {
      cur = cur ? `${cur} ${w}` : w;
      curW = cur === w ? ww : curW + space + ww;
    }
  }
  if (cur) lines.push(cur);
  return lines;
}

/** Largest font size whose word-wrapped text fits the name box (rafcon-gui-layout.md 4.4). */
export function fitName(ctx: CanvasRenderingContext2D, n: LNode): { fs: number; lines: string[] } {
  const text = n.state.name;
  const bw = n.nameSize.x * 0.98;
  const bh = nameHeight(n) * 0.98;
  const c = n.nameFit;
  if (c && c.text === text && c.w === bw && c.h === bh) return c;
  const words = text.split(/\s+/).filter(Boolean);
  let lo = bh * 0.02;
  let hi = bh * 0.9;
  let best: string[] = [text];
  let bestFs = lo;
  for (let i = 0; i < 14; i++) {
    const fs = (lo + hi) / 2;
    const lines = wrap(ctx, words, fs, bw);
    if (lines && lines.length * fs * 1.15 <= bh) {
      best = lines;
      bestFs = fs;
      lo = fs;
    } else hi = fs;
  }
  n.nameFit = { fs: bestFs, lines: best, w: bw, h: bh, text };
  return n.nameFit;
}

/** The height of a container's name at most, in border widths (the band the automatic layout leaves for it). */
const CONTAINER_NAME_BWS = 2.5;

/**
 * The height a state's name is fitted into: its name box; for a container at most 2.5 border widths and only the band
 * above its children (RAFCON fits a container's name into 40 % of its height and draws its children over it; here the
 * name stays readable above them), but never less than 1.5 border widths.
 */
export function nameHeight(n: LNode): number {
  let h = n.nameSize.y;
  if (n.container) h = Math.min(h, CONTAINER_NAME_BWS * n.bw);
  if (n.children.length) {
    let top = Infinity;
    for (const c of n.children) {
      // only children lying below the name box's top and across its width limit it
      if (c.rel.x < n.nameRel.x + n.nameSize.x && c.rel.x + c.w > n.nameRel.x && c.rel.y + c.h > n.nameRel.y) top = Math.min(top, c.rel.y);
    }
    const band = top - n.nameRel.y - 0.1 * n.bw;
    if (band < h) h = Math.max(band, Math.min(h, 1.5 * n.bw));
  }
  return h;
}

function portColor(p: LPort): string {
  if (p.kind === 'outcome') return p.id === -1 ? COLORS.aborted : p.id === -2 ? COLORS.preempted : COLORS.outcome;
  if (p.kind === 'income') return COLORS.outcome;
  return COLORS.data;
}

/** Direction a port symbol points to: in ports into the state, out ports (and scoped variables) out of it. */
export function portDirection(p: LPort): Pt {
  const nrm = normal(p.side);
  const inward = p.kind === 'income' || p.kind === 'input';
  return inward ? { x: -nrm.x, y: -nrm.y } : nrm;
}

export class Renderer {
  /** when set, the paths of the states drawn in the last frame are collected (tests) */
  collect = false;
  drawn: string[] = [];
  /** with `collect`: the boxes (canvas units) of the texts drawn in the last frame: names, port labels, values */
  texts: { kind: 'name' | 'label' | 'value'; path: string; key?: string; x0: number; y0: number; x1: number; y1: number }[] = [];
  stats: DrawStats = { states: 0, names: 0, ports: 0, conns: 0, transitions: 0, dataFlows: 0 };
  private ctx: CanvasRenderingContext2D;
  private cam: Camera = { x: 0, y: 0, zoom: 1 };
  private o!: DrawOptions;
  private vx0 = 0;
  private vy0 = 0;
  private vx1 = 0;
  private vy1 = 0;

  constructor(private canvas: HTMLCanvasElement) {
    this.ctx = canvas.getContext('2d', { alpha: false })!;
  }

  private lastFont = '';
  /** the colour of the inner area the state being drawn lies on */
  private innerColor = '';

  /** Sets the font size in screen pixels; font strings are parsed by the canvas, so repeat ones are skipped. */
  private font(px: number) {
    const q = px < 20 ? Math.round(px * 4) / 4 : Math.round(px);
    const f = `${q}px ${FONT}`;
    if (f !== this.lastFont) {
      this.ctx.font = f;
      this.lastFont = f;
    }
  }

  private world() {
    const z = this.cam.zoom * this.o.dpr;
    this.ctx.setTransform(z, 0, 0, z, -this.cam.x * z, -this.cam.y * z);
  }

  private screen() {
    this.ctx.setTransform(this.o.dpr, 0, 0, this.o.dpr, 0, 0);
  }

  /**
   * Draws the machine as seen by `cam` in a vw×vh (CSS px) view; with `region` (canvas units) only that rectangle is
   * drawn anew (what lies in it), the rest of the canvas is kept.
   */
  draw(layout: Layout | null, cam: Camera, vw: number, vh: number, o: DrawOptions, region?: { x0: number; y0: number; x1: number; y1: number }) {
    const ctx = this.ctx;
    this.cam = cam;
    this.o = o;
    this.stats = { states: 0, names: 0, ports: 0, conns: 0, transitions: 0, dataFlows: 0 };
    this.drawn = [];
    this.texts = [];
    this.lastFont = '';
    this.innerColor = '';
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    this.vx0 = cam.x;
    this.vy0 = cam.y;
    this.vx1 = cam.x + vw / cam.zoom;
    this.vy1 = cam.y + vh / cam.zoom;
    if (region) {
      this.vx0 = Math.max(this.vx0, region.x0);
      this.vy0 = Math.max(this.vy0, region.y0);
      this.vx1 = Math.min(this.vx1, region.x1);
      this.vy1 = Math.min(this.vy1, region.y1);
      // the region snapped outwards to whole device pixels: a clip through pixels would blend the new drawing with
      // the old one along its edges
      const z = cam.zoom * o.dpr;
      const px0 = Math.floor((this.vx0 - cam.x) * z), py0 = Math.floor((this.vy0 - cam.y) * z);
      const px1 = Math.ceil((this.vx1 - cam.x) * z), py1 = Math.ceil((this.vy1 - cam.y) * z);
      this.vx0 = cam.x + px0 / z;
      this.vy0 = cam.y + py0 / z;
      this.vx1 = cam.x + px1 / z;
      this.vy1 = cam.y + py1 / z;
      ctx.save();
      ctx.beginPath();
      ctx.rect(px0, py0, px1 - px0, py1 - py0);
      ctx.clip();
    }
    ctx.fillStyle = COLORS.background;
    ctx.fillRect(0, 0, this.canvas.width, this.canvas.height);
    if (!layout) {
      if (region) ctx.restore();
      return;
    }
    this.drawNode(layout.root);
    if (o.band) {
      this.world();
      ctx.fillStyle = 'rgba(40,150,255,0.12)';
      ctx.strokeStyle = COLORS.selBorder;
      ctx.lineWidth = 1 / cam.zoom;
      const x = Math.min(o.band.a.x, o.band.b.x), y = Math.min(o.band.a.y, o.band.b.y);
      const w = Math.abs(o.band.a.x - o.band.b.x), h = Math.abs(o.band.a.y - o.band.b.y);
      ctx.fillRect(x, y, w, h);
      ctx.strokeRect(x, y, w, h);
    }
    if (o.draft) {
      this.world();
      ctx.strokeStyle = o.draft.kind === 'transition' ? COLORS.label : COLORS.data;
      ctx.lineWidth = 2 / cam.zoom;
      ctx.setLineDash([6 / cam.zoom, 4 / cam.zoom]);
      ctx.beginPath();
      ctx.moveTo(o.draft.from.x, o.draft.from.y);
      ctx.lineTo(o.draft.to.x, o.draft.to.y);
      ctx.stroke();
      ctx.setLineDash([]);
    }
    if (region) ctx.restore();
  }

  private visible(x0: number, y0: number, x1: number, y1: number) {
    return x0 <= this.vx1 && y0 <= this.vy1 && x1 >= this.vx0 && y1 >= this.vy0;
  }

  private drawNode(n: LNode) {
    if (!this.visible(n.x, n.y, n.x + n.w, n.y + n.h)) return;
    if (!stateVisible(n, this.cam.zoom)) return;
    const ctx = this.ctx;
    const o = this.o;
    this.stats.states++;
    if (this.collect) this.drawn.push(n.path);
    this.world();
    const active = o.active.has(n.path);
    const waiting = !!o.waiting?.has(n.path);
    const held = o.held === n.path;
    const sel = o.selectedStates.has(n.path);
    // RAFCON's priority (4.3): waiting > active > selected > normal
    const [border, outline] = waiting
      ? [COLORS.waitBorder, COLORS.waitOutline]
      : active
        ? [COLORS.activeBorder, COLORS.activeOutline]
        : sel
          ? [COLORS.selBorder, COLORS.selOutline]
          : [COLORS.border, COLORS.outline];
    const bw = n.bw;
    // the border band as four bars, the inner area only where its colour differs from what is beneath (the parent's
    // inner area): nested states would otherwise paint the same pixels once per level
    ctx.fillStyle = border;
    ctx.fillRect(n.x, n.y, n.w, bw);
    ctx.fillRect(n.x, n.y + n.h - bw, n.w, bw);
    ctx.fillRect(n.x, n.y + bw, bw, n.h - 2 * bw);
    ctx.fillRect(n.x + n.w - bw, n.y + bw, bw, n.h - 2 * bw);
    const bg = readBackground(n) ?? COLORS.base;
    const under = this.innerColor;
    if (bg !== under) {
      ctx.fillStyle = bg;
      ctx.fillRect(n.x + bw, n.y + bw, n.w - 2 * bw, n.h - 2 * bw);
    }
    const olw = Math.max((2 * bw) / 35, 0.5 / this.cam.zoom);
    ctx.lineWidth = olw;
    ctx.strokeStyle = outline;
    ctx.strokeRect(n.x + olw / 2, n.y + olw / 2, n.w - olw, n.h - olw);
    ctx.strokeRect(n.x + bw, n.y + bw, n.w - 2 * bw, n.h - 2 * bw);
    if (active && n.bw * this.cam.zoom < 2) {
      // a running state must be seen even when its border band is thinner than a pixel
      ctx.lineWidth = 2 / this.cam.zoom;
      ctx.strokeStyle = COLORS.activeOutline;
      ctx.strokeRect(n.x, n.y, n.w, n.h);
    }
    if (n.state.kind.type === 'library') this.drawGlyph(n, n.showsContent ? 0.1 : 0.25);
    if (nameVisible(n, this.cam.zoom)) this.drawName(n, n.showsContent ? 0.5 : 1);
    if (held) {
      // the state the execution holds before: a dashed frame around it in the waiting colour
      this.world();
      const lw = Math.max(bw / 3, 2 / this.cam.zoom);
      ctx.lineWidth = lw;
      ctx.strokeStyle = COLORS.waitBorder;
      ctx.setLineDash([4 * lw, 2 * lw]);
      ctx.strokeRect(n.x - lw, n.y - lw, n.w + 2 * lw, n.h + 2 * lw);
      ctx.setLineDash([]);
    }
    const bpOn = o.breakpoints.has(n.path);
    if (bpOn || o.disabledBreakpoints?.has(n.path)) {
      this.world();
      const r = Math.max(bw * 1.2, 4 / this.cam.zoom);
      ctx.beginPath();
      ctx.arc(n.x + n.w - 2 * r, n.y + n.h - 2 * r, r, 0, Math.PI * 2);
      if (bpOn) {
        ctx.fillStyle = COLORS.breakpoint;
        ctx.fill();
      } else {
        ctx.lineWidth = r / 3;
        ctx.strokeStyle = COLORS.breakpoint;
        ctx.stroke();
      }
    }
    const problem = o.problems?.get(n.path);
    if (problem) {
      this.world();
      const r = Math.max(bw * 1.4, 5 / this.cam.zoom);
      const x = n.x + bw + r * 0.4;
      const y = n.y + n.h - bw - r * 0.4;
      ctx.beginPath();
      ctx.moveTo(x, y);
      ctx.lineTo(x + 2 * r, y);
      ctx.lineTo(x + r, y - 1.75 * r);
      ctx.closePath();
      ctx.fillStyle = problem === 'error' ? COLORS.problemError : COLORS.problemWarning;
      ctx.fill();
    }
    if (n.container || n.showsContent) {
      const showDf = o.showDataFlows || (o.onlySelectedDataFlows && this.dataFlowsOfSelection(n));
      if (showDf || o.onlySelectedDataFlows)
        for (const c of n.conns) if (c.kind === 'data_flow' && (showDf && (!o.onlySelectedDataFlows || this.touchesSelection(c)) || o.selectedConn === `${n.path}|${c.key}`)) this.drawConn(c);
      this.innerColor = bg;
      for (const ch of n.children) this.drawNode(ch);
      this.innerColor = under;
      if (o.showTransitions) for (const c of n.conns) if (c.kind === 'transition') this.drawConn(c);
    }
    if (portsVisible(n, this.cam.zoom)) this.drawPorts(n, sel);
    if ((sel || o.hover === n) && n.parent) this.drawHandles(n, sel);
  }

  private dataFlowsOfSelection(n: LNode) {
    for (const c of n.conns) if (c.kind === 'data_flow' && this.touchesSelection(c)) return true;
    return false;
  }

  private touchesSelection(c: LConn) {
    return this.o.selectedStates.has(c.from.node.path) || this.o.selectedStates.has(c.to.node.path);
  }

  /** The library decoration: an open book in the middle of the state (RAFCON draws FontAwesome's book glyph). */
  private drawGlyph(n: LNode, alpha: number) {
    if (this.cam.zoom > 50) return;
    const s = Math.min(n.w, n.h) * 0.4;
    if (s * this.cam.zoom < 6) return;
    const ctx = this.ctx;
    this.world();
    const cx = n.x + n.w / 2;
    const cy = n.y + n.h * 0.58;
    const w = s / 2;
    const h = s * 0.7;
    ctx.globalAlpha = alpha;
    ctx.fillStyle = COLORS.name;
    ctx.beginPath();
    ctx.moveTo(cx, cy - h / 2 + s * 0.06);
    ctx.lineTo(cx - w, cy - h / 2);
    ctx.lineTo(cx - w, cy + h / 2);
    ctx.lineTo(cx, cy + h / 2 + s * 0.06);
    ctx.lineTo(cx + w, cy + h / 2);
    ctx.lineTo(cx + w, cy - h / 2);
    ctx.closePath();
    ctx.fill();
    ctx.globalAlpha = 1;
    ctx.strokeStyle = COLORS.base;
    ctx.lineWidth = s * 0.04;
    ctx.beginPath();
    ctx.moveTo(cx, cy - h / 2 + s * 0.06);
    ctx.lineTo(cx, cy + h / 2 + s * 0.06);
    ctx.stroke();
  }

  private drawName(n: LNode, alpha: number) {
    const ctx = this.ctx;
    const f = fitName(ctx, n);
    const z = this.cam.zoom;
    const px = f.fs * z;
    if (px < 0.5) return;
    this.stats.names++;
    this.screen();
    ctx.globalAlpha = alpha;
    ctx.fillStyle = COLORS.name;
    this.font(px);
    ctx.textBaseline = 'top';
    const x = (n.x + n.nameRel.x + n.nameSize.x * 0.01 - this.cam.x) * z;
    let y = (n.y + n.nameRel.y + n.nameSize.y * 0.01 - this.cam.y) * z;
    if (this.collect) {
      const x0 = n.x + n.nameRel.x + n.nameSize.x * 0.01;
      const y0 = n.y + n.nameRel.y + n.nameSize.y * 0.01;
      const w = Math.max(...f.lines.map((l) => textWidth(ctx, l))) * f.fs;
      this.texts.push({ kind: 'name', path: n.path, x0, y0, x1: x0 + w, y1: y0 + f.lines.length * f.fs * 1.15 });
    }
    for (const l of f.lines) {
      ctx.fillText(l, x, y);
      y += px * 1.15;
    }
    ctx.textBaseline = 'alphabetic';
    ctx.globalAlpha = 1;
  }

  private drawPorts(n: LNode, selected: boolean) {
    const ctx = this.ctx;
    const o = this.o;
    const bw = n.bw;
    const simple = !(n.container || n.showsContent);
    const outgoing = new Set<number>();
    // outcome labels only for outcomes without an outgoing transition
    if (n.parent) for (const c of n.parent.conns) if (c.kind === 'transition' && c.from.node === n && c.from.id !== null) outgoing.add(c.from.id);
    for (const p of n.ports) {
      if (!this.visible(p.x - bw, p.y - bw, p.x + bw, p.y + bw)) continue;
      this.stats.ports++;
      this.world();
      // the outcome a state just left through is shown in the active colour while its parent runs (4.6)
      const last = p.kind === 'outcome' && n.parent && o.active.has(n.parent.path) ? (o.values?.get(n.path) as any)?.outcome : null;
      const col = last && last.id === p.id ? COLORS.activeBorder : portColor(p);
      if (p.kind === 'scoped') {
        this.drawScoped(p, n);
        continue;
      }
      const d = portDirection(p);
      const perp = { x: -d.y, y: d.x };
      const w = bw / 1.5;
      const h = bw;
      const c = { x: p.x, y: p.y };
      const pt = (a: number, b: number) => ({ x: c.x + d.x * a + perp.x * b, y: c.y + d.y * a + perp.y * b });
      const connected = p.ins + p.outs > 0;
      ctx.lineWidth = Math.max(0.06 * bw, 0.5 / this.cam.zoom);
      ctx.strokeStyle = col;
      const shape = (pts: Pt[], fill: boolean) => {
        ctx.beginPath();
        ctx.moveTo(pts[0].x, pts[0].y);
        for (let i = 1; i < pts.length; i++) ctx.lineTo(pts[i].x, pts[i].y);
        ctx.closePath();
        ctx.fillStyle = fill ? col : COLORS.base;
        ctx.fill();
        ctx.stroke();
      };
      if (simple) {
        shape([pt(-h / 2, w / 2), pt(0, w / 2), pt(h / 2, 0), pt(0, -w / 2), pt(-h / 2, -w / 2)], connected);
      } else {
        const gap = h / 6;
        const part = (h - gap) / 2;
        // back part filled when a connection ends here, front when one starts here (rafcon-gui-layout.md 4.6)
        shape([pt(-h / 2, w / 2), pt(-h / 2 + part, w / 2), pt(-h / 2 + part, -w / 2), pt(-h / 2, -w / 2)], p.ins > 0);
        shape([pt(gap / 2, w / 2), pt(h / 2 - h / 2.5, w / 2), pt(h / 2, 0), pt(h / 2 - h / 2.5, -w / 2), pt(gap / 2, -w / 2)], p.outs > 0);
      }
      if (o.hoverPort === p) {
        ctx.strokeStyle = col;
        ctx.lineWidth = Math.max(0.08 * bw, 1 / this.cam.zoom);
        const r = Math.max(w, h) / 2 + bw / 8;
        ctx.strokeRect(p.x - r, p.y - r, 2 * r, 2 * r);
      }
      // labels
      const isData = p.kind === 'input' || p.kind === 'output';
      const showLabel =
        p.kind === 'outcome' ? p.id !== null && p.id >= 0 && !outgoing.has(p.id) : isData ? o.showDataFlows || selected : false;
      if (showLabel && p.name) {
        // runtime values of the last execution of this state (RAFCON's "Show Data Flow Values")
        const vals = isData ? o.values?.get(n.path) : undefined;
        const v = p.kind === 'input' ? vals?.inputs?.[p.name] : p.kind === 'output' ? vals?.outputs?.[p.name] : undefined;
        this.drawLabel(p, isData ? COLORS.data : COLORS.label, p.kind === 'input', v === undefined ? undefined : shortValue(v));
      }
    }
  }

  private drawLabel(p: LPort, col: string, outward: boolean, value?: string) {
    const ctx = this.ctx;
    const z = this.cam.zoom;
    const h = p.node.bw;
    const px = h * 0.8 * z;
    if (px < 3 || z > 1000) return;
    const nrm = normal(p.side);
    const d = outward ? nrm : { x: -nrm.x, y: -nrm.y };
    const horizontal = p.side === 'left' || p.side === 'right';
    const tw = textWidth(ctx, p.name) * h * 0.8;
    const start = 1.5 * h;
    this.world();
    ctx.strokeStyle = col;
    ctx.lineWidth = Math.max(0.03 * h, 0.5 / z);
    // stem and outlined tag
    ctx.beginPath();
    ctx.moveTo(p.x + d.x * (h / 2), p.y + d.y * (h / 2));
    ctx.lineTo(p.x + d.x * start, p.y + d.y * start);
    ctx.stroke();
    const len = tw + h * 0.8;
    const a = { x: p.x + d.x * start, y: p.y + d.y * start };
    const b = { x: a.x + d.x * len, y: a.y + d.y * len };
    const half = 0.9 * h * 0.5;
    const perp = { x: -d.y, y: d.x };
    ctx.beginPath();
    ctx.moveTo(a.x, a.y);
    ctx.lineTo(a.x + d.x * h * 0.4 + perp.x * half, a.y + d.y * h * 0.4 + perp.y * half);
    ctx.lineTo(b.x + perp.x * half, b.y + perp.y * half);
    ctx.lineTo(b.x - perp.x * half, b.y - perp.y * half);
    ctx.lineTo(a.x + d.x * h * 0.4 - perp.x * half, a.y + d.y * h * 0.4 - perp.y * half);
    ctx.closePath();
    ctx.stroke();
    if (this.collect) {
      // the tag without its pointed start: where the name is written
      const t0 = { x: a.x + d.x * h * 0.4, y: a.y + d.y * h * 0.4 };
      this.texts.push({ kind: 'label', path: p.node.path, key: p.key, x0: Math.min(t0.x, b.x) - Math.abs(perp.x) * half, y0: Math.min(t0.y, b.y) - Math.abs(perp.y) * half, x1: Math.max(t0.x, b.x) + Math.abs(perp.x) * half, y1: Math.max(t0.y, b.y) + Math.abs(perp.y) * half });
    }
    this.screen();
    ctx.fillStyle = col;
    this.font(px);
    ctx.textBaseline = 'middle';
    const mid = { x: (a.x + b.x) / 2 + d.x * h * 0.2, y: (a.y + b.y) / 2 + d.y * h * 0.2 };
    const sx = (mid.x - this.cam.x) * z;
    const sy = (mid.y - this.cam.y) * z;
    ctx.textAlign = 'center';
    if (horizontal) ctx.fillText(p.name, sx, sy);
    else {
      ctx.save();
      ctx.translate(sx, sy);
      ctx.rotate(-Math.PI / 2);
      ctx.fillText(p.name, 0, 0);
      ctx.restore();
    }
    ctx.textAlign = 'left';
    ctx.textBaseline = 'alphabetic';
    if (value !== undefined) {
      this.drawValue(b, d, h, value);
      if (this.collect) Object.assign(this.texts[this.texts.length - 1], { path: p.node.path, key: p.key });
    }
  }

  /** The data value box after a port label (rafcon-gui-layout.md 4.7, "Show Data Flow Values"). */
  private drawValue(at: Pt, d: Pt, h: number, value: string) {
    const ctx = this.ctx;
    const z = this.cam.zoom;
    const text = ` ${value} `;
    const tw = textWidth(ctx, text) * h * 0.8;
    // after the port's label tag, with a small gap (it must not cover the port's name)
    const start = { x: at.x + d.x * h * 0.15, y: at.y + d.y * h * 0.15 };
    const end = { x: start.x + d.x * (tw + h * 0.4), y: start.y + d.y * (tw + h * 0.4) };
    const half = 0.9 * h * 0.5;
    const x0 = Math.min(start.x, end.x) - (d.x === 0 ? half : 0);
    const y0 = Math.min(start.y, end.y) - (d.y === 0 ? half : 0);
    const w = Math.abs(end.x - start.x) + (d.x === 0 ? 2 * half : 0);
    const hh = Math.abs(end.y - start.y) + (d.y === 0 ? 2 * half : 0);
    this.world();
    if (this.collect) this.texts.push({ kind: 'value', path: '', x0, y0, x1: x0 + w, y1: y0 + hh });
    ctx.fillStyle = COLORS.valueBg;
    ctx.fillRect(x0, y0, w, hh);
    ctx.strokeStyle = '#000';
    ctx.lineWidth = Math.max(0.03 * h, 0.5 / z);
    ctx.strokeRect(x0, y0, w, hh);
    this.screen();
    ctx.fillStyle = COLORS.scopedText;
    this.font(h * 0.8 * z);
    ctx.textBaseline = 'middle';
    ctx.textAlign = 'center';
    const sx = (x0 + w / 2 - this.cam.x) * z;
    const sy = (y0 + hh / 2 - this.cam.y) * z;
    if (d.x !== 0) ctx.fillText(text, sx, sy);
    else {
      ctx.save();
      ctx.translate(sx, sy);
      ctx.rotate(-Math.PI / 2);
      ctx.fillText(text, 0, 0);
      ctx.restore();
    }
    ctx.textAlign = 'left';
    ctx.textBaseline = 'alphabetic';
  }

  private drawScoped(p: LPort, n: LNode) {
    const ctx = this.ctx;
    const bw = n.bw;
    const tw = textWidth(ctx, p.name) * 0.75 * bw + bw / 2;
    const horizontal = p.side === 'top' || p.side === 'bottom';
    let x0: number, y0: number, w: number, h: number;
    if (horizontal) {
      w = tw;
      h = bw;
      x0 = Math.max(n.x, Math.min(n.x + n.w - w, p.x - w / 2));
      y0 = p.y - h / 2;
    } else {
      w = bw;
      h = tw;
      x0 = p.x - w / 2;
      y0 = Math.max(n.y, Math.min(n.y + n.h - h, p.y - h / 2));
    }
    ctx.fillStyle = COLORS.data;
    ctx.fillRect(x0, y0, w, h);
    const px = 0.75 * bw * this.cam.zoom;
    if (px < 3) return;
    this.screen();
    ctx.fillStyle = COLORS.scopedText;
    this.font(px);
    ctx.textBaseline = 'middle';
    ctx.textAlign = 'center';
    const sx = (x0 + w / 2 - this.cam.x) * this.cam.zoom;
    const sy = (y0 + h / 2 - this.cam.y) * this.cam.zoom;
    if (horizontal) ctx.fillText(p.name, sx, sy);
    else {
      ctx.save();
      ctx.translate(sx, sy);
      ctx.rotate(-Math.PI / 2);
      ctx.fillText(p.name, 0, 0);
      ctx.restore();
    }
    ctx.textAlign = 'left';
    ctx.textBaseline = 'alphabetic';
  }

  /**
   * Level of detail of a connection: drawn when a state it connects (other than its owner) is drawn, or, between the
   * owner's own ports, when the owner is large enough to show its inside. Connections of containers whose children
   * are too small to be drawn would only be a haze of hairlines.
   */
  private connVisible(c: LConn): boolean {
    const z = this.cam.zoom;
    const a = c.from.node;
    const b = c.to.node;
    if (a !== c.owner && stateVisible(a, z)) return true;
    if (b !== c.owner && stateVisible(b, z)) return true;
    return a === c.owner && b === c.owner && Math.min(c.owner.w, c.owner.h) * z >= 40;
  }

  private drawConn(c: LConn) {
    if (!this.connVisible(c)) return;
    const pts = c.points;
    let x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity;
    for (const p of pts) {
      if (p.x < x0) x0 = p.x;
      if (p.y < y0) y0 = p.y;
      if (p.x > x1) x1 = p.x;
      if (p.y > y1) y1 = p.y;
    }
    if (!this.visible(x0, y0, x1, y1)) return;
    const z = this.cam.zoom;
    if ((x1 - x0 + y1 - y0) * z < 1.5) return;
    this.stats.conns++;
    const ctx = this.ctx;
    const o = this.o;
    const sel = o.selectedConn === `${c.owner.path}|${c.key}`;
    const isT = c.kind === 'transition';
    if (isT) this.stats.transitions++;
    else this.stats.dataFlows++;
    this.world();
    // L = bw(owner)/8 as in RAFCON, but never thinner than 0.6 px nor wider than 10 px on screen (outer levels
    // of a deeply zoomed machine would otherwise cover the view)
    const L = Math.min(Math.max(c.lw, 0.6 / z), 10 / z) * (sel ? 1.6 : 1);
    ctx.lineCap = 'round';
    ctx.lineJoin = 'round';
    ctx.lineWidth = L;
    ctx.strokeStyle = isT ? (sel ? COLORS.transitionSel : COLORS.transition) : sel ? COLORS.dataLineSel : COLORS.dataLine;
    ctx.beginPath();
    ctx.moveTo(pts[1].x, pts[1].y);
    for (let i = 2; i < pts.length - 1; i++) ctx.lineTo(pts[i].x, pts[i].y);
    ctx.stroke();
    // end stubs: from the port edge to the automatic point
    ctx.lineCap = 'butt';
    ctx.strokeStyle = isT ? COLORS.label : COLORS.data;
    const stub = (port: LPort, a: Pt) => {
      const bw = port.node.bw;
      ctx.lineWidth = Math.min(Math.max(Math.min(c.lw, bw / 1.5), 0.6 / z), 10 / z) * (sel ? 1.6 : 1);
      const dx = a.x - port.x;
      const dy = a.y - port.y;
      const len = Math.hypot(dx, dy) || 1;
      ctx.beginPath();
      ctx.moveTo(port.x + (dx / len) * (bw / 2), port.y + (dy / len) * (bw / 2));
      ctx.lineTo(a.x, a.y);
      ctx.stroke();
    };
    stub(c.from, pts[1]);
    stub(c.to, pts[pts.length - 2]);
    if (sel) {
      // the selected connection shows its two ends and its waypoints
      const r = Math.max(c.from.node.bw, 5 / z);
      ctx.lineWidth = 2 / z;
      ctx.strokeStyle = COLORS.selBorder;
      for (const p of [c.from, c.to]) {
        ctx.beginPath();
        ctx.arc(p.x, p.y, r, 0, Math.PI * 2);
        ctx.stroke();
      }
      ctx.fillStyle = COLORS.wpFill;
      const s = Math.max(c.owner.bw / 2.25, 6 / z);
      for (let i = 2; i < pts.length - 2; i++) ctx.fillRect(pts[i].x - s / 2, pts[i].y - s / 2, s, s);
      ctx.globalAlpha = 0.6;
      for (let i = 1; i < pts.length - 2; i++) {
        const m = { x: (pts[i].x + pts[i + 1].x) / 2, y: (pts[i].y + pts[i + 1].y) / 2 };
        ctx.fillRect(m.x - s / 3, m.y - s / 3, (2 * s) / 3, (2 * s) / 3);
      }
      ctx.globalAlpha = 1;
    }
    if (isT && o.breakpoints.has(c.to.node.path) && c.to.kind === 'income') {
      const a = pts[pts.length - 2];
      ctx.fillStyle = COLORS.breakpoint;
      ctx.beginPath();
      ctx.arc(a.x, a.y, 3 * c.lw, 0, Math.PI * 2);
      ctx.fill();
    }
    const label = c.label;
    const px = 2.5 * c.lw * z;
    if (label && px >= 4 && z < 500000) {
      this.screen();
      ctx.fillStyle = isT ? COLORS.label : COLORS.data;
      this.font(px);
      ctx.textBaseline = 'top';
      ctx.fillText(label, (c.labelPos.x - this.cam.x) * z, (c.labelPos.y - this.cam.y) * z);
      ctx.textBaseline = 'alphabetic';
    }
  }

  private drawHandles(n: LNode, sel: boolean) {
    const ctx = this.ctx;
    this.screen();
    const z = this.cam.zoom;
    const s = Math.max(6, Math.min(14, (n.bw * z) / 1.5));
    ctx.globalAlpha = sel ? 1 : 0.25;
    ctx.fillStyle = COLORS.handleFill;
    ctx.strokeStyle = COLORS.handleBorder;
    ctx.lineWidth = 1;
    for (const [x, y] of [
      [n.x, n.y],
      [n.x + n.w, n.y],
      [n.x, n.y + n.h],
      [n.x + n.w, n.y + n.h],
    ]) {
      const sx = (x - this.cam.x) * z;
      const sy = (y - this.cam.y) * z;
      ctx.fillRect(sx - s / 2, sy - s / 2, s, s);
      ctx.strokeRect(sx - s / 2, sy - s / 2, s, s);
    }
    ctx.globalAlpha = 1;
  }
}

function readBackground(n: LNode): string | null {
  const g = (n.state.meta as any)?.gui?.editor_gaphas?.background_color;
  if (!g || !Array.isArray(g.items) || g.items.length < 3) return null;
  const [r, gg, b] = g.items as number[];
  // custom colour at alpha 0.7 over the border colour
  const mix = (c: number, base: number) => Math.round(0.7 * c * 255 + 0.3 * base);
  return `rgb(${mix(r, 0x4f)},${mix(gg, 0x55)},${mix(b, 0x60)})`;
}

/** A value as RAFCON's data value box shows it: strings, lists and dicts longer than 7 characters are cut. */
export function shortValue(v: unknown): string {
  let t: string;
  if (v === null) t = 'None';
  else if (v === true) t = 'True';
  else if (v === false) t = 'False';
  else if (typeof v === 'string') t = v;
  else if (v && typeof v === 'object' && (v as any).__jsonqualname__ === '__builtin__.tuple') t = `(${((v as any).items ?? []).map((x: unknown) => shortValue(x)).join(', ')})`;
  else if (v && typeof v === 'object' && typeof (v as any).repr === 'string') t = (v as any).repr;
  else t = JSON.stringify(v) ?? String(v);
  const cut = typeof v === 'string' || Array.isArray(v) || (v !== null && typeof v === 'object');
  return cut && t.length > 7 ? `${t.slice(0, 7)}...` : t;
}
