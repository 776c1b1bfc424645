// The client's copy of the server's world (machines, execution, logs, globals) and the GUI state around it.
import { quickLayout } from './autolayout';
import { computeLayout, defaultPortPositions, needsAutoLayout, updateLayout, replaceStateAt, stateAt, type LNode, type Layout } from './layout';
import { patchMeta, type MetaPatch } from './meta';
import { replayAt, type Replay, type Shown } from './replay';
import type { Camera } from './view';

export type { Run, RunItem } from './run';
import type { CommandFields, CommandName, CommandResults } from '../net/client';
import type { PortValues, Run, RunItem } from './run';
import { isContainer, type Breakpoint, type Edit, type ExecutionInfo, type Json, type LibraryRef, type MachineInfo, type Model, type DialogRequest, type OperatorDialog, type Problem, type ServerEvent, type ServerMessage, type Snapshot, type State } from './types';

export interface LogLine {
  seq: number;
  machine_id: string | null;
  path: string | null;
  level: string;
  logger: string;
  message: string;
  time: string | number | null;
}

/** An edit in effect in the modification history (docs/protocol.md, MACHINE `modifications`). */
export interface ModRecord {
  id: number;
  by: string;
  description: string;
}

const marks = new WeakMap<Problem[], Map<string, Problem['severity']>>();

/** The worst severity of each state's problems, by state path (shared while the list is the same). */
export function problemMarks(problems: Problem[]): Map<string, Problem['severity']> {
  let m = marks.get(problems);
  if (!m) {
    m = new Map();
    for (const p of problems) if (p.state_path && m.get(p.state_path) !== 'error') m.set(p.state_path, p.severity);
    marks.set(problems, m);
  }
  return m;
}

export interface MachineState {
  id: string;
  path: string | null;
  dirty: boolean;
  model: Model;
  execution: ExecutionInfo;
  breakpoints: Breakpoint[];
  /** this user's own edits to undo (the next undo last) and undone edits (the next redo last) */
  undo: string[];
  redo: string[];
  /** what the server's checks find in the machine, kept current while it is edited */
  problems: Problem[];
  /** states running (status ACTIVE or EXECUTE_CHILDREN) */
  active: Set<string>;
  /** states that finished and wait for their successor to be chosen (status WAIT_FOR_NEXT_STATE) */
  waiting: Set<string>;
  /** the state the engine holds before (breakpoint, step, run to) */
  held: string | null;
  /** the hold is a breakpoint's (else a step or run to) */
  heldAtBreakpoint: boolean;
  /** latest port values by state path */
  values: PortValues;
  runs: Run[];
  /** the modification history: every edit in effect, of every user, oldest first */
  mods: ModRecord[];
  auto: Map<string, MetaPatch> | null;
  autoWins: boolean;
  /** the automatic layout was written into the model (or must not be) */
  autoDone: boolean;
  camera: Camera | null;
  /** the user zoomed or panned (else the view keeps fitting the root) */
  cameraByUser?: boolean;
  cameraFit?: string;
  modelVersion: number;
  /** the newest edit changed no geometry (model version, scope): the layout is patched, not computed anew */
  cheapEdit?: { version: number; scope: string } | null;
  /** the automatic layout is being stored in several batches */
  storingAuto?: boolean;
}

export type SelItem = { type: 'state'; path: string } | { type: 'conn'; owner: string; kind: 'transition' | 'data_flow'; id: number };

export interface Toast {
  id: number;
  kind: 'error' | 'info';
  text: string;
}

export interface ViewModes {
  showTransitions: boolean;
  showDataFlows: boolean;
  onlySelectedDataFlows: boolean;
}

/** Sends a command to the server; resolves with its result (rejects with the error reply). */
export type Sender = <C extends CommandName>(cmd: C, fields: CommandFields<C>) => Promise<CommandResults[C]>;

const MAX_LOG = 5000;

