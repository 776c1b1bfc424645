// Specification of how the client applies snapshots and events: edits replace subtrees, execution lights states up.
import { describe, expect, it } from 'vitest';
import { stateAt } from '../src/model/layout';
import { chunkEdits, problemMarks, Store } from '../src/model/store';
import { userLabel } from '../src/panels/ModificationHistory';
import type { MachineInfo, ServerMessage } from '../src/model/types';
import { bottles, exec, hier } from './helpers';

function machine(root = bottles()): MachineInfo {
  const model = { root, creation_time: '2024-05-01 12:00:00', version: null, used_rafcon_version: '2.4.0', meta: {} };
  const execution = { mode: 'STOPPED', mode_number: 2, active_states: [], run_id: null, held: null };
  return { machine_id: 'm1', path: '/x', dirty: false, model, execution, breakpoints: [], undo: [], redo: [], modifications: [], problems: [] };
}

/** A message of the server as the tests write it: only the fields a test is about (the store reads no others). */
type Incoming = Exclude<ServerMessage, { type: 'reply' }>;
const msg = (m: object) => m as unknown as Incoming;

function storeWith(info = machine()) {
  const s = new Store();
  s.handleMessage(msg({ type: 'snapshot', seq: 10, resync: false, machines: [info], global_variables: { g: 1 }, libraries: [], dialogs: [], instance: 'test' }));
  return s;
}

/** An event of the server; edits are this client's own (`by` its default name) unless a test says otherwise. */
const ev = (seq: number, event: object) => msg({ type: 'event', seq, event: { machine_id: 'm1', change: 'edit', undo_count: 0, redo_count: 0, by: 'rafcon-rs gui', entry: seq, ...event } });

describe('snapshot', () => {
  it('opens the machines it lists and selects the first tab', () => {
    const s = storeWith();
    expect(s.order).toEqual(['m1']);
    expect(s.machine!.model.root.id).toBe('GLSUJY');
    expect(s.globals).toEqual({ g: 1 });
    expect(s.lastSeq).toBe(10);
  });

  it('a resync snapshot replaces what the client had', () => {
    const s = storeWith();
    s.handleMessage(msg({ type: 'snapshot', seq: 99, resync: true, machines: [{ ...machine(hier('OTHER', null, [])), machine_id: 'm2' }], global_variables: {}, libraries: [], dialogs: [], instance: 'test' }));
    expect(s.order).toEqual(['m2']);
    expect(s.current).toBe('m2');
  });
});

describe('edit events', () => {
  it('replace the subtree at scope and take dirty from the event; another user’s edit joins the history, not this user’s undo', () => {
    const s = storeWith();
    const sing = { ...stateAt(bottles(), 'GLSUJY/PXTKIH')!, name: 'Sing louder' };
    s.handleMessage(ev(11, { kind: 'edit', description: 'rename', scope: 'GLSUJY/PXTKIH', state: sing, dirty: true, undo_count: 1, redo_count: 0, by: 'other' }));
    const m = s.machine!;
    expect(stateAt(m.model.root, 'GLSUJY/PXTKIH')!.name).toBe('Sing louder');
    expect(stateAt(m.model.root, 'GLSUJY/NDIVLD')).not.toBeNull();
    expect(m.dirty).toBe(true);
    expect(m.undo).toEqual([]);
    expect(m.mods.at(-1)).toEqual({ id: 11, description: 'rename', by: 'other' });
  });

  it('an edit at the root scope replaces the whole model', () => {
    const s = storeWith();
    s.handleMessage(ev(11, { kind: 'edit', change: 'undo', description: 'x', scope: 'GLSUJY', state: hier('GLSUJY', null, [exec('NEWONE', null)]), dirty: false, undo_count: 0, redo_count: 1 }));
    expect(Object.keys((s.machine!.model.root.kind as any).states)).toEqual(['NEWONE']);
    expect(s.machine!.redo).toEqual(['x']);
  });

  it('drops selections of states that no longer exist', () => {
    const s = storeWith();
    s.select([{ type: 'state', path: 'GLSUJY/PXTKIH' }]);
    s.handleMessage(ev(11, { kind: 'edit', description: 'remove', scope: 'GLSUJY', state: hier('GLSUJY', null, []), dirty: true, undo_count: 1, redo_count: 0 }));
    expect(s.selection).toEqual([]);
  });

  it('changes the layout the canvas draws', () => {
    const s = storeWith();
    const before = s.layout(s.machine!).byPath.get('GLSUJY/PXTKIH')!.x;
    const sing: any = structuredClone(stateAt(bottles(), 'GLSUJY/PXTKIH')!);
    sing.meta.gui.editor_gaphas.rel_pos.items = [30, 41.26];
    s.handleMessage(ev(11, { kind: 'edit', description: 'move', scope: 'GLSUJY/PXTKIH', state: sing, dirty: true, undo_count: 1, redo_count: 0 }));
    const after = s.layout(s.machine!).byPath.get('GLSUJY/PXTKIH')!.x;
    expect(before).toBeCloseTo(14.576);
    expect(after).toBe(30);
  });
});

