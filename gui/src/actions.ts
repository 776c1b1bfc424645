// GUI actions shared by the toolbar, keyboard shortcuts and the canvas context menu (all end in protocol commands).
import { addStateEdit, copySelection, freeId, groupEdit, pasteEdits, removeEdits, ungroupEdit, uniqueName, type Clip } from './model/edits';
import { parentPath, type LNode } from './model/layout';
import type { Pt } from './model/meta';
import type { Store } from './model/store';
import { parentFolder } from './panels/FileDialog';
import { isContainer, type ContainerType, type StateType } from './model/types';

export interface CanvasControl {
  focus(path: string): void;
  centre(path: string): void;
  /** last pointer position on the canvas, in canvas coordinates (null when outside) */
  pointer(): Pt | null;
}

const CLIP_KEY = 'rafcon-rs.clipboard';

export class Actions {
  canvas: CanvasControl | null = null;
  constructor(private s: Store) {}

  private m() {
    return this.s.machine;
  }

  selectedNodes(): LNode[] {
    const m = this.m();
    if (!m) return [];
    const lay = this.s.layout(m);
    return this.s.selectedStatePaths().map((p) => lay.byPath.get(p)).filter((n): n is LNode => !!n);
  }

  /** The container new things go into: the selected container, the selected state's parent, else the root. */
  targetContainer(): LNode | null {
    const m = this.m();
    if (!m) return null;
    const lay = this.s.layout(m);
    const sel = this.selectedNodes();
    if (sel.length === 1) {
      if (sel[0].container) return sel[0];
      if (sel[0].parent) return sel[0].parent;
    }
    return lay.root.container ? lay.root : null;
  }

  addState(type: 'execution' | ContainerType, at: Pt | null = null, container?: LNode | null) {
    const m = this.m();
    const c = container ?? this.targetContainer();
    if (!m || !c) return this.s.toast('error', 'select a container state to add a state into');
    const e = addStateEdit(c, type, at);
    this.s.edit(m.id, e);
  }

  deleteSelection() {
    const m = this.m();
    if (!m) return;
    const lay = this.s.layout(m);
    const states = this.selectedNodes();
    const conns = this.s.selection
      .filter((x) => x.type === 'conn')
      .map((x: any) => ({ owner: lay.byPath.get(x.owner)!, kind: x.kind, id: x.id }))
      .filter((x) => x.owner);
    const e = removeEdits({ states, conns });
    if (e) this.s.edit(m.id, e).then((ok) => ok && this.s.select([]));
  }

  copy(): boolean {
    const nodes = this.selectedNodes().filter((n) => n.parent);
    if (!nodes.length) return false;
    const parent = nodes[0].parent!;
    const siblings = nodes.filter((n) => n.parent === parent);
    const clip = copySelection(parent.state, siblings.map((n) => n.state));
    localStorage.setItem(CLIP_KEY, JSON.stringify(clip));
    this.s.toast('info', `copied ${siblings.length} state${siblings.length > 1 ? 's' : ''}`);
    this.s.changed();
    return true;
  }

  cut() {
    if (this.copy()) this.deleteSelection();
  }

  paste(at: Pt | null = null) {
    const m = this.m();
    const raw = localStorage.getItem(CLIP_KEY);
    if (!m || !raw) return;
    const clip = JSON.parse(raw) as Clip;
    const sel = this.selectedNodes();
    const target = sel.length === 1 && sel[0].container ? sel[0] : this.targetContainer();
    if (!target) return this.s.toast('error', 'select a container state to paste into');
    const inside = at && at.x > target.x && at.y > target.y && at.x < target.x + target.w && at.y < target.y + target.h ? at : null;
    this.s.edit(m.id, pasteEdits(target, clip, inside));
  }

  group() {
    const m = this.m();
    const nodes = this.selectedNodes().filter((n) => n.parent);
    if (!m || !nodes.length) return;
    const parent = nodes[0].parent!;
    if (nodes.some((n) => n.parent !== parent)) return this.s.toast('error', 'group: the selected states must have one parent');
    this.s.edit(m.id, groupEdit(parent, nodes));
  }

  ungroup() {
    const m = this.m();
    const n = this.selectedNodes()[0];
    if (!m || !n || !n.parent || !n.container) return;
    this.s.edit(m.id, ungroupEdit(n));
  }

  changeType(type: string) {
    const m = this.m();
    const n = this.selectedNodes()[0];
    if (!m || !n) return;
    this.s.edit(m.id, { op: 'change_state_type', path: n.path, state_type: type as StateType });
  }

  addOutcome(n?: LNode) {
    const m = this.m();
    n = n ?? this.selectedNodes()[0];
    if (!m || !n) return;
    const names = Object.values(n.state.outcomes).map((o) => o.name);
    this.s.edit(m.id, { op: 'add_outcome', path: n.path, name: uniqueName('outcome', names) });
  }

  addPort(kind: 'input' | 'output' | 'scoped', n?: LNode) {
    const m = this.m();
    n = n ?? this.selectedNodes()[0];
    if (!m || !n) return;
    if (kind === 'scoped' && !isContainer(n.state)) return this.s.toast('error', 'only container states have scoped variables');
    const st = n.state;
    const group = kind === 'input' ? st.input_data_ports : kind === 'output' ? st.output_data_ports : isContainer(st) ? st.kind.scoped_variables : {};
    const names = Object.values(group).map((p) => p.name);
    const base = kind === 'input' ? 'input' : kind === 'output' ? 'output' : 'scoped';
    const used = [...Object.values(st.input_data_ports), ...Object.values(st.output_data_ports), ...(isContainer(st) ? Object.values(st.kind.scoped_variables) : [])].map((p) => p.id);
    this.s.edit(m.id, { op: 'add_port', path: n.path, kind, id: freeId(used), name: uniqueName(base, names), data_type: 'int', default_value: 0 });
  }

