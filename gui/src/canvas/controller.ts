// Canvas interaction: zoom/pan, selection, moving/resizing states, moving ports, drawing connections, waypoints, drops.
import type { Actions } from '../actions';
import { clampedMove, connectEdit, moveEdit, snapMove, portMoveEdit, portMovePosition, resizeEdit, resizePatch, resizedFrame, waypointsEdit } from '../model/edits';
import { containerAt, cornerAt, hitTest, portAt, type Hit } from '../model/hittest';
import type { LConn, LNode, LPort, Layout } from '../model/layout';
import { patchMeta, type MetaPatch, type Pt } from '../model/meta';
import { problemMarks, type MachineState, type Store } from '../model/store';
import { fitRect, pan, toWorld, wheelFactor, zoomAt, type Camera } from '../model/view';
import { COLORS, Renderer, type DrawOptions } from './renderer';

/** How often the canvas shows the execution's progress at most (ms between frames showing new state colours). */
const EXEC_FRAME_MS = 80;

type Drag =
  | { type: 'pan'; sx: number; sy: number; cam: Camera; moved: boolean; hit: Hit }
  | { type: 'move'; start: Pt; nodes: LNode[]; moved: boolean; hit: Hit; additive: boolean }
  | { type: 'resize'; node: LNode; corner: 'nw' | 'ne' | 'sw' | 'se'; start: Pt }
  | { type: 'connect'; port: LPort; to: Pt; moved: boolean }
  | { type: 'portmove'; port: LPort }
  | { type: 'waypoint'; conn: LConn; index: number; insert: boolean; moved: boolean }
  | { type: 'band'; start: Pt; to: Pt }
  | { type: 'retarget'; conn: LConn; end: 'from' | 'to'; to: Pt; moved: boolean };

export interface MenuRequest {
  x: number;
  y: number;
  world: Pt;
  hit: Hit;
}

export class CanvasController {
  renderer: Renderer;
  vw = 800;
  vh = 600;
  dpr = 1;
  private drag: Drag | null = null;
  private pointerW: Pt | null = null;
  private hover: LNode | null = null;
  private hoverPort: LPort | null = null;
  private raf = 0;
  private unsub: () => void;
  private ro: ResizeObserver;
  /** frame callback for the benchmark */
  onFrame: ((ms: number) => void) | null = null;
  onMenu: ((r: MenuRequest | null) => void) | null = null;

  /** the canvas the scene is drawn into; the visible canvas shows it (scaled and moved while the camera moves) */
  private scene: HTMLCanvasElement;
  private screenCtx: CanvasRenderingContext2D;
  /** what the scene canvas holds: the camera it was drawn with and the margin (CSS px) around the viewport */
  private cached: { cam: Camera; margin: number; vw: number; vh: number } | null = null;
  /** something other than the camera changed since the scene was drawn */
  private sceneDirty = true;
  private lastCameraMove = 0;
  private lastCam: Camera | null = null;
  private settle: ReturnType<typeof setTimeout> | null = null;
  /** full scene draws and cheap frames (the scene moved or scaled) since the start, for the benchmarks */
  counts = { full: 0, moved: 0, partial: 0 };

  constructor(private canvas: HTMLCanvasElement, private store: Store, private actions: Actions) {
    this.scene = document.createElement('canvas');
    this.renderer = new Renderer(this.scene);
    this.screenCtx = canvas.getContext('2d', { alpha: false })!;
    this.unsub = store.subscribe(() => this.schedule());
    this.ro = new ResizeObserver(() => this.resize());
    this.ro.observe(canvas.parentElement!);
    this.resize();
    canvas.addEventListener('pointerdown', this.onDown);
    canvas.addEventListener('pointermove', this.onMove);
    canvas.addEventListener('pointerup', this.onUp);
    canvas.addEventListener('pointerleave', () => {
      this.pointerW = null;
    });
    canvas.addEventListener('wheel', this.onWheel, { passive: false });
    canvas.addEventListener('dblclick', this.onDbl);
    canvas.addEventListener('contextmenu', this.onContext);
    canvas.addEventListener('dragover', (e) => {
      if (e.dataTransfer?.types.includes('application/x-rafcon')) e.preventDefault();
    });
    canvas.addEventListener('drop', this.onDrop);
    actions.canvas = { focus: (p) => this.focus(p), centre: (p) => this.centre(p), pointer: () => this.pointerW };
  }

  dispose() {
    if (this.settle) clearTimeout(this.settle);
    if (this.execTimer) clearTimeout(this.execTimer);
    this.unsub();
    this.ro.disconnect();
    cancelAnimationFrame(this.raf);
  }

  private resize() {
    const r = this.canvas.parentElement!.getBoundingClientRect();
    this.dpr = window.devicePixelRatio || 1;
    this.vw = Math.max(1, r.width);
    this.vh = Math.max(1, r.height);
    this.canvas.width = Math.round(this.vw * this.dpr);
    this.canvas.height = Math.round(this.vh * this.dpr);
    this.canvas.style.width = `${this.vw}px`;
    this.canvas.style.height = `${this.vh}px`;
    this.schedule();
  }