describe('execution events', () => {
  it('state_entered lights a state up, state_left turns it off and keeps its port values', () => {
    const s = storeWith();
    s.handleMessage(ev(11, { kind: 'run_started', run_id: 'r1' }));
    s.handleMessage(ev(12, { kind: 'state_entered', path: 'GLSUJY', name: 'root', run_id: 'r1', inputs: {} }));
    s.handleMessage(ev(13, { kind: 'state_entered', path: 'GLSUJY/PXTKIH', name: 'Sing', run_id: 'r1', inputs: { bottles: 3 } }));
    expect([...s.machine!.active]).toEqual(['GLSUJY', 'GLSUJY/PXTKIH']);
    s.handleMessage(ev(14, { kind: 'state_left', path: 'GLSUJY/PXTKIH', outcome: { id: 0, name: 'done' }, outputs: { bottles: 2 } }));
    expect([...s.machine!.active]).toEqual(['GLSUJY']);
    expect(s.machine!.values.get('GLSUJY/PXTKIH')).toEqual({ inputs: { bottles: 3 }, outputs: { bottles: 2 }, outcome: { id: 0, name: 'done' } });
    const run = s.machine!.runs[0];
    expect(run.items.map((i) => [i.type, i.path])).toEqual([['call', 'GLSUJY'], ['call', 'GLSUJY/PXTKIH'], ['return', 'GLSUJY/PXTKIH']]);
    s.handleMessage(ev(15, { kind: 'run_finished', run_id: 'r1', outcome: { id: 0, name: 'the end' }, outputs: {} }));
    expect(s.machine!.active.size).toBe(0);
    expect(s.machine!.runs[0].outcome).toEqual({ id: 0, name: 'the end' });
  });

  it('tracks the engine mode, breakpoints and the state held at a breakpoint', () => {
    const s = storeWith();
    s.handleMessage(ev(11, { kind: 'execution_mode', mode: 'PAUSED', mode_number: 3 }));
    s.handleMessage(ev(12, { kind: 'breakpoints', breakpoints: [{ path: 'GLSUJY/NDIVLD', enabled: true }] }));
    s.handleMessage(ev(13, { kind: 'breakpoint_hit', path: 'GLSUJY/NDIVLD' }));
    expect(s.machine!.execution.mode_number).toBe(3);
    expect(s.machine!.breakpoints).toHaveLength(1);
    expect(s.machine!.held).toBe('GLSUJY/NDIVLD');
    s.handleMessage(ev(14, { kind: 'execution_mode', mode: 'STOPPED', mode_number: 2 }));
    expect(s.machine!.held).toBeNull();
  });

  it('colours by state status: a finished state waits for its successor until its parent sets it inactive', () => {
    const s = storeWith();
    s.handleMessage(ev(11, { kind: 'run_started', run_id: 'r1' }));
    s.handleMessage(ev(12, { kind: 'state_entered', path: 'GLSUJY', status: 3, run_id: 'r1', inputs: {} }));
    s.handleMessage(ev(13, { kind: 'state_entered', path: 'GLSUJY/PXTKIH', status: 2, run_id: 'r1', inputs: {} }));
    s.handleMessage(ev(14, { kind: 'state_left', path: 'GLSUJY/PXTKIH', status: 4, outcome: { id: 0, name: 'done' }, outputs: {} }));
    const m = () => s.machine!;
    expect([...m().active]).toEqual(['GLSUJY']);
    expect([...m().waiting]).toEqual(['GLSUJY/PXTKIH']);
    s.handleMessage(ev(15, { kind: 'state_status', path: 'GLSUJY/PXTKIH', status: 1, status_name: 'Inactive' }));
    expect(m().waiting.size).toBe(0);
    s.handleMessage(ev(16, { kind: 'state_status', path: 'GLSUJY/PXTKIH', status: 3, status_name: 'ExecuteChildren' }));
    expect(m().active.has('GLSUJY/PXTKIH')).toBe(true);
    // a parent that is no longer running takes its children's colours with it
    s.handleMessage(ev(17, { kind: 'state_left', path: 'GLSUJY', status: 4, outcome: { id: 0, name: 'x' }, outputs: {} }));
    expect([...m().active]).toEqual([]);
    expect([...m().waiting]).toEqual(['GLSUJY']);
    s.handleMessage(ev(18, { kind: 'execution_mode', mode: 'FINISHED', mode_number: 4 }));
    expect(m().waiting.size + m().active.size).toBe(0);
  });

  it('a stopped run keeps its active states until the root has finished', () => {
    const s = storeWith();
    s.handleMessage(ev(11, { kind: 'run_started', run_id: 'r1' }));
    s.handleMessage(ev(12, { kind: 'state_entered', path: 'GLSUJY', status: 3, run_id: 'r1', inputs: {} }));
    s.handleMessage(ev(13, { kind: 'execution_mode', mode: 'STOPPED', mode_number: 2 }));
    expect(s.machine!.active.has('GLSUJY')).toBe(true);
    s.handleMessage(ev(14, { kind: 'run_finished', run_id: 'r1', outcome: { id: -2, name: 'preempted' }, outputs: {} }));
    expect(s.machine!.active.size).toBe(0);
  });

  it('held: the state the execution holds before, by a step or a breakpoint; cleared on resume', () => {
    const s = storeWith();
    s.handleMessage(ev(11, { kind: 'execution_mode', mode: 'STEP_MODE', mode_number: 5 }));
    s.handleMessage(ev(12, { kind: 'held', path: 'GLSUJY/PXTKIH', breakpoint: false }));
    expect(s.machine!.held).toBe('GLSUJY/PXTKIH');
    expect(s.machine!.heldAtBreakpoint).toBe(false);
    s.handleMessage(ev(13, { kind: 'state_entered', path: 'GLSUJY/PXTKIH', status: 2, inputs: {} }));
    expect(s.machine!.held).toBeNull();
    s.handleMessage(ev(14, { kind: 'execution_mode', mode: 'PAUSED', mode_number: 3 }));
    s.handleMessage(ev(15, { kind: 'breakpoint_hit', path: 'GLSUJY/NDIVLD' }));
    s.handleMessage(ev(16, { kind: 'held', path: 'GLSUJY/NDIVLD', breakpoint: true }));
    expect(s.machine!.held).toBe('GLSUJY/NDIVLD');
    expect(s.machine!.heldAtBreakpoint).toBe(true);
    s.handleMessage(ev(17, { kind: 'execution_mode', mode: 'STARTED', mode_number: 1 }));
    expect(s.machine!.held).toBeNull();
  });

  it('a snapshot taken while execution holds says where (execution.held)', () => {
    const info = machine();
    (info.execution as any) = { mode: 'PAUSED', mode_number: 3, active_states: ['GLSUJY'], run_id: 'r1', held: { path: 'GLSUJY/NDIVLD', breakpoint: true } };
    const s = storeWith(info);
    expect(s.machine!.held).toBe('GLSUJY/NDIVLD');
    expect(s.machine!.heldAtBreakpoint).toBe(true);
    expect(storeWith(machine()).machine!.held).toBeNull();
  });

  it('collects log lines and global variable changes', () => {
    const s = storeWith();
    s.handleMessage(ev(11, { kind: 'log', path: 'GLSUJY/PXTKIH', level: 'INFO', logger: 'Sing', message: '3 bottles', time: 't' }));
    s.handleMessage(msg({ type: 'event', seq: 12, event: { kind: 'global_variable', name: 'count', value: 3 } }));
    s.handleMessage(msg({ type: 'event', seq: 13, event: { kind: 'global_variable', name: 'g', deleted: true } }));
    expect(s.logs.map((l) => l.message)).toEqual(['3 bottles']);
    expect(s.globals).toEqual({ count: 3 });
  });
});