export class Store {
  version = 0;
  status: string = 'connecting';
  attempt = 0;
  role: string | undefined;
  /** the name this client gives the server (hello's `client`) */
  clientName = 'rafcon-rs gui';
  /** the session's user as the server names it (the token's name, else `clientName`): whose edits it undoes */
  user: string | undefined;
  /** who this client is in the modification history */
  get me(): string {
    return this.user ?? this.clientName;
  }
  machines = new Map<string, MachineState>();
  order: string[] = [];
  current: string | null = null;
  selection: SelItem[] = [];
  view: ViewModes = { showTransitions: true, showDataFlows: true, onlySelectedDataFlows: false };
  globals: Record<string, Json> = {};
  libraries: LibraryRef[] = [];
  /** questions of running states waiting for an answer, oldest first */
  questions: OperatorDialog[] = [];
  logs: LogLine[] = [];
  toasts: Toast[] = [];
  preview: Map<string, MetaPatch> | null = null;
  /** a drag was committed: drop its preview once the server's edit event arrives */
  clearPreviewOnEdit = false;
  lastSeq = 0;
  /** a finished run replayed on the canvas (instead of the live execution) */
  replay: Replay | null = null;
  /** the open / save-as dialog being shown */
  dialog: DialogRequest | null = null;
  /** a second client's identity that made the latest edit */
  private listeners = new Set<() => void>();
  private layoutCache = new Map<string, { v: number; pv: Map<string, MetaPatch> | null; auto: unknown; layout: Layout }>();
  private toastId = 0;
  send: Sender = () => Promise.reject(new Error('not connected'));

  subscribe = (f: () => void) => {
    this.listeners.add(f);
    return () => this.listeners.delete(f);
  };

  getVersion = () => this.version;

  private notifyPending = false;
  /** the listeners are told about a change of the user's own (answer at once) rather than a burst of events */
  urgent = false;

  /** Marks the store as changed and tells the listeners (React, the canvas) at once: for the user's own actions. */
  changed() {
    this.version++;
    this.notifyPending = false;
    this.urgent = true;
    for (const f of this.listeners) f();
    this.urgent = false;
  }

  /** Marks the store as changed; listeners are told once per animation frame at most (bursts of server events). */
  changedSoon() {
    this.version++;
    if (this.notifyPending) return;
    this.notifyPending = true;
    const run = () => {
      if (!this.notifyPending) return;
      this.notifyPending = false;
      for (const f of this.listeners) f();
    };
    if (typeof requestAnimationFrame === 'function' && typeof document !== 'undefined' && !document.hidden) requestAnimationFrame(run);
    else setTimeout(run, 0);
  }

  // ---------------------------------------------------------------- server messages

  handleMessage(msg: Exclude<ServerMessage, { type: 'reply' }>) {
    if (msg.type === 'snapshot') this.applySnapshot(msg);
    else if (msg.type === 'event') this.applyEvent(msg.event, msg.seq);
    else if (msg.type === 'lagged') this.toast('info', 'the link lagged behind; resynchronising');
    this.changedSoon();
  }

  setStatus(s: string, attempt: number, role?: string, user?: string) {
    this.status = s;
    this.attempt = attempt;
    if (role) this.role = role;
    if (user) this.user = user;
    this.changed();
  }

  private machineFrom(info: MachineInfo, prev?: MachineState): MachineState {
    return {
      id: info.machine_id,
      path: info.path,
      dirty: info.dirty,
      model: info.model,
      execution: { ...info.execution },
      breakpoints: info.breakpoints,
      undo: info.undo,
      redo: info.redo,
      problems: info.problems,
      active: new Set(info.execution.active_states),
      waiting: new Set(),
      // where execution holds (protocol.md: execution.held = {path, breakpoint} or null)
      held: info.execution.held?.path ?? null,
      heldAtBreakpoint: !!info.execution.held?.breakpoint,
      values: prev?.values ?? new Map(),
      runs: prev?.runs ?? [],
      mods: info.modifications ?? [],
      auto: null,
      autoWins: false,
      autoDone: false,
      camera: prev?.camera ?? null,
      cameraByUser: prev?.cameraByUser,
      modelVersion: (prev?.modelVersion ?? 0) + 1,
    };
  }

  applySnapshot(s: Snapshot) {
    this.lastSeq = s.seq;
    const next = new Map<string, MachineState>();
    for (const m of s.machines) next.set(m.machine_id, this.machineFrom(m, this.machines.get(m.machine_id)));
    this.machines = next;
    this.order = s.machines.map((m) => m.machine_id);
    if (!this.current || !next.has(this.current)) this.current = this.order[0] ?? null;
    this.globals = { ...s.global_variables };
    this.libraries = s.libraries;
    this.questions = [...s.dialogs];
    this.pruneSelection();
    for (const m of next.values()) this.checkAutoLayout(m);
  }