  /** Asks for a frame; `scene` false when only the camera changed (the drawn scene can be reused). */
  schedule(scene = true) {
    if (scene) this.sceneDirty = true;
    if (this.raf) return;
    this.raf = requestAnimationFrame(() => {
      this.raf = 0;
      this.drawNow();
    });
  }

  get m(): MachineState | null {
    return this.store.machine;
  }

  layout(): Layout | null {
    const m = this.m;
    return m ? this.store.layout(m) : null;
  }

  /** The machine's camera; fitted to the root until the user navigates (and again when the root's size changes before). */
  camera(): Camera {
    const m = this.m;
    if (!m) return { x: 0, y: 0, zoom: 1 };
    const r = this.store.layout(m).root;
    const fitKey = `${r.w}x${r.h}@${this.vw}x${this.vh}`;
    if (!m.camera || (!m.cameraByUser && m.cameraFit !== fitKey)) {
      m.camera = fitRect(r.x, r.y, r.w, r.h, this.vw, this.vh);
      m.cameraFit = fitKey;
    }
    return m.camera;
  }

  setCamera(c: Camera) {
    if (this.m) {
      this.m.camera = c;
      this.m.cameraByUser = true;
    }
    this.lastCameraMove = performance.now();
    this.schedule(false);
  }

  /**
   * Draws a frame. The scene (the machine at one camera) is drawn into an offscreen canvas and shown from there;
   * while only the camera moves, frames show that scene moved and scaled (a few hundred microseconds, whatever the
   * machine's size) as long as it covers the view at no more than 1.6× magnification, and the scene is drawn anew
   * (with a margin around the view, for panning) when it does not, when anything else changed, and 120 ms after the
   * camera stopped, at full sharpness.
   */
  drawNow() {
    const t0 = performance.now();
    const m = this.m;
    const lay = this.layout();
    const cam = this.camera();
    const w = window as any;
    const lc = this.lastCam;
    if (!lc || lc.x !== cam.x || lc.y !== cam.y || lc.zoom !== cam.zoom) {
      if (lc) this.lastCameraMove = performance.now();
      this.lastCam = cam;
    }
    const done = (extra: object) => {
      const ms = performance.now() - t0;
      this.onFrame?.(ms);
      w.__rafconDraw = { ...w.__rafconDraw, ms, zoom: cam.zoom, ...extra };
    };
    if (!this.sceneDirty && this.cached && lay && !w.__rafconCollect && this.covers(cam)) {
      this.show(cam);
      this.counts.moved++;
      this.settleLater();
      return done({ cached: true });
    }
    this.sceneDirty = false;
    const o = this.drawOptions(m);
    const key = this.sceneKey(lay, o);
    // only the execution changed (states entered or left) and the camera did not move: the states that changed
    // are drawn anew, the rest of the scene stays
    if (this.cached && lay && !w.__rafconCollect && key === this.drawnKey && this.drawnExec && this.sameCamera(cam)) {
      // states selected or deselected by the user are drawn anew at once, as they are (with room for the port labels a
      // selected state shows)
      const selChanged = diffSets(this.drawnSel, o.selectedStates);
      const changed = [...new Set([...execChanges(this.drawnExec, o), ...selChanged])];
      if (!changed.length) return done({ unchanged: true });
      // a running machine changes states thousands of times a second: its colours are shown 12 times a second
      const since = performance.now() - this.lastExecDraw;
      if (!selChanged.length && since < EXEC_FRAME_MS) {
        this.sceneDirty = true;
        if (!this.execTimer) this.execTimer = setTimeout(() => ((this.execTimer = null), this.schedule(true)), EXEC_FRAME_MS - since);
        return done({ deferred: true });
      }
      this.lastExecDraw = performance.now();
      this.drawnExec = { active: o.active, waiting: o.waiting ?? new Set(), held: o.held };
      this.drawnSel = o.selectedStates;
      const rects = this.dirtyRects(lay, changed, selChanged.length > 0);
      if (rects) {
        for (const r of rects) this.renderer.draw(lay, this.cached.cam, this.cached.vw, this.cached.vh, o, r);
        this.counts.partial++;
        this.showRects(rects);
        return done({ partial: rects.length });
      }
    }
    this.counts.full++;
    // while the camera moves, draw a margin around the view so that the next frames can pan over it
    const moving = performance.now() - this.lastCameraMove < 150 && !w.__rafconCollect;
    const margin = moving ? 0.15 : 0;
    const sw = this.vw * (1 + 2 * margin);
    const sh = this.vh * (1 + 2 * margin);
    const pw = Math.round(sw * this.dpr);
    const ph = Math.round(sh * this.dpr);
    if (this.scene.width !== pw || this.scene.height !== ph) {
      this.scene.width = pw;
      this.scene.height = ph;
    }
    const sceneCam: Camera = { zoom: cam.zoom, x: cam.x - (margin * this.vw) / cam.zoom, y: cam.y - (margin * this.vh) / cam.zoom };
    this.renderer.collect = !!w.__rafconCollect;
    this.renderer.draw(lay, sceneCam, sw, sh, o);
    this.cached = { cam: sceneCam, margin, vw: sw, vh: sh };
    this.drawnKey = key;
    this.drawnSel = o.selectedStates;
    this.drawnExec = { active: o.active, waiting: o.waiting ?? new Set(), held: o.held };
    this.show(cam);
    if (moving) this.settleLater();
    const ms = performance.now() - t0;
    if (lay && m) this.noteFinalLayout(lay, m, ms);
    this.onFrame?.(ms);
    w.__rafconDraw = { ms, ...this.renderer.stats, zoom: cam.zoom, drawn: this.renderer.collect ? this.renderer.drawn : undefined, texts: this.renderer.collect ? this.renderer.texts : undefined };
  }