  toggleBreakpoint(path?: string) {
    const m = this.m();
    path = path ?? this.s.selectedStatePaths()[0];
    if (!m || !path) return;
    const has = m.breakpoints.some((b) => b.path === path);
    this.s.cmd(has ? 'remove_breakpoint' : 'add_breakpoint', { machine_id: m.id, path });
  }

  /** Enables or disables the breakpoint of a state (it stays set; a disabled one does not hold the execution). */
  enableBreakpoint(path: string, enabled: boolean) {
    const m = this.m();
    if (!m) return;
    this.s.cmd('enable_breakpoint', { machine_id: m.id, path, enabled });
  }

  /** Writes gui.show_content of a library state (RAFCON's "Show library content"). */
  toggleLibraryContent(n: LNode) {
    const m = this.m();
    if (!m) return;
    const meta: any = JSON.parse(JSON.stringify(n.state.meta ?? {}));
    meta.gui = meta.gui && typeof meta.gui === 'object' ? meta.gui : {};
    meta.gui.show_content = meta.gui.show_content !== true;
    this.s.edit(m.id, { op: 'set_meta', path: n.path, meta });
  }

  /** Undoes this user's own newest edit, also beneath other users' later ones (the server refuses it, saying
   * why, when a later edit made it impossible). */
  undo() {
    const m = this.m();
    if (!m) return;
    this.s.cmd('undo', { machine_id: m.id });
  }

  /** Redoes this user's own newest undone edit. */
  redo() {
    const m = this.m();
    if (!m) return;
    this.s.cmd('redo', { machine_id: m.id });
  }

  save() {
    const m = this.m();
    if (!m) return;
    if (!m.path) return this.saveAs();
    this.s.cmd('save_machine', { machine_id: m.id }).then((r) => r && this.s.toast('info', `saved to ${r.path ?? m.path}`));
  }

  saveAs(path?: string | null) {
    const m = this.m();
    if (!m) return;
    if (!path) {
      // a folder dialog fed by the server's list_folder
      const base = m.path ? m.path.replace(/[\\/]+$/, '').split(/[\\/]/).pop() ?? '' : m.model.root.name.replace(/\W+/g, '_');
      this.s.dialog = { mode: 'save', start: m.path ? parentFolder(m.path) : null, name: m.path ? `${base}_copy` : base, done: (p) => this.saveAs(p) };
      this.s.changed();
      return;
    }
    this.s.cmd('save_machine_as', { machine_id: m.id, path }).then((r) => r && this.s.toast('info', `saved to ${r.path ?? path}`));
  }

  exec(cmd: 'start' | 'pause' | 'resume' | 'stop' | 'step_back' | 'step_into' | 'step_over' | 'step_out' | 'run_to' | 'run_only' | 'run_selected', withPath = false) {
    const m = this.m();
    if (!m) return;
    const fields: { machine_id: string; start_from?: string; path?: string } = { machine_id: m.id };
    if (withPath) {
      const p = this.s.selectedStatePaths()[0];
      if (!p) return this.s.toast('error', `${cmd.replace(/_/g, ' ')}: select a state first`);
      if (cmd === 'start') fields.start_from = p;
      else fields.path = p;
    }
    this.s.cmd(cmd, fields);
  }

  /** Opens a machine: the path given, or one chosen in the folder dialog. */
  open(path?: string) {
    if (!path) {
      this.s.dialog = { mode: 'open', start: null, done: (p) => this.open(p) };
      this.s.changed();
      return;
    }
    this.s.cmd('open_machine', { path });
  }

  /** Step back: the server's answer (done, or why not) is shown as a message. */
  async stepBack() {
    const m = this.m();
    if (!m) return;
    try {
      await this.s.send('step_back', { machine_id: m.id });
      this.s.toast('info', 'step back: stepped back one state');
    } catch (err: any) {
      this.s.toast('info', `step back: ${err?.message ?? err}`);
    }
    this.s.changed();
  }

  /** Starts a new run from a record of the execution history (RAFCON's "run from here" in the history). */
  async startFromHistory(runId: string, item: string | number) {
    const m = this.m();
    if (!m) return;
    const id = Number(item);
    try {
      await this.s.send('start_from_history', { machine_id: m.id, run_id: runId, item: id });
      this.s.toast('info', 'started from the history item');
    } catch (err: any) {
      this.s.toast('error', `start from history: ${err?.message ?? err}`);
    }
    this.s.changed();
  }

  renameSelected() {
    const m = this.m();
    const n = this.selectedNodes()[0];
    if (!m || !n) return;
    const name = prompt('New name of the state:', n.state.name);
    if (name && name !== n.state.name) this.s.edit(m.id, { op: 'set_name', path: n.path, name });
  }

  selectParent() {
    const p = this.s.selectedStatePaths()[0];
    const pp = p && parentPath(p);
    if (pp) this.s.select([{ type: 'state', path: pp }]);
  }
}