  applyEvent(e: ServerEvent, seq: number) {
    this.lastSeq = seq;
    if (e.kind === 'global_variable') {
      if (e.deleted) delete this.globals[e.name];
      else this.globals[e.name] = e.value ?? null;
      this.globals = { ...this.globals };
      return;
    }
    if (e.kind === 'machine_opened') {
      const m = this.machineFrom(e.machine, this.machines.get(e.machine.machine_id));
      this.machines.set(m.id, m);
      if (!this.order.includes(m.id)) this.order.push(m.id);
      this.current = m.id;
      this.checkAutoLayout(m);
      return;
    }
    if (e.kind === 'dialog') {
      this.questions = [...this.questions.filter((q) => q.id !== e.dialog.id), e.dialog];
      return;
    }
    if (e.kind === 'dialog_closed') {
      this.questions = this.questions.filter((q) => q.id !== e.id);
      return;
    }
    const m = this.machines.get(e.machine_id);
    if (!m) return;
    switch (e.kind) {
      case 'machine_closed':
        if (this.replay?.machine === m.id) this.replay = null;
        this.machines.delete(m.id);
        this.order = this.order.filter((id) => id !== m.id);
        if (this.current === m.id) this.current = this.order[0] ?? null;
        break;
      case 'edit':
        this.applyEditEvent(m, e, seq);
        break;
      case 'saved':
        m.dirty = false;
        m.path = e.path;
        break;
      case 'execution_mode':
        m.execution = { ...m.execution, mode: e.mode, mode_number: e.mode_number };
        if (e.mode === 'FINISHED') clearStatus(m);
        // a resumed (or stopped) execution no longer holds anywhere
        if (e.mode !== 'PAUSED' && e.mode !== 'STEP_MODE') m.held = null;
        break;
      case 'run_started': {
        // a live run is shown live
        if (this.replay?.machine === m.id) this.replay = null;
        m.execution = { ...m.execution, run_id: e.run_id };
        for (const v of m.values.values()) delete v.outcome;
        clearStatus(m);
        m.runs = [...m.runs, { run_id: e.run_id ?? `run${m.runs.length + 1}`, started: Date.now(), finished: null, outcome: null, items: [] }];
        break;
      }
      case 'run_finished': {
        clearStatus(m);
        const r = m.runs.find((x) => x.run_id === e.run_id);
        if (r) {
          r.finished = Date.now();
          r.outcome = e.outcome;
        }
        m.runs = [...m.runs];
        break;
      }
      case 'state_entered': {
        setStatus(m, e.path, e.status ?? 2);
        if (m.held === e.path) m.held = null;
        m.values.set(e.path, { ...(m.values.get(e.path) ?? {}), inputs: e.inputs });
        this.pushRunItem(m, { seq, type: 'call', path: e.path, name: e.name, data: e.inputs, time: Date.now() }, e.run_id ?? undefined);
        break;
      }
      case 'state_left': {
        setStatus(m, e.path, 4);
        m.values.set(e.path, { ...(m.values.get(e.path) ?? {}), outputs: e.outputs, outcome: e.outcome });
        const st = stateAt(m.model.root, e.path);
        this.pushRunItem(m, { seq, type: 'return', path: e.path, name: st?.name ?? e.path, data: e.outputs, outcome: e.outcome, time: Date.now() });
        break;
      }
      case 'state_status':
        setStatus(m, e.path, e.status);
        break;
      case 'breakpoint_hit':
        m.held = e.path;
        m.heldAtBreakpoint = true;
        this.toast('info', `breakpoint: execution holds before ${this.stateName(m, e.path)}`);
        break;
      case 'held':
        m.held = e.path;
        m.heldAtBreakpoint = e.breakpoint;
        break;
      case 'breakpoints':
        m.breakpoints = e.breakpoints;
        break;
      case 'problems':
        m.problems = e.problems;
        break;
      case 'log':
        // appended in place (a copy per line costs too much while a machine logs a lot)
        this.logs.push({ seq, machine_id: e.machine_id, path: e.path, level: e.level, logger: e.logger, message: e.message, time: e.time ?? null });
        if (this.logs.length > MAX_LOG + 500) this.logs.splice(0, this.logs.length - MAX_LOG);
        break;
    }
  }