  private drawnKey = '';
  private drawnSel: Set<string> = new Set();
  private lastExecDraw = 0;
  private execTimer: ReturnType<typeof setTimeout> | null = null;
  private drawnExec: { active: Set<string>; waiting: Set<string>; held: string | null } | null = null;
  private layoutIds = new WeakMap<Layout, number>();
  private nextLayoutId = 1;

  /** Everything a scene shows besides the execution (states' status, values), as a key to compare scenes by. */
  private sceneKey(lay: Layout | null, o: DrawOptions): string {
    let id = 0;
    if (lay) {
      id = this.layoutIds.get(lay) ?? 0;
      if (!id) this.layoutIds.set(lay, (id = this.nextLayoutId++));
    }
    const bp = [...o.breakpoints].join(',') + '|' + [...(o.disabledBreakpoints ?? [])].join(',');
    return [
      // the selected states are drawn anew where they changed (dirtyRects), unless only the data flows of the
      // selection are shown: then a selection changes connections anywhere
      id, this.store.current, o.onlySelectedDataFlows ? [...o.selectedStates].join(',') : '', o.selectedConn, bp, o.problems ? this.problemsId(o.problems) : 0,
      o.showTransitions, o.showDataFlows, o.onlySelectedDataFlows, o.hover?.path, o.hoverPort ? `${o.hoverPort.node.path}|${o.hoverPort.key}` : '',
      o.band ? 'band' + Math.random() : '', o.draft ? 'draft' + Math.random() : '', this.store.replay ? `replay${this.store.replay.index}` : '', this.vw, this.vh, this.dpr,
    ].join(';');
  }

  private problemIds = new WeakMap<object, number>();
  private problemsId(p: object): number {
    let id = this.problemIds.get(p);
    if (!id) this.problemIds.set(p, (id = this.nextLayoutId++));
    return id;
  }

  private sameCamera(cam: Camera): boolean {
    const c = this.cached!;
    return c.cam.zoom === cam.zoom && c.cam.x === cam.x - (c.margin * this.vw) / cam.zoom && c.cam.y === cam.y - (c.margin * this.vh) / cam.zoom;
  }

  /**
   * The canvas rectangles to draw anew for states whose execution status changed: each state's box with room for its
   * port labels and value boxes; null when they cover so much of the view that drawing it all is as cheap.
   */
  private dirtyRects(lay: Layout, paths: string[], labelsAround = false): { x0: number; y0: number; x1: number; y1: number }[] | null {
    const c = this.cached!;
    const vx0 = c.cam.x, vy0 = c.cam.y, vx1 = c.cam.x + c.vw / c.cam.zoom, vy1 = c.cam.y + c.vh / c.cam.zoom;
    const rects: { x0: number; y0: number; x1: number; y1: number }[] = [];
    let area = 0;
    for (const p of paths) {
      const n = lay.byPath.get(p);
      if (!n) continue;
      const e = Math.max(n.w, n.h) * 0.6 + 2 * n.bw;
      // a selected state's port labels (and resize handles) reach out on every side
      const ey = labelsAround ? e : n.bw * 2;
      const r = { x0: Math.max(vx0, n.x - e), y0: Math.max(vy0, n.y - ey), x1: Math.min(vx1, n.x + n.w + e), y1: Math.min(vy1, n.y + n.h + ey) };
      if (r.x1 <= r.x0 || r.y1 <= r.y0) continue;
      rects.push(r);
      area += (r.x1 - r.x0) * (r.y1 - r.y0);
    }
    if (area > 0.3 * (vx1 - vx0) * (vy1 - vy0) || rects.length > 40) return null;
    return rects;
  }