describe('problems', () => {
  const problem = (severity: 'error' | 'warning', state_path: string | null, code = 'x') => ({ severity, code, message: `${code} here`, file: null, state_path, state_names: null });

  it('come with the snapshot, are replaced by a problems event and mark each state by its worst severity', () => {
    const s = storeWith({ ...machine(), problems: [problem('warning', 'GLSUJY/PXTKIH', 'outcome-unconnected')] });
    expect(s.machine!.problems.map((p) => p.code)).toEqual(['outcome-unconnected']);
    expect([...problemMarks(s.machine!.problems)]).toEqual([['GLSUJY/PXTKIH', 'warning']]);
    s.handleMessage(ev(11, { kind: 'problems', problems: [problem('warning', 'GLSUJY/PXTKIH'), problem('error', 'GLSUJY/PXTKIH'), problem('warning', 'GLSUJY/PXTKIH'), problem('error', null)] }));
    expect(s.machine!.problems).toHaveLength(4);
    expect([...problemMarks(s.machine!.problems)]).toEqual([['GLSUJY/PXTKIH', 'error']]);
    s.handleMessage(ev(12, { kind: 'problems', problems: [] }));
    expect(s.machine!.problems).toEqual([]);
  });

  it('a server that sends none means none', () => {
    expect(storeWith().machine!.problems).toEqual([]);
  });
});