  private pushRunItem(m: MachineState, item: RunItem, runId?: string) {
    let r = runId ? m.runs.find((x) => x.run_id === runId) : m.runs[m.runs.length - 1];
    if (!r) {
      r = { run_id: runId ?? `run${m.runs.length + 1}`, started: Date.now(), finished: null, outcome: null, items: [] };
      m.runs = [...m.runs, r];
    }
    r.items.push(item);
    m.runs = [...m.runs];
  }

  stateName(m: MachineState, path: string): string {
    return stateAt(m.model.root, path)?.name ?? path;
  }

  /** An `edit` event: replace the subtree at `scope` with the state it carries. */
  applyEditEvent(m: MachineState, e: Extract<ServerEvent, { kind: 'edit' }>, seq: number) {
    if (e.scope === null) {
      m.model = { ...m.model, meta: e.model_meta };
      if (e.state) m.model = { ...m.model, root: e.state };
    } else if (e.state) {
      const st = e.state;
      if (e.scope === m.model.root.id || !e.scope.includes('/')) m.model = { ...m.model, root: st };
      else m.model = { ...m.model, root: replaceStateAt(m.model.root, e.scope, st) };
    }
    m.dirty = e.dirty;
    // the modification history follows from the events (docs/protocol.md, `edit`): every user's edits in effect,
    // and this user's own undo and redo lists, whose lengths are the server's undo_count and redo_count
    const d = e.description;
    if (e.change === 'undo') m.mods = m.mods.filter((x) => x.id !== e.entry);
    else m.mods = [...m.mods, { id: e.entry, by: e.by, description: d }];
    if (e.by === this.me) {
      if (e.change === 'undo') {
        m.undo = m.undo.slice(0, -1);
        m.redo = [...m.redo, d];
      } else if (e.change === 'redo') {
        m.redo = m.redo.slice(0, -1);
        m.undo = [...m.undo, d];
      } else {
        m.undo = [...m.undo, d];
        m.redo = [];
      }
      const fit = (l: string[], n: number) => (l.length > n ? l.slice(l.length - n) : [...Array(n - l.length).fill('(earlier edit)'), ...l]);
      m.undo = fit(m.undo, e.undo_count);
      m.redo = fit(m.redo, e.redo_count);
    }
    if (this.clearPreviewOnEdit) {
      this.clearPreviewOnEdit = false;
      this.preview = null;
    }
    m.modelVersion++;
    // an edit that changes no geometry (a rename, a script…) patches the layout instead of computing it anew
    const op = (e.edit as { op?: string } | undefined)?.op;
    m.cheapEdit = e.change !== 'undo' && op && GEOMETRY_FREE_EDITS.has(op) && typeof e.scope === 'string' ? { version: m.modelVersion, scope: e.scope } : null;
    this.pruneSelection();
    this.checkAutoLayout(m);
  }

  // ---------------------------------------------------------------- layout

  checkAutoLayout(m: MachineState) {
    if (m.autoDone) {
      if (m.autoWins && !m.storingAuto && !needsAutoLayout(m.model.root)) {
        m.auto = null;
        m.autoWins = false;
      }
      return;
    }
    m.autoDone = true;
    if (!needsAutoLayout(m.model.root)) return;
    // the layered layout is computed at once, so the first drawing is already the final one; an editor stores it
    m.autoWins = true;
    const t0 = typeof performance !== 'undefined' ? performance.now() : 0;
    m.auto = quickLayout(m.model.root);
    if (typeof window !== 'undefined') (window as unknown as { __rafconAutoLayoutMs?: number }).__rafconAutoLayoutMs = performance.now() - t0;
    m.modelVersion++;
    // stored after the first drawing (building and sending 5,000 set_meta edits would delay it)
    if (this.role === 'editor') afterPaint(() => this.writeAutoLayout(m, m.auto, true));
  }