  /** Copies rectangles of the scene onto the visible canvas (the scene was drawn at the current camera). */
  private showRects(rects: { x0: number; y0: number; x1: number; y1: number }[]) {
    const c = this.cached!;
    const z = c.cam.zoom * this.dpr;
    const mx = c.margin * this.vw * this.dpr;
    const my = c.margin * this.vh * this.dpr;
    const ctx = this.screenCtx;
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.imageSmoothingEnabled = false;
    for (const r of rects) {
      const sx = Math.floor((r.x0 - c.cam.x) * z), sy = Math.floor((r.y0 - c.cam.y) * z);
      const sw = Math.ceil((r.x1 - c.cam.x) * z) - sx, sh = Math.ceil((r.y1 - c.cam.y) * z) - sy;
      if (sw > 0 && sh > 0) ctx.drawImage(this.scene, sx, sy, sw, sh, sx - mx, sy - my, sw, sh);
    }
  }

  private drawOptions(m: MachineState | null): DrawOptions {
    const sel = new Set(this.store.selectedStatePaths());
    const sc = this.store.selection.find((s) => s.type === 'conn') as any;
    const d = this.drag;
    const shown = m ? this.store.shown(m) : null;
    return {
      selectedStates: sel,
      selectedConn: sc ? `${sc.owner}|${sc.kind}${sc.id}` : null,
      active: shown?.active ?? new Set(),
      waiting: shown?.waiting ?? new Set(),
      held: shown?.held ?? null,
      breakpoints: new Set((m?.breakpoints ?? []).filter((b) => b.enabled !== false).map((b) => b.path)),
      disabledBreakpoints: new Set((m?.breakpoints ?? []).filter((b) => b.enabled === false).map((b) => b.path)),
      problems: m ? problemMarks(m.problems) : undefined,
      showTransitions: this.store.view.showTransitions,
      showDataFlows: this.store.view.showDataFlows,
      onlySelectedDataFlows: this.store.view.onlySelectedDataFlows,
      hover: this.hover,
      hoverPort: this.hoverPort,
      band: d && d.type === 'band' ? { a: d.start, b: d.to } : null,
      draft:
        d && d.type === 'connect' && d.moved
          ? { from: { x: d.port.x, y: d.port.y }, to: d.to, kind: d.port.kind === 'income' || d.port.kind === 'outcome' ? 'transition' : 'data_flow' }
          : d && d.type === 'retarget' && d.moved
            ? { from: d.end === 'to' ? { x: d.conn.from.x, y: d.conn.from.y } : { x: d.conn.to.x, y: d.conn.to.y }, to: d.to, kind: d.conn.kind }
            : null,
      values: shown?.values,
      dpr: this.dpr,
    };
  }

  /** Whether the drawn scene covers the view of `cam` without magnifying it more than 1.6× (or shrinking below 0.7×). */
  private covers(cam: Camera): boolean {
    const c = this.cached!;
    const r = cam.zoom / c.cam.zoom;
    if (r > 1.6 || r < 0.7) return false;
    const x1 = c.cam.x + c.vw / c.cam.zoom;
    const y1 = c.cam.y + c.vh / c.cam.zoom;
    const e = 0.5 / cam.zoom;
    return cam.x >= c.cam.x - e && cam.y >= c.cam.y - e && cam.x + this.vw / cam.zoom <= x1 + e && cam.y + this.vh / cam.zoom <= y1 + e;
  }

  /** Shows the drawn scene on the visible canvas at camera `cam`. */
  private show(cam: Camera) {
    const c = this.cached!;
    const ctx = this.screenCtx;
    const r = cam.zoom / c.cam.zoom;
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    if (r !== 1 || c.cam.x !== cam.x - (c.margin * this.vw) / cam.zoom) {
      ctx.fillStyle = COLORS.background;
      ctx.fillRect(0, 0, this.canvas.width, this.canvas.height);
    }
    const dx = (c.cam.x - cam.x) * cam.zoom * this.dpr;
    const dy = (c.cam.y - cam.y) * cam.zoom * this.dpr;
    ctx.imageSmoothingEnabled = r !== 1;
    ctx.drawImage(this.scene, dx, dy, this.scene.width * r, this.scene.height * r);
  }

  /** The full-sharpness scene once the camera has come to rest. */
  private settleLater() {
    if (this.settle) clearTimeout(this.settle);
    this.settle = setTimeout(() => {
      this.settle = null;
      if (performance.now() - this.lastCameraMove < 100) return this.settleLater();
      const c = this.cached;
      const cam = this.m ? this.camera() : null;
      if (c && cam && c.margin === 0 && c.cam.zoom === cam.zoom && c.cam.x === cam.x && c.cam.y === cam.y) return;
      this.schedule(true);
    }, 120);
  }


  private firstBoxes: Map<string, [number, number, number, number]> | null = null;