describe('machines', () => {
  it('machine_opened adds a tab and selects it; machine_closed removes it; saved clears the dirty mark', () => {
    const s = storeWith();
    s.handleMessage(msg({ type: 'event', seq: 11, event: { kind: 'machine_opened', machine_id: 'm2', machine: { ...machine(), machine_id: 'm2', dirty: true } } }));
    expect(s.order).toEqual(['m1', 'm2']);
    expect(s.current).toBe('m2');
    s.handleMessage(msg({ type: 'event', seq: 12, event: { kind: 'saved', machine_id: 'm2', path: '/y' } }));
    expect(s.machines.get('m2')!.dirty).toBe(false);
    s.handleMessage(msg({ type: 'event', seq: 13, event: { kind: 'machine_closed', machine_id: 'm2' } }));
    expect(s.order).toEqual(['m1']);
    expect(s.current).toBe('m1');
  });

  it('a machine without layout is shown with an automatic layout at once', () => {
    const s = storeWith(machine(hier('R', null, [exec('A', null), hier('B', null, [exec('C', null)])], { transitions: [[null, null, 'A', null], ['A', 0, 'B', null]] })));
    const m = s.machine!;
    expect(m.autoWins).toBe(true);
    const l = s.layout(m);
    const a = l.byPath.get('R/A')!;
    const b = l.byPath.get('R/B')!;
    expect(a.x + a.w).toBeLessThanOrEqual(b.x);
  });
});

describe('commands', () => {
  it('shows the server’s reason when an edit is refused', async () => {
    const s = storeWith();
    s.send = () => Promise.reject(new Error('outcome done of Sing already has a transition'));
    const ok = await s.edit('m1', { op: 'add_transition', container: 'GLSUJY', from_state: 'PXTKIH', from_outcome: 0, to_state: 'NDIVLD' });
    expect(ok).toBe(false);
    expect(s.toasts.at(-1)!.text).toContain('already has a transition');
  });
});