  /** Lays out the current machine anew (RAFCON's "Auto Layout"), as one undoable edit. */
  autoLayoutNow(machineId: string) {
    const m = this.machines.get(machineId);
    if (!m) return;
    this.writeAutoLayout(m, quickLayout(m.model.root));
  }

  /**
   * One undoable batch of set_meta edits that stores an automatic layout as RAFCON would (meta_data.json): frames,
   * name boxes, the ports at RAFCON's default places for the new size, and the routed waypoints (others cleared).
   */
  writeAutoLayout(m: MachineState, patches: Map<string, MetaPatch> | null = m.auto, onOpen = false) {
    if (!patches) return;
    const edits: Edit[] = [];
    const walk = (s: State, path: string) => {
      const p = patches.get(path);
      if (p) {
        const full: MetaPatch = { ...p, ports: {}, waypoints: {} };
        if (p.size) for (const [k, pos] of defaultPortPositions(s, p.size.x, p.size.y)) full.ports![k] = pos;
        if (isContainer(s)) {
          for (const t of Object.values(s.kind.transitions)) full.waypoints![`transition${t.id}`] = p.waypoints?.[`transition${t.id}`] ?? [];
          for (const f of Object.values(s.kind.data_flows)) full.waypoints![`data_flow${f.id}`] = [];
        }
        edits.push({ op: 'set_meta', path, meta: patchMeta(s.meta, full) });
      }
      if ('states' in s.kind) for (const c of Object.values(s.kind.states)) walk(c, `${path}/${c.id}`);
    };
    walk(m.model.root, m.model.root.id);
    if (!edits.length) return;
    // one batch as long as it stays well below the server's limit on a command (16 MB, docs/protocol.md); a bigger
    // machine's layout (20,000 states) is sent as several batches, one after the other
    const batches = chunkEdits(edits, AUTO_LAYOUT_BATCH_CHARS);
    // while the batches arrive, the automatic layout stays what is shown (a half-stored machine would jump)
    m.storingAuto = batches.length > 1;
    void (async () => {
      let ok = true;
      for (const b of batches) if (!(ok = await this.edit(m.id, b.length === 1 ? b[0] : { op: 'batch', edits: b }, onOpen))) break;
      if (m.storingAuto) {
        m.storingAuto = false;
        this.checkAutoLayout(m);
        m.modelVersion++;
        this.changed();
      }
      if (ok && !onOpen) this.toast('info', `laid out ${edits.length} states automatically`);
    })();
  }

  layout(m: MachineState): Layout {
    const c = this.layoutCache.get(m.id);
    const pv = this.current === m.id ? this.preview : null;
    if (c && c.v === m.modelVersion && c.pv === pv && c.auto === m.auto) return c.layout;
    const cheap = m.cheapEdit;
    if (c && !pv && !c.pv && c.auto === m.auto && cheap && cheap.version === m.modelVersion && c.v === m.modelVersion - 1) {
      const layout = patchLayout(c.layout, m.model.root, cheap.scope);
      this.layoutCache.set(m.id, { v: m.modelVersion, pv, auto: m.auto, layout });
      return layout;
    }
    const t0 = performance.now();
    const opts = { preview: pv ?? undefined, auto: m.auto, autoOverridesStored: m.autoWins, libraryContent: this.libraryContent };
    // while dragging, only the containers of the dragged states are rebuilt
    const layout = pv && c && c.v === m.modelVersion && c.auto === m.auto ? updateLayout(c.layout, opts) : computeLayout(m.model.root, opts);
    if (typeof window !== 'undefined') (window as unknown as { __rafconLayoutMs?: number }).__rafconLayoutMs = performance.now() - t0;
    this.layoutCache.set(m.id, { v: m.modelVersion, pv, auto: m.auto, layout });
    return layout;
  }

  private libraries_ = new Map<string, State | null>();

  /** The content of a library state (fetched once with get_library_content; null until it has arrived). */
  libraryContent = (lib: State): State | null => {
    if (lib.kind.type !== 'library') return null;
    const key = `${lib.kind.library_path}/${lib.kind.library_name}`;
    if (this.libraries_.has(key)) return this.libraries_.get(key) ?? null;
    this.libraries_.set(key, null);
    this.send('get_library_content', { library_path: lib.kind.library_path, library_name: lib.kind.library_name }).then(
      (r) => {
        if (!r?.state) return;
        this.libraries_.set(key, r.state as State);
        for (const m of this.machines.values()) m.modelVersion++;
        this.changed();
      },
      () => {},
    );
    return null;
  };