  /** For the benchmarks: when the first drawing and the final layout were drawn, and how far states moved between. */
  private noteFinalLayout(lay: Layout, m: MachineState, ms: number) {
    const w = window as any;
    if (w.__rafconFinalLayout) return;
    if (!w.__rafconFirstPaint) {
      w.__rafconFirstPaint = { at: performance.now(), states: lay.nodes.length, drawMs: ms };
      this.firstBoxes = new Map(lay.nodes.map((n) => [n.path, [n.x, n.y, n.w, n.h]]));
    }
    if (m.autoWins) return;
    let jump = 0;
    const r = Math.max(lay.root.w, lay.root.h);
    for (const n of lay.nodes) {
      const b = this.firstBoxes?.get(n.path);
      if (b) jump = Math.max(jump, Math.abs(b[0] - n.x) / r, Math.abs(b[1] - n.y) / r, Math.abs(b[2] - n.w) / r, Math.abs(b[3] - n.h) / r);
    }
    w.__rafconFinalLayout = { at: performance.now(), jump };
    this.firstBoxes = null;
  }

  // ------------------------------------------------------------------ camera helpers

  focus(path: string) {
    const n = this.layout()?.byPath.get(path);
    if (!n) return;
    this.setCamera(fitRect(n.x, n.y, n.w, n.h, this.vw, this.vh));
  }

  /** Fits a canvas rectangle into the view. */
  fitBox(x: number, y: number, w: number, h: number) {
    this.setCamera(fitRect(x, y, w, h, this.vw, this.vh));
  }

  /** Centres a state; zooms to fit it when it is too small to see or larger than the view. */
  centre(path: string) {
    const n = this.layout()?.byPath.get(path);
    if (!n) return;
    const c = this.camera();
    const sw = n.w * c.zoom;
    const sh = n.h * c.zoom;
    if (sw < 60 || sh < 40 || sw > this.vw || sh > this.vh) return this.focus(path);
    // a state already in view at a readable size stays where it is
    const x0 = (n.x - c.x) * c.zoom, y0 = (n.y - c.y) * c.zoom;
    if (x0 >= 0 && y0 >= 0 && x0 + sw <= this.vw && y0 + sh <= this.vh) return;
    this.setCamera({ zoom: c.zoom, x: n.x + n.w / 2 - this.vw / 2 / c.zoom, y: n.y + n.h / 2 - this.vh / 2 / c.zoom });
  }

  // ------------------------------------------------------------------ pointer

  private local(e: MouseEvent): Pt {
    const r = this.canvas.getBoundingClientRect();
    return { x: e.clientX - r.left, y: e.clientY - r.top };
  }

  private hitAt(w: Pt): Hit {
    const lay = this.layout();
    if (!lay) return { type: 'none' };
    const h = hitTest(lay, w, this.camera().zoom, { showTransitions: this.store.view.showTransitions, showDataFlows: this.store.view.showDataFlows || this.store.view.onlySelectedDataFlows });
    // a library's content is read-only here: what is hit inside it stands for the library state
    const inside = h.type === 'state' ? h.node : h.type === 'port' ? h.port.node : h.type === 'conn' ? h.conn.owner : null;
    if (inside && (inside.inLibrary || (h.type === 'conn' && inside.showsContent))) {
      let lib: LNode = inside;
      while (lib.inLibrary && lib.parent) lib = lib.parent;
      return { type: 'state', node: lib };
    }
    return h;
  }

  private selectedConn(): LConn | null {
    const sc = this.store.selection.find((s) => s.type === 'conn') as any;
    if (!sc) return null;
    return this.layout()?.byPath.get(sc.owner)?.conns.find((c) => c.key === `${sc.kind}${sc.id}`) ?? null;
  }