describe('the undo and redo lists follow from change, undo_count and redo_count', () => {
  it('keep the undo and redo lists from the descriptions and the kind of change', () => {
    const s = storeWith();
    const st = stateAt(bottles(), 'GLSUJY/PXTKIH')!;
    const e = (seq: number, change: string, d: string, u: number, r: number) =>
      s.handleMessage(ev(seq, { kind: 'edit', change, description: d, scope: 'GLSUJY/PXTKIH', state: st, dirty: true, undo_count: u, redo_count: r }));
    e(11, 'edit', 'rename A', 1, 0);
    e(12, 'edit', 'rename B', 2, 0);
    e(13, 'undo', 'rename B', 1, 1);
    expect(s.machine!.undo).toEqual(['rename A']);
    expect(s.machine!.redo).toEqual(['rename B']);
    e(14, 'redo', 'rename B', 2, 0);
    expect(s.machine!.undo).toEqual(['rename A', 'rename B']);
    expect(s.machine!.redo).toEqual([]);
  });
});

describe('writing an automatic layout', () => {
  it('sends one batch of set_meta edits with frames, default ports for the new size and routed waypoints', async () => {
    const s = storeWith();
    const sent: any[] = [];
    s.send = ((cmd: string, fields: object) => (sent.push({ cmd, ...fields }), Promise.resolve({}))) as Store['send'];
    const patches = new Map([
      ['GLSUJY', { relPos: { x: 0, y: 0 }, size: { x: 300, y: 200 }, waypoints: { transition2: [{ x: 50, y: 10 }] } }],
      ['GLSUJY/PXTKIH', { relPos: { x: 20, y: 40 }, size: { x: 80, y: 60 } }],
    ]);
    s.writeAutoLayout(s.machine!, patches);
    await Promise.resolve();
    expect(sent).toHaveLength(1);
    const batch = sent[0].edit;
    expect(batch.op).toBe('batch');
    const root = batch.edits.find((e: any) => e.path === 'GLSUJY').meta;
    expect(root.transition2.gui.editor_gaphas.waypoints).toEqual([{ __jsonqualname__: '__builtin__.tuple', items: [50, 10] }]);
    expect(root.transition1.gui.editor_gaphas.waypoints).toEqual([]);
    expect(root.unknown_key).toEqual({ keep: 'me' });
    const sing = batch.edits.find((e: any) => e.path === 'GLSUJY/PXTKIH').meta;
    expect(sing.gui.editor_gaphas.size.items).toEqual([80, 60]);
    // RAFCON's default place of outcome 0 for an 80×60 state: right edge, 2.5·bw from the top
    expect(sing.outcome0.gui.editor_gaphas.rel_pos.items).toEqual([80, 2.5 * (60 / 25)]);
  });
});

describe('dialogs of running states', () => {
  const q = (id: number) => ({ id, machine_id: 'm1', state_path: 'GLSUJY/PXTKIH', state_name: 'Sing', title: 'Go on?', text: '', options: ['yes', 'no'], entry: null, checkboxes: [] });

  it('a dialog event opens a question, dialog_closed takes it back, oldest first', () => {
    const s = storeWith();
    s.handleMessage(ev(11, { kind: 'dialog', dialog: q(7) }));
    s.handleMessage(ev(12, { kind: 'dialog', dialog: q(8) }));
    expect(s.questions.map((x) => x.id)).toEqual([7, 8]);
    s.handleMessage(ev(13, { kind: 'dialog_closed', id: 7, reason: 'answered', by: 'other' }));
    expect(s.questions.map((x) => x.id)).toEqual([8]);
  });

  it('the snapshot brings the questions open when the client connects', () => {
    const s = new Store();
    s.handleMessage(msg({ type: 'snapshot', seq: 3, resync: false, machines: [machine()], global_variables: {}, libraries: [], dialogs: [q(5)] }));
    expect(s.questions.map((x) => x.id)).toEqual([5]);
  });
});