  setPreview(p: Map<string, MetaPatch> | null) {
    this.preview = p;
    this.changed();
  }

  // ---------------------------------------------------------------- GUI state

  get machine(): MachineState | null {
    return this.current ? this.machines.get(this.current) ?? null : null;
  }

  // ---------------------------------------------------------------- replay

  /** What the canvas, the tree and the state editor show of a machine's execution: live, or the replayed point. */
  shown(m: MachineState): Shown {
    const r = this.replay;
    if (r && r.machine === m.id) return replayAt(r.items, r.index);
    return m;
  }

  /** Replays a finished run from its history items, starting at its first item. */
  startReplay(machine: string, run: string, label: string, items: RunItem[]) {
    if (!items.length) return;
    this.replay = { machine, run, label, items, index: 0 };
    this.replayTo(0);
  }

  /** Shows the replayed run at item `index` (clamped) and selects that item's state. */
  replayTo(index: number) {
    const r = this.replay;
    if (!r) return;
    r.index = Math.max(0, Math.min(index, r.items.length - 1));
    this.replay = { ...r };
    const path = r.items[r.index].path;
    const m = this.machines.get(r.machine);
    this.selection = m && stateAt(m.model.root, path) ? [{ type: 'state', path }] : [];
    this.changed();
  }

  endReplay() {
    this.replay = null;
    this.changed();
  }

  select(items: SelItem[]) {
    this.selection = items;
    this.changed();
    this.onSelect?.(this.current, items);
  }

  /** told about the user's selections (the windows of one user follow each other's selection) */
  onSelect: ((machine: string | null, items: SelItem[]) => void) | null = null;

  /** A selection made in another window of this user: shown here too (not passed on again). */
  selectFromElsewhere(machine: string | null, items: SelItem[]) {
    if (machine && this.machines.has(machine)) this.current = machine;
    this.selection = items;
    this.pruneSelection();
    this.changed();
  }

  selectedStatePaths(): string[] {
    return this.selection.filter((s): s is { type: 'state'; path: string } => s.type === 'state').map((s) => s.path);
  }

  private pruneSelection() {
    const m = this.machine;
    if (!m) {
      this.selection = [];
      return;
    }
    const lay = computeLayoutLight(m);
    this.selection = this.selection.filter((s) => (s.type === 'state' ? !!stateAt(m.model.root, s.path) : lay(s)));
  }

  setView(v: Partial<ViewModes>) {
    this.view = { ...this.view, ...v };
    this.changed();
  }

  toast(kind: 'error' | 'info', text: string) {
    const id = ++this.toastId;
    this.toasts = [...this.toasts, { id, kind, text }];
    setTimeout(() => {
      this.toasts = this.toasts.filter((t) => t.id !== id);
      this.changed();
    }, kind === 'error' ? 8000 : 4000);
  }

  // ---------------------------------------------------------------- commands

  /** The role of this client's token allows model edits (editor) / execution control (operator, editor). */
  get canEdit(): boolean {
    return this.role === undefined || this.role === 'editor';
  }

  get canOperate(): boolean {
    return this.role !== 'viewer';
  }

  /** Sends an edit; a refusal is shown with the server's reason. Resolves true when applied. */
  /** `layout`: the automatic layout of a machine opened without one (the server keeps a clean machine clean). */
  async edit(machineId: string, edit: Edit, layout = false): Promise<boolean> {
    if (!this.canEdit) {
      this.toast('error', `read-only: the role ${this.role} cannot change the machine`);
      this.changed();
      return false;
    }
    try {
      await this.send('edit', layout ? { machine_id: machineId, edit, layout: true } : { machine_id: machineId, edit });
      return true;
    } catch (err) {
      this.toast('error', `${describeEdit(edit)} refused: ${errorText(err)}`);
      this.changed();
      return false;
    }
  }