  private onDown = (e: PointerEvent) => {
    this.onMenu?.(null);
    if (!this.m) return;
    try {
      this.canvas.setPointerCapture(e.pointerId);
    } catch {
      // a pointer that is not active any more (or a synthetic one): nothing to capture
    }
    this.canvas.focus();
    const sp = this.local(e);
    const w = toWorld(this.camera(), sp);
    const cam = this.camera();
    if (e.button === 1 || (e.button === 0 && e.altKey)) {
      this.drag = { type: 'pan', sx: sp.x, sy: sp.y, cam, moved: false, hit: { type: 'none' } };
      return;
    }
    if (e.button !== 0) return;
    // handles of the selected connection: its two ends (re-target), waypoints and segment midpoints
    const sc = this.selectedConn();
    if (sc) {
      const r = Math.max(sc.from.node.bw, 5 / cam.zoom);
      for (const end of ['to', 'from'] as const) {
        const p = sc[end];
        if (Math.hypot(w.x - p.x, w.y - p.y) <= r) {
          this.drag = { type: 'retarget', conn: sc, end, to: w, moved: false };
          return;
        }
      }
      const s = Math.max(sc.owner.bw / 2.25, 6 / cam.zoom);
      const pts = sc.points;
      for (let i = 2; i < pts.length - 2; i++)
        if (Math.abs(w.x - pts[i].x) <= s && Math.abs(w.y - pts[i].y) <= s) {
          this.drag = { type: 'waypoint', conn: sc, index: i - 2, insert: false, moved: false };
          return;
        }
      for (let i = 1; i < pts.length - 2; i++) {
        const mx = (pts[i].x + pts[i + 1].x) / 2;
        const my = (pts[i].y + pts[i + 1].y) / 2;
        if (Math.abs(w.x - mx) <= s / 2 && Math.abs(w.y - my) <= s / 2) {
          this.drag = { type: 'waypoint', conn: sc, index: i - 1, insert: true, moved: false };
          return;
        }
      }
    }
    // resize handles of a selected state
    for (const n of this.actions.selectedNodes()) {
      const c = cornerAt(n, w, cam.zoom);
      if (c && n.parent) {
        this.drag = { type: 'resize', node: n, corner: c, start: w };
        return;
      }
      if (c === 'se' && !n.parent) {
        this.drag = { type: 'resize', node: n, corner: c, start: w };
        return;
      }
    }
    if (e.shiftKey) {
      // rubber band selection (RAFCON: Shift + drag)
      this.drag = { type: 'band', start: w, to: w };
      return;
    }
    const hit = this.hitAt(w);
    if (hit.type === 'port') {
      if (e.ctrlKey || e.metaKey) this.drag = { type: 'portmove', port: hit.port };
      else this.drag = { type: 'connect', port: hit.port, to: w, moved: false };
      return;
    }
    if (hit.type === 'conn') {
      this.store.select([{ type: 'conn', owner: hit.conn.owner.path, kind: hit.conn.kind, id: hit.conn.id }]);
      return;
    }
    if (hit.type === 'state' && hit.node.parent) {
      const additive = e.ctrlKey || e.metaKey;
      const path = hit.node.path;
      let sel = this.store.selectedStatePaths();
      if (additive) sel = sel.includes(path) ? sel.filter((p) => p !== path) : [...sel, path];
      else if (!sel.includes(path)) sel = [path];
      this.store.select(sel.map((p) => ({ type: 'state' as const, path: p })));
      const lay = this.layout()!;
      const nodes = sel.map((p) => lay.byPath.get(p)).filter((n): n is LNode => !!n && !!n.parent);
      this.drag = { type: 'move', start: w, nodes, moved: false, hit, additive };
      return;
    }
    this.drag = { type: 'pan', sx: sp.x, sy: sp.y, cam, moved: false, hit };
  };

  /** Where a dragged state goes: a single state snaps to its siblings and parent (5 px), several move together. */
  private movedTo(nodes: LNode[], n: LNode, dx: number, dy: number): Pt {
    const rel = { x: n.rel.x + dx, y: n.rel.y + dy };
    return nodes.length === 1 ? snapMove(n, rel, 5 / this.camera().zoom) : clampedMove(n, rel);
  }

  private preview(p: Map<string, MetaPatch> | null) {
    this.store.preview = p;
    this.schedule();
  }

  private onMove = (e: PointerEvent) => {
    const sp = this.local(e);
    const cam = this.camera();
    const w = toWorld(cam, sp);
    this.pointerW = w;
    const d = this.drag;
    if (!d) {
      const lay = this.layout();
      if (!lay) return;
      const hp = portAt(lay, w, cam.zoom);
      const h = hp ? null : this.hitAt(w);
      const hn = h && h.type === 'state' ? h.node : null;
      if (hp !== this.hoverPort || hn !== this.hover) {
        this.hoverPort = hp;
        this.hover = hn;
        this.canvas.style.cursor = hp ? 'crosshair' : 'default';
        this.schedule();
      }
      return;
    }
    switch (d.type) {
      case 'pan': {
        const dx = sp.x - d.sx;
        const dy = sp.y - d.sy;
        if (Math.abs(dx) + Math.abs(dy) > 2) d.moved = true;
        this.setCamera(pan(d.cam, dx, dy));
        break;
      }
      case 'move': {
        const dx = w.x - d.start.x;
        const dy = w.y - d.start.y;
        if (!d.moved && Math.hypot(dx, dy) * cam.zoom < 3) return;
        d.moved = true;
        const pv = new Map<string, MetaPatch>();
        for (const n of d.nodes) pv.set(n.path, { relPos: this.movedTo(d.nodes, n, dx, dy), size: { x: n.w, y: n.h } });
        this.preview(pv);
        break;
      }
      case 'resize': {
        const f = resizedFrame(d.node, d.corner, w.x - d.start.x, w.y - d.start.y);
        this.preview(new Map([[d.node.path, resizePatch(d.node, f.rel, f.size)]]));
        break;
      }
      case 'connect': {
        d.to = w;
        d.moved = true;
        const lay = this.layout();
        this.hoverPort = lay ? portAt(lay, w, cam.zoom, 8, (q) => q !== d.port) : null;
        this.schedule();
        break;
      }
      case 'portmove': {
        const n = d.port.node;
        const pos = portMovePosition(n, { x: w.x - n.x, y: w.y - n.y });
        this.preview(new Map([[n.path, { ports: { [d.port.key]: pos } }]]));
        break;
      }
      case 'band':
        d.to = w;
        this.schedule();
        break;
      case 'retarget': {
        d.to = w;
        d.moved = true;
        const lay = this.layout();
        const other = d.end === 'to' ? d.conn.from : d.conn.to;
        this.hoverPort = lay ? portAt(lay, w, cam.zoom, 8, (q) => q !== other) : null;
        this.schedule();
        break;
      }
      case 'waypoint': {
        d.moved = true;
        const c = d.conn;
        const wps = c.points.slice(2, c.points.length - 2).map((p) => ({ x: p.x - c.owner.x, y: p.y - c.owner.y }));
        const local = { x: w.x - c.owner.x, y: w.y - c.owner.y };
        if (d.insert) wps.splice(d.index, 0, local);
        else wps[d.index] = local;
        this.preview(new Map([[c.owner.path, { waypoints: { [c.key]: wps } }]]));
        break;
      }
    }
  };