describe('each user undoes their own edits', () => {
  const edit = (s: Store, seq: number, change: string, by: string, u: number, r: number, entry = seq) =>
    s.handleMessage(ev(seq, { kind: 'edit', change, description: `edit ${entry}`, scope: null, dirty: true, undo_count: u, redo_count: r, by, entry }));
  it('keeps only this user’s edits in the undo and redo lists; the server’s user name wins over the client name', () => {
    const s = storeWith();
    s.clientName = 'tab 1';
    s.setStatus('connected', 0, 'editor', 'Ada');
    edit(s, 11, 'edit', 'Ada', 1, 0);
    edit(s, 12, 'edit', 'Bob', 1, 0);
    expect(s.machine!.undo).toEqual(['edit 11']);
    edit(s, 13, 'undo', 'Ada', 0, 1, 11);
    expect(s.machine!.undo).toEqual([]);
    expect(s.machine!.redo).toEqual(['edit 11']);
    edit(s, 14, 'undo', 'Bob', 0, 1, 12);
    expect(s.machine!.redo).toEqual(['edit 11']); // Bob's undo leaves Ada's lists
  });
  it('the modification history loses an undone entry from where it was and gets a redone one back at the end', () => {
    const s = storeWith({ ...machine(), modifications: [{ id: 1, by: 'Bob', description: 'edit 1' }] });
    edit(s, 11, 'edit', 'Ada', 1, 0, 2);
    edit(s, 12, 'edit', 'Bob', 2, 0, 3);
    expect(s.machine!.mods.map((x) => x.id)).toEqual([1, 2, 3]);
    edit(s, 13, 'undo', 'Ada', 0, 1, 2);
    expect(s.machine!.mods.map((x) => x.id)).toEqual([1, 3]);
    edit(s, 14, 'redo', 'Ada', 1, 0, 2);
    expect(s.machine!.mods.map((x) => `${x.id} ${x.by}`)).toEqual(['1 Bob', '3 Bob', '2 Ada']);
  });
  it('the running machine’s own edits are in the history and in nobody’s undo', () => {
    const s = storeWith({ ...machine(), undo: ['old edit'] });
    edit(s, 11, 'edit', 'script', 0, 0);
    expect(s.machine!.undo).toEqual(['old edit']);
    expect(s.machine!.mods.at(-1)!.by).toBe('script');
  });
  it('names the users: this one as “you”, scripts as the running machine', () => {
    expect(userLabel('Ada', 'Ada')).toBe('Ada (you)');
    expect(userLabel('Bob', 'Ada')).toBe('Bob');
    expect(userLabel('script', 'Ada')).toBe('the running machine');
  });
});

describe('edits that change no geometry', () => {
  it('a rename patches the layout: the same nodes, the renamed state’s new name, a new layout object', () => {
    const s = storeWith();
    const m = s.machine!;
    const before = s.layout(m);
    const node = before.byPath.get('GLSUJY/PXTKIH')!;
    const st = { ...stateAt(m.model.root, 'GLSUJY/PXTKIH')!, name: 'Sing louder' };
    s.handleMessage(ev(11, { kind: 'edit', change: 'edit', description: 'rename', edit: { op: 'set_name', path: 'GLSUJY/PXTKIH', name: 'Sing louder' }, scope: 'GLSUJY/PXTKIH', state: st, dirty: true, undo_count: 1, redo_count: 0 }));
    const after = s.layout(m);
    expect(after === before).toBe(false);
    expect(after.byPath.get('GLSUJY/PXTKIH') === node).toBe(true);
    expect(node.state.name).toBe('Sing louder');
  });
  it('a move computes the layout anew', () => {
    const s = storeWith();
    const m = s.machine!;
    const before = s.layout(m);
    const st = stateAt(m.model.root, 'GLSUJY/PXTKIH')!;
    s.handleMessage(ev(11, { kind: 'edit', change: 'edit', description: 'move', edit: { op: 'set_meta', path: 'GLSUJY/PXTKIH', meta: st.meta }, scope: 'GLSUJY/PXTKIH', state: st, dirty: true, undo_count: 1, redo_count: 0 }));
    expect(s.layout(m).byPath.get('GLSUJY/PXTKIH') === before.byPath.get('GLSUJY/PXTKIH')).toBe(false);
  });
});

describe('storing the automatic layout of a very big machine', () => {
  it('groups the edits into batches below a size, in order, each edit once', () => {
    const edits = Array.from({ length: 10 }, (_, i) => ({ op: 'set_name', path: `R/S${i}`, name: 'x'.repeat(90) }) as any);
    const one = JSON.stringify(edits[0]).length + 1;
    const batches = chunkEdits(edits, one * 3);
    expect(batches.map((b) => b.length)).toEqual([3, 3, 3, 1]);
    expect(batches.flat()).toEqual(edits);
    expect(chunkEdits(edits, 1e9)).toHaveLength(1);
  });
});