  /** Sends a command; an error reply is shown, and the result is then undefined. */
  async cmd<C extends CommandName>(cmd: C, fields: CommandFields<C>): Promise<CommandResults[C] | undefined> {
    try {
      return await this.send(cmd, fields);
    } catch (err) {
      this.toast('error', `${cmd}: ${errorText(err)}`);
      this.changed();
      return undefined;
    }
  }
}

/** The most JSON text an automatic layout sends in one batch. */
const AUTO_LAYOUT_BATCH_CHARS = 6_000_000;

/** Edits in consecutive groups of at most `maxChars` characters of JSON each (an edit larger than that alone). */
export function chunkEdits(edits: Edit[], maxChars: number): Edit[][] {
  const out: Edit[][] = [];
  let cur: Edit[] = [];
  let size = 0;
  for (const e of edits) {
    const n = JSON.stringify(e).length + 1;
    if (cur.length && size + n > maxChars) {
      out.push(cur);
      cur = [];
      size = 0;
    }
    cur.push(e);
    size += n;
  }
  if (cur.length) out.push(cur);
  return out;
}

/** Edits that change what states are called or do, not where anything is drawn. */
const GEOMETRY_FREE_EDITS = new Set(['set_name', 'set_description', 'set_script', 'set_semantic_data', 'set_runtime_value']);

/**
 * The layout after an edit that changed no geometry inside `scope`: the same nodes (a new layout object, so that the
 * canvas draws it anew), those in the scope pointing at the new states.
 */
export function patchLayout(l: Layout, root: State, scope: string): Layout {
  const top = l.byPath.get(scope);
  if (!top) return l;
  const stack: LNode[] = [top];
  while (stack.length) {
    const n = stack.pop()!;
    if (n.inLibrary) continue;
    const s = stateAt(root, n.path);
    if (s) n.state = s;
    for (const c of n.children) stack.push(c);
  }
  return { ...l };
}

/** Runs `f` once the next frame has been drawn (in a browser), else after the current task. */
function afterPaint(f: () => void) {
  if (typeof requestAnimationFrame === 'undefined') queueMicrotask(f);
  // two frames: the canvas may be mounted only in the next one
  else requestAnimationFrame(() => requestAnimationFrame(() => setTimeout(f, 0)));
}

/**
 * The engine mode as the GUI shows it: "run to" (RUN_TO_SELECTED_STATE) only while it runs to the target; once the
 * execution holds there it is paused, as in RAFCON.
 */
export function shownMode(m: MachineState): string {
  const mode = m.execution.mode;
  if (m.held && (mode === 'RUN_TO_SELECTED_STATE' || mode === 'RUN_SELECTED_STATE')) return 'PAUSED';
  return mode;
}

/** RAFCON's state status (spec 5.14): 1 INACTIVE, 2 ACTIVE, 3 EXECUTE_CHILDREN, 4 WAIT_FOR_NEXT_STATE. */
export function setStatus(m: MachineState, path: string, status: number) {
  const a = new Set(m.active);
  const w = new Set(m.waiting);
  a.delete(path);
  w.delete(path);
  if (status === 2 || status === 3) a.add(path);
  else if (status === 4) w.add(path);
  if (status !== 2 && status !== 3) {
    // a state that is not running any more has no running or waiting descendants either
    const pre = `${path}/`;
    for (const p of a) if (p.startsWith(pre)) a.delete(p);
    for (const p of w) if (p.startsWith(pre)) w.delete(p);
  }
  m.active = a;
  m.waiting = w;
}

function clearStatus(m: MachineState) {
  m.active = new Set();
  m.waiting = new Set();
  m.held = null;
  m.heldAtBreakpoint = false;
}

function computeLayoutLight(m: MachineState) {
  return (s: SelItem) => {
    if (s.type !== 'conn') return true;
    const owner = stateAt(m.model.root, s.owner);
    if (!owner || !('transitions' in owner.kind)) return false;
    return s.kind === 'transition' ? !!owner.kind.transitions[String(s.id)] : !!owner.kind.data_flows[String(s.id)];
  };
}

/** The message of a failed command (a ProtocolError or another error). */
export function errorText(err: unknown): string {
  return err instanceof Error ? err.message : String(err);
}

export function describeEdit(e: Edit): string {
  return e.op.replace(/_/g, ' ');
}