  private commit(p: Promise<boolean>) {
    this.store.clearPreviewOnEdit = true;
    p.then((ok) => {
      if (!ok) {
        this.store.clearPreviewOnEdit = false;
        this.preview(null);
      }
    });
  }

  private onUp = (e: PointerEvent) => {
    const d = this.drag;
    this.drag = null;
    const m = this.m;
    if (!d || !m) return;
    const sp = this.local(e);
    const w = toWorld(this.camera(), sp);
    switch (d.type) {
      case 'retarget': {
        this.hoverPort = null;
        const lay = this.layout();
        if (!d.moved || !lay) break;
        const c = d.conn;
        const keep = d.end === 'to' ? c.from : c.to;
        const target = portAt(lay, w, this.camera().zoom, 8, (q) => q !== keep);
        if (!target) break;
        const r = d.end === 'to' ? connectEdit(c.from, target) : connectEdit(target, c.to);
        if ('error' in r) {
          this.store.toast('error', `connection refused: ${r.error}`);
          this.store.changed();
          break;
        }
        const e = r.edit as Record<string, any>;
        if (e.container !== c.owner.path) {
          this.store.toast('error', 'a connection can only be moved to ports in the same container');
          this.store.changed();
          break;
        }
        const op = c.kind === 'transition' ? 'modify_transition' : 'modify_data_flow';
        this.store.edit(m.id, { ...e, op, id: c.id } as any);
        break;
      }
      case 'band': {
        const lay = this.layout();
        if (!lay) break;
        const x0 = Math.min(d.start.x, w.x), x1 = Math.max(d.start.x, w.x), y0 = Math.min(d.start.y, w.y), y1 = Math.max(d.start.y, w.y);
        const zoom = this.camera().zoom;
        const picked: string[] = [];
        // the outermost drawn states that lie completely inside the band
        const visit = (n: LNode) => {
          for (const c of n.children) {
            if (Math.min(c.w, c.h) * zoom < 5) continue;
            if (c.x >= x0 && c.y >= y0 && c.x + c.w <= x1 && c.y + c.h <= y1) picked.push(c.path);
            else if (c.x < x1 && c.y < y1 && c.x + c.w > x0 && c.y + c.h > y0) visit(c);
          }
        };
        visit(lay.root);
        this.store.select(picked.map((p) => ({ type: 'state' as const, path: p })));
        break;
      }
      case 'pan':
        if (!d.moved) {
          if (d.hit.type === 'state') this.store.select([{ type: 'state', path: d.hit.node.path }]);
          else this.store.select([]);
        }
        break;
      case 'move': {
        if (!d.moved) {
          const path = d.hit.type === 'state' ? d.hit.node.path : null;
          if (path && !d.additive) this.store.select([{ type: 'state', path }]);
          break;
        }
        const dx = w.x - d.start.x;
        const dy = w.y - d.start.y;
        const edits = d.nodes.map((n) => moveEdit(n, this.movedTo(d.nodes, n, dx, dy)));
        this.commit(this.store.edit(m.id, edits.length === 1 ? edits[0] : { op: 'batch', edits: edits as any }));
        break;
      }
      case 'resize': {
        const f = resizedFrame(d.node, d.corner, w.x - d.start.x, w.y - d.start.y);
        this.commit(this.store.edit(m.id, resizeEdit(d.node, f.rel, f.size)));
        break;
      }
      case 'connect': {
        const lay = this.layout();
        this.hoverPort = null;
        if (!d.moved || !lay) {
          this.store.select([{ type: 'state', path: d.port.node.path }]);
          break;
        }
        const target = portAt(lay, w, this.camera().zoom, 8, (q) => q !== d.port);
        if (!target) {
          this.schedule();
          break;
        }
        const r = connectEdit(d.port, target);
        if ('error' in r) {
          this.store.toast('error', `connection refused: ${r.error}`);
          this.store.changed();
        } else this.store.edit(m.id, r.edit);
        this.schedule();
        break;
      }
      case 'portmove': {
        const n = d.port.node;
        this.commit(this.store.edit(m.id, portMoveEdit(d.port, { x: w.x - n.x, y: w.y - n.y })));
        break;
      }
      case 'waypoint': {
        if (!d.moved) break;
        const c = d.conn;
        let wps = c.points.slice(2, c.points.length - 2).map((p) => ({ x: p.x - c.owner.x, y: p.y - c.owner.y }));
        const local = { x: w.x - c.owner.x, y: w.y - c.owner.y };
        if (d.insert) wps.splice(d.index, 0, local);
        else wps[d.index] = local;
        // releasing a waypoint on the straight line through its neighbours deletes it (RAFCON 5.1)
        const all = [c.points[1], ...wps.map((p) => ({ x: p.x + c.owner.x, y: p.y + c.owner.y })), c.points[c.points.length - 2]];
        const i = d.index + 1;
        const a = all[i - 1], b = all[i + 1], q = all[i];
        const dist = Math.abs((b.x - a.x) * (a.y - q.y) - (a.x - q.x) * (b.y - a.y)) / (Math.hypot(b.x - a.x, b.y - a.y) || 1);
        if (dist < Math.max(4 * c.lw, 3 / this.camera().zoom)) wps = wps.filter((_, k) => k !== d.index);
        this.commit(this.store.edit(m.id, waypointsEdit(c.owner, c.key, wps)));
        break;
      }
    }
    this.schedule();
  };

  private onWheel = (e: WheelEvent) => {
    e.preventDefault();
    const sp = this.local(e);
    this.setCamera(zoomAt(this.camera(), sp, wheelFactor(e.deltaMode === 1 ? e.deltaY * 33 : e.deltaY)));
  };

  private onDbl = (e: MouseEvent) => {
    const w = toWorld(this.camera(), this.local(e));
    const h = this.hitAt(w);
    if (h.type === 'state') {
      this.store.select([{ type: 'state', path: h.node.path }]);
      this.focus(h.node.path);
    } else if (h.type === 'port') this.focus(h.port.node.path);
  };

  private onContext = (e: MouseEvent) => {
    e.preventDefault();
    const sp = this.local(e);
    const w = toWorld(this.camera(), sp);
    const hit = this.hitAt(w);
    if (hit.type === 'state' && !this.store.selectedStatePaths().includes(hit.node.path)) this.store.select([{ type: 'state', path: hit.node.path }]);
    if (hit.type === 'conn') this.store.select([{ type: 'conn', owner: hit.conn.owner.path, kind: hit.conn.kind, id: hit.conn.id }]);
    this.onMenu?.({ x: sp.x, y: sp.y, world: w, hit });
  };

  private onDrop = (e: DragEvent) => {
    e.preventDefault();
    const m = this.m;
    const lay = this.layout();
    const raw = e.dataTransfer?.getData('application/x-rafcon');
    if (!m || !lay || !raw) return;
    const w = toWorld(this.camera(), this.local(e));
    const target = containerAt(lay, w, this.camera().zoom);
    if (!target) return this.store.toast('error', 'drop into a container state');
    const item = JSON.parse(raw);
    if (item.kind === 'state') this.actions.addState(item.state_type, w, target);
    else if (item.kind === 'library') {
      const s = 0.2 * Math.min(target.w, target.h);
      const rel = { x: Math.max(target.bw, Math.min(target.w - target.bw - s, w.x - target.x - s / 2)), y: Math.max(target.bw, Math.min(target.h - target.bw - s, w.y - target.y - s / 2)) };
      this.store.cmd('insert_library', { machine_id: m.id, parent: target.path, library_path: item.library_path, library_name: item.library_name, meta: patchMeta({}, { relPos: rel, size: { x: s, y: s } }) });
    }
  };
}

/** The members of one set that the other lacks, both ways. */
function diffSets(a: Set<string>, b: Set<string>): string[] {
  if (a === b) return [];
  const out: string[] = [];
  for (const p of a) if (!b.has(p)) out.push(p);
  for (const p of b) if (!a.has(p)) out.push(p);
  return out;
}

/** The states whose execution status changed between two scenes (entered, left, held before). */
export function execChanges(prev: { active: Set<string>; waiting: Set<string>; held: string | null }, next: { active: Set<string>; waiting?: Set<string>; held: string | null }): string[] {
  const out = new Set<string>();
  const diff = (a: Set<string>, b: Set<string>) => {
    if (a === b) return;
    for (const p of a) if (!b.has(p)) out.add(p);
    for (const p of b) if (!a.has(p)) out.add(p);
  };
  diff(prev.active, next.active);
  diff(prev.waiting, next.waiting ?? new Set());
  if (prev.held !== next.held) {
    if (prev.held) out.add(prev.held);
    if (next.held) out.add(next.held);
  }
  return [...out];
}
