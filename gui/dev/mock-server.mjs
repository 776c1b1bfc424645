// Mock of `rafcon serve` for GUI development and tests: speaks docs/protocol.md, simple edits, fake execution events.
//
// Usage: node dev/mock-server.mjs [--port N] [--token T] [--dist DIR] [--step-ms MS] MACHINE...
// MACHINE is a model JSON file ({"root": STATE, …}, e.g. from `rafcon tree --json`) or a RAFCON machine folder.
// Prints "rafcon serve: listening on http://127.0.0.1:PORT/?token=TOKEN" as its first line, like the real server.
import { createServer } from 'node:http';
import { existsSync, readdirSync, readFileSync, statSync } from 'node:fs';
import { extname, join, resolve, dirname } from 'node:path';
import { fileURLToPath } from 'node:url';
import { randomBytes } from 'node:crypto';
import { WebSocketServer } from 'ws';
import { readMachineFolder, writeMachineFolder } from './rafcon-folder.mjs';

const here = dirname(fileURLToPath(import.meta.url));
const args = process.argv.slice(2);
const opt = (name, def) => {
  const i = args.indexOf(name);
  if (i < 0) return def;
  const v = args[i + 1];
  args.splice(i, 2);
  return v;
};
const PORT = Number(opt('--port', '0'));
const TOKEN = opt('--token', randomBytes(12).toString('hex'));
const DIST = resolve(opt('--dist', join(here, '..', 'dist')));
// --library-path NAME=DIR (repeatable), as rafcon serve: every machine folder below DIR is a library
const LIB_PATHS = [];
for (let v = opt('--library-path', null); v !== null; v = opt('--library-path', null)) LIB_PATHS.push(v);
const STEP_MS = Number(opt('--step-ms', process.env.MOCK_STEP_MS ?? '350'));
// --token-file F: lines "ROLE TOKEN" (viewer, operator, editor), as rafcon serve reads them
const TOKENS = new Map([[TOKEN, 'editor']]);
const tokenFile = opt('--token-file', null);
if (tokenFile)
  for (const line of readFileSync(tokenFile, 'utf8').split('\n')) {
    const [role, tok] = line.trim().split(/\s+/);
    if (role && tok && !role.startsWith('#')) TOKENS.set(tok, role);
  }
const files = args;

const clone = (v) => JSON.parse(JSON.stringify(v));
const isContainer = (s) => s && s.kind && 'states' in s.kind;

// ------------------------------------------------------------------ world

let seq = 0;
const buffer = [];
const clients = new Set();
const machines = new Map();
let nextMachine = 1;
const globals = {};
const LIBRARIES = LIB_PATHS.length ? readLibraries() : makeLibraries();
const LIB_ROOTS = LIB_PATHS.length ? LIB_PATHS.map((v) => ({ name: v.split('=')[0], folder: resolve(v.slice(v.indexOf('=') + 1)) })) : [{ name: 'mock', folder: '/mock/libraries' }];

function readLibraries() {
  const out = [];
  const walk = (dir, rel) => {
    if (existsSync(join(dir, 'statemachine.json'))) {
      const parts = rel.split('/');
      out.push({ library_path: parts.slice(0, -1).join('/'), library_name: parts.at(-1), root: readMachineFolder(dir).root });
      return;
    }
    for (const e of readdirSync(dir, { withFileTypes: true })) if (e.isDirectory() && !e.name.startsWith('.')) walk(join(dir, e.name), `${rel}/${e.name}`);
  };
  for (const v of LIB_PATHS) walk(resolve(v.slice(v.indexOf('=') + 1)), v.split('=')[0]);
  return out;
}

function emit(event) {
  seq++;
  const msg = { type: 'event', seq, event };
  buffer.push(msg);
  if (buffer.length > 65536) buffer.shift();
  const text = JSON.stringify(msg);
  // replies go out before the events their command caused (protocol.md section 7)
  setImmediate(() => {
    for (const c of clients) if (c.ready && c.since < msg.seq) c.ws.send(text);
  });
}

function machineInfo(m) {
  return {
    machine_id: m.id, path: m.path, dirty: m.dirty, model: m.model,
    execution: { mode: m.mode, mode_number: MODES[m.mode], active_states: [...m.active], run_id: m.runId },
    breakpoints: m.breakpoints, undo: m.undo.map((u) => u.description), redo: m.redo.map((u) => u.description),
  };
}

function snapshot(resync) {
  return { type: 'snapshot', seq, resync, machines: [...machines.values()].map(machineInfo), global_variables: globals, libraries: LIBRARIES.map(({ library_path, library_name }) => ({ library_path, library_name })) };
}

const MODES = { STARTED: 1, STOPPED: 2, PAUSED: 3, FINISHED: 4, STEP_MODE: 5, FORWARD_INTO: 6, FORWARD_OVER: 7, FORWARD_OUT: 8, BACKWARD: 9, RUN_TO_SELECTED_STATE: 10, RUN_SELECTED_STATE: 11, RUN_ONLY_SELECTED_STATE: 12 };

function addMachine(model, path) {
  const id = `m${nextMachine++}`;
  const m = { id, path, dirty: false, model, mode: 'STOPPED', active: new Set(), runId: null, breakpoints: [], undo: [], redo: [], runs: [], run: null };
  machines.set(id, m);
  return m;
}

function loadMachine(p) {
  const abs = resolve(p);
  if (statSync(abs).isDirectory()) return addMachine(readMachineFolder(abs), abs);
  const j = JSON.parse(readFileSync(abs, 'utf8'));
  return addMachine(j.root ? j : { root: j }, null);
}

for (const f of files) loadMachine(f);

function makeLibraries() {
  const lib = (path, name, root) => ({ library_path: path, library_name: name, root });
  const exec = (id, name, script, outcomes = { 0: 'success' }, inputs = {}, outputs = {}) => ({
    id, name, description: null,
    outcomes: { '-2': { id: -2, name: 'preempted' }, '-1': { id: -1, name: 'aborted' }, ...Object.fromEntries(Object.entries(outcomes).map(([k, v]) => [k, { id: Number(k), name: v }])) },
    input_data_ports: inputs, output_data_ports: outputs, semantic_data: {}, meta: null, kind: { type: 'execution', script },
  });
  const T = (x, y) => ({ __jsonqualname__: '__builtin__.tuple', items: [x, y] });
  const m = (x, y, w, h) => ({ gui: { editor_gaphas: { rel_pos: T(x, y), size: T(w, h) } } });
  const patrol = {
    id: 'PATROL', name: 'patrol', description: null,
    outcomes: { '-2': { id: -2, name: 'preempted' }, '-1': { id: -1, name: 'aborted' }, 0: { id: 0, name: 'done' } },
    input_data_ports: {}, output_data_ports: {}, semantic_data: {}, meta: m(0, 0, 100, 60),
    kind: {
      type: 'hierarchy',
      states: { GOTOAA: { ...exec('GOTOAA', 'go to waypoint', 'def execute(self, inputs, outputs, gvm):\n    return 0\n'), meta: m(10, 20, 30, 30) }, LOOKAR: { ...exec('LOOKAR', 'look around', 'def execute(self, inputs, outputs, gvm):\n    return 0\n'), meta: m(55, 20, 30, 30) } },
      transitions: { 1: { id: 1, from_state: null, from_outcome: null, to_state: 'GOTOAA', to_outcome: null }, 2: { id: 2, from_state: 'GOTOAA', from_outcome: 0, to_state: 'LOOKAR', to_outcome: null }, 3: { id: 3, from_state: 'LOOKAR', from_outcome: 0, to_state: 'PATROL', to_outcome: 0 } },
      data_flows: {}, scoped_variables: {},
    },
  };
  return [
    lib('robot/navigation', 'patrol', patrol),
    lib('generic', 'wait', exec('WAITLB', 'wait', 'import time\n\ndef execute(self, inputs, outputs, gvm):\n    self.preemptive_wait(inputs["duration"])\n    return 0\n', { 0: 'success' }, { 0: { id: 0, name: 'duration', data_type: 'float', default_value: 1.0 } })),
    lib('generic', 'log message', exec('LOGMSG', 'log message', 'def execute(self, inputs, outputs, gvm):\n    self.logger.info(inputs["message"])\n    return 0\n', { 0: 'success' }, { 0: { id: 0, name: 'message', data_type: 'str', default_value: 'hello' } })),
    lib('robot/navigation', 'move to', exec('MOVETO', 'move to', 'def execute(self, inputs, outputs, gvm):\n    return "reached"\n', { 0: 'reached', 1: 'blocked' }, { 0: { id: 0, name: 'goal', data_type: 'tuple', default_value: null } })),
  ];
}

// ------------------------------------------------------------------ model helpers

function stateAt(root, path) {
  const ids = path.split('/');
  if (ids[0] !== root.id) return null;
  let s = root;
  for (const id of ids.slice(1)) {
    if (!isContainer(s) || !s.kind.states[id]) return null;
    s = s.kind.states[id];
  }
  return s;
}

const parentOf = (path) => (path.includes('/') ? path.slice(0, path.lastIndexOf('/')) : null);

function commonScope(paths) {
  const parts = paths.filter((p) => p !== null).map((p) => p.split('/'));
  if (!parts.length) return null;
  const out = [];
  for (let i = 0; ; i++) {
    const v = parts[0][i];
    if (v === undefined || parts.some((p) => p[i] !== v)) break;
    out.push(v);
  }
  return out.length ? out.join('/') : null;
}

class Refused extends Error {}
const refuse = (msg) => {
  throw new Refused(msg);
};
const need = (root, path) => stateAt(root, path) ?? refuse(`no state at ${path}`);
const needContainer = (root, path) => {
  const s = need(root, path);
  if (!isContainer(s)) refuse(`${s.name} is not a container state`);
  return s;
};
const freeId = (used) => {
  let i = 0;
  while (used.includes(i)) i++;
  return i;
};
let globalCounter = 100;
const nextConnId = (map) => {
  while (map[String(globalCounter)]) globalCounter++;
  return globalCounter++;
};
const allPorts = (s) => [...Object.values(s.input_data_ports), ...Object.values(s.output_data_ports), ...(isContainer(s) ? Object.values(s.kind.scoped_variables) : [])];
const portGroup = (s, kind) => (kind === 'input' ? s.input_data_ports : kind === 'output' ? s.output_data_ports : isContainer(s) ? s.kind.scoped_variables : refuse('only container states have scoped variables'));

function checkTransition(c, t, ignoreId = null) {
  const k = c.kind;
  if (t.from_state === null || t.from_state === c.id) {
    if (t.from_outcome !== null && t.from_outcome !== undefined && t.from_state !== c.id) refuse('a start transition has no from_outcome');
    t.from_state = null;
    t.from_outcome = null;
    if (k.type !== 'hierarchy') refuse('concurrency states have no start transition');
    if (Object.values(k.transitions).some((x) => x.from_state === null && x.id !== ignoreId)) refuse(`${c.name} already has a start transition`);
  } else {
    const from = k.states[t.from_state] ?? refuse(`${t.from_state} is not a child of ${c.name}`);
    if (!from.outcomes[String(t.from_outcome)]) refuse(`${from.name} has no outcome ${t.from_outcome}`);
    if (Object.values(k.transitions).some((x) => x.from_state === t.from_state && x.from_outcome === t.from_outcome && x.id !== ignoreId))
      refuse(`outcome ${from.outcomes[String(t.from_outcome)].name} of ${from.name} already has a transition`);
  }
  if (t.to_state === c.id) {
    if (!c.outcomes[String(t.to_outcome)]) refuse(`${c.name} has no outcome ${t.to_outcome}`);
  } else {
    if (!k.states[t.to_state]) refuse(`${t.to_state} is not a child of ${c.name}`);
    if (t.to_outcome !== null && t.to_outcome !== undefined) refuse('a transition to a child state has no to_outcome');
    t.to_outcome = null;
  }
  if (k.type === 'preemptive_concurrency' && t.to_state !== c.id) refuse('in a preemptive concurrency state transitions must end at the container');
}

function checkDataFlow(c, f) {
  const k = c.kind;
  const side = (sid, key, source) => {
    if (sid === c.id) {
      const p = c.input_data_ports[key] ?? c.output_data_ports[key] ?? k.scoped_variables[key] ?? refuse(`${c.name} has no data port ${key}`);
      const g = c.input_data_ports[key] ? 'input' : c.output_data_ports[key] ? 'output' : 'scoped';
      if (source && g === 'output') refuse(`a data flow cannot start at an output port of its own container (${p.name})`);
      if (!source && g === 'input') refuse(`a data flow cannot end at an input port of its own container (${p.name})`);
      return { p, g };
    }
    const ch = k.states[sid] ?? refuse(`${sid} is not a child of ${c.name}`);
    const p = ch.input_data_ports[key] ?? ch.output_data_ports[key] ?? refuse(`${ch.name} has no data port ${key}`);
    const g = ch.input_data_ports[key] ? 'input' : 'output';
    if (source && g !== 'output') refuse(`a data flow from a child must start at an output port (${ch.name}.${p.name} is an input)`);
    if (!source && g !== 'input') refuse(`a data flow to a child must end at an input port (${ch.name}.${p.name} is an output)`);
    return { p, g };
  };
  const a = side(f.from_state, String(f.from_key), true);
  const b = side(f.to_state, String(f.to_key), false);
  if (a.g === 'scoped' && b.g === 'scoped') refuse('a data flow cannot connect two scoped variables');
  if (a.p.data_type !== 'object' && b.p.data_type !== 'object' && a.p.data_type !== b.p.data_type && !(a.p.data_type === 'bool' && b.p.data_type === 'int'))
    refuse(`data types do not match: ${a.p.name} is ${a.p.data_type}, ${b.p.name} is ${b.p.data_type}`);
  if (Object.values(k.data_flows).some((x) => x.from_state === f.from_state && x.from_key === f.from_key && x.to_state === f.to_state && x.to_key === f.to_key && x.id !== f.id))
    refuse('this data flow exists already');
}

function checkName(name) {
  if (typeof name !== 'string' || !name) refuse('a name must not be empty');
  if (name.includes('/')) refuse('a name must not contain "/"');
}

/** Applies one edit to `root` in place; returns [scope path, description]. */
function applyEdit(m, root, e) {
  switch (e.op) {
    case 'batch': {
      const scopes = [];
      for (const x of e.edits ?? []) scopes.push(applyEdit(m, root, x)[0]);
      return [commonScope(scopes) ?? root.id, `${(e.edits ?? []).length} changes`];
    }
    case 'set_name': {
      checkName(e.name);
      need(root, e.path).name = e.name;
      return [e.path, `rename ${e.path} to "${e.name}"`];
    }
    case 'set_description':
      need(root, e.path).description = e.description || null;
      return [e.path, `description of ${e.path}`];
    case 'set_script': {
      const s = need(root, e.path);
      if (!('script' in s.kind)) refuse(`${s.name} has no script`);
      s.kind.script = e.script;
      return [e.path, `script of ${s.name}`];
    }
    case 'set_semantic_data':
      need(root, e.path).semantic_data = e.data ?? {};
      return [e.path, `semantic data of ${e.path}`];
    case 'set_meta':
      need(root, e.path).meta = e.meta ?? {};
      return [e.path, `layout of ${need(root, e.path).name}`];
    case 'add_state': {
      const c = needContainer(root, e.parent);
      const st = clone(e.state);
      checkName(st.name);
      while (!st.id || st.id === c.id || c.kind.states[st.id]) st.id = Math.random().toString(36).slice(2, 8).toUpperCase().replace(/[^A-Z]/g, 'X').padEnd(6, 'Q');
      const entries = Object.entries(c.kind.states);
      const idx = Math.min(e.index ?? entries.length, entries.length);
      entries.splice(idx, 0, [st.id, st]);
      c.kind.states = Object.fromEntries(entries);
      if (c.kind.type === 'barrier_concurrency' && st.id !== 'unique_decider_state_id')
        for (const o of Object.values(st.outcomes)) if (o.id >= 0) c.kind.transitions[nextConnId(c.kind.transitions)] = { id: globalCounter - 1, from_state: st.id, from_outcome: o.id, to_state: 'unique_decider_state_id', to_outcome: null };
      e.state.id = st.id;
      return [e.parent, `add state ${st.name} to ${c.name}`];
    }
    case 'remove_state': {
      const pp = parentOf(e.path) ?? refuse('the root state cannot be removed');
      const c = needContainer(root, pp);
      const id = e.path.slice(pp.length + 1);
      if (id === 'unique_decider_state_id') refuse('the decider of a barrier state cannot be removed');
      const s = c.kind.states[id] ?? refuse(`no state at ${e.path}`);
      delete c.kind.states[id];
      for (const [k, t] of Object.entries(c.kind.transitions)) if (t.from_state === id || t.to_state === id) delete c.kind.transitions[k];
      for (const [k, f] of Object.entries(c.kind.data_flows)) if (f.from_state === id || f.to_state === id) delete c.kind.data_flows[k];
      m.breakpoints = m.breakpoints.filter((b) => b.path !== e.path && !b.path.startsWith(e.path + '/'));
      return [pp, `remove state ${s.name}`];
    }
    case 'add_outcome': {
      const s = need(root, e.path);
      if (s.kind.type === 'library') refuse('library states cannot get outcomes');
      checkName(e.name);
      if (Object.values(s.outcomes).some((o) => o.name === e.name)) refuse(`${s.name} already has an outcome named ${e.name}`);
      const id = e.id ?? freeId(Object.values(s.outcomes).map((o) => o.id));
      s.outcomes[id] = { id, name: e.name };
      e.id = id;
      return [parentOf(e.path) ?? e.path, `add outcome ${e.name} to ${s.name}`];
    }
    case 'remove_outcome': {
      const s = need(root, e.path);
      if (e.id < 0) refuse('aborted and preempted cannot be removed');
      if (!s.outcomes[e.id]) refuse(`${s.name} has no outcome ${e.id}`);
      delete s.outcomes[e.id];
      const pp = parentOf(e.path);
      if (pp) {
        const c = stateAt(root, pp);
        for (const [k, t] of Object.entries(c.kind.transitions)) if (t.from_state === s.id && t.from_outcome === e.id) delete c.kind.transitions[k];
      }
      if (isContainer(s)) for (const [k, t] of Object.entries(s.kind.transitions)) if (t.to_state === s.id && t.to_outcome === e.id) delete s.kind.transitions[k];
      return [pp ?? e.path, `remove outcome ${e.id} of ${s.name}`];
    }
    case 'rename_outcome': {
      const s = need(root, e.path);
      checkName(e.name);
      const o = s.outcomes[e.id] ?? refuse(`${s.name} has no outcome ${e.id}`);
      if (e.id < 0) refuse('aborted and preempted cannot be renamed');
      if (Object.values(s.outcomes).some((x) => x.name === e.name && x.id !== e.id)) refuse(`${s.name} already has an outcome named ${e.name}`);
      o.name = e.name;
      return [parentOf(e.path) ?? e.path, `rename outcome ${e.id} of ${s.name}`];
    }
    case 'add_port': {
      const s = need(root, e.path);
      if (s.kind.type === 'library') refuse('library states cannot get ports');
      checkName(e.name);
      const g = portGroup(s, e.kind);
      if (Object.values(g).some((p) => p.name === e.name)) refuse(`${s.name} already has a${e.kind === 'input' ? 'n input' : e.kind === 'output' ? 'n output' : ' scoped variable'} named ${e.name}`);
      const id = e.id ?? freeId(allPorts(s).map((p) => p.id));
      if (allPorts(s).some((p) => p.id === id)) refuse(`port id ${id} is taken`);
      g[id] = { id, name: e.name, data_type: e.data_type ?? 'NoneType', default_value: e.default_value ?? null };
      e.id = id;
      return [parentOf(e.path) ?? e.path, `add ${e.kind} port ${e.name} to ${s.name}`];
    }
    case 'remove_port': {
      const s = need(root, e.path);
      const g = portGroup(s, e.kind);
      if (!g[e.id]) refuse(`${s.name} has no ${e.kind} port ${e.id}`);
      delete g[e.id];
      const pp = parentOf(e.path);
      const drop = (c, sid) => {
        for (const [k, f] of Object.entries(c.kind.data_flows)) if ((f.from_state === sid && f.from_key === e.id) || (f.to_state === sid && f.to_key === e.id)) delete c.kind.data_flows[k];
      };
      if (pp) drop(stateAt(root, pp), s.id);
      if (isContainer(s)) drop(s, s.id);
      return [pp ?? e.path, `remove ${e.kind} port ${e.id} of ${s.name}`];
    }
    case 'rename_port': {
      const s = need(root, e.path);
      checkName(e.name);
      const g = portGroup(s, e.kind);
      const p = g[e.id] ?? refuse(`${s.name} has no ${e.kind} port ${e.id}`);
      if (Object.values(g).some((x) => x.name === e.name && x.id !== e.id)) refuse(`${s.name} already has a port named ${e.name}`);
      p.name = e.name;
      return [parentOf(e.path) ?? e.path, `rename port ${e.id} of ${s.name}`];
    }
    case 'set_port_type': {
      const s = need(root, e.path);
      const p = portGroup(s, e.kind)[e.id] ?? refuse(`${s.name} has no ${e.kind} port ${e.id}`);
      if (!/^[A-Za-z_][\w.]*$/.test(e.data_type)) refuse(`unknown data type ${e.data_type}`);
      p.data_type = e.data_type;
      if ('default_value' in e) p.default_value = e.default_value;
      return [parentOf(e.path) ?? e.path, `type of port ${p.name}`];
    }
    case 'set_port_default': {
      const s = need(root, e.path);
      const p = portGroup(s, e.kind)[e.id] ?? refuse(`${s.name} has no ${e.kind} port ${e.id}`);
      p.default_value = convert(e.default_value, p.data_type);
      return [e.path, `default of port ${p.name}`];
    }
    case 'add_transition': {
      const c = needContainer(root, e.container);
      const t = { id: e.id ?? nextConnId(c.kind.transitions), from_state: e.from_state ?? null, from_outcome: e.from_outcome ?? null, to_state: e.to_state, to_outcome: e.to_outcome ?? null };
      if (c.kind.transitions[t.id]) refuse(`transition id ${t.id} is taken`);
      checkTransition(c, t);
      c.kind.transitions[t.id] = t;
      e.id = t.id;
      return [e.container, `add transition in ${c.name}`];
    }
    case 'modify_transition': {
      const c = needContainer(root, e.container);
      if (!c.kind.transitions[e.id]) refuse(`no transition ${e.id}`);
      const t = { id: e.id, from_state: e.from_state ?? null, from_outcome: e.from_outcome ?? null, to_state: e.to_state, to_outcome: e.to_outcome ?? null };
      checkTransition(c, t, e.id);
      c.kind.transitions[e.id] = t;
      return [e.container, `change transition in ${c.name}`];
    }
    case 'remove_transition': {
      const c = needContainer(root, e.container);
      if (!c.kind.transitions[e.id]) refuse(`no transition ${e.id} in ${c.name}`);
      delete c.kind.transitions[e.id];
      return [e.container, `remove transition in ${c.name}`];
    }
    case 'add_data_flow':
    case 'modify_data_flow': {
      const c = needContainer(root, e.container);
      const id = e.op === 'add_data_flow' ? e.id ?? nextConnId(c.kind.data_flows) : e.id;
      if (e.op === 'modify_data_flow' && !c.kind.data_flows[id]) refuse(`no data flow ${id}`);
      const f = { id, from_state: e.from_state, from_key: e.from_key, to_state: e.to_state, to_key: e.to_key };
      checkDataFlow(c, f);
      c.kind.data_flows[id] = f;
      e.id = id;
      return [e.container, `${e.op === 'add_data_flow' ? 'add' : 'change'} data flow in ${c.name}`];
    }
    case 'remove_data_flow': {
      const c = needContainer(root, e.container);
      if (!c.kind.data_flows[e.id]) refuse(`no data flow ${e.id} in ${c.name}`);
      delete c.kind.data_flows[e.id];
      return [e.container, `remove data flow in ${c.name}`];
    }
    case 'change_state_type': {
      const s = need(root, e.path);
      if (s.kind.type === 'library' || s.kind.type === 'decider') refuse(`the type of a ${s.kind.type} state cannot be changed`);
      const t = e.state_type;
      if (!['execution', 'hierarchy', 'preemptive_concurrency', 'barrier_concurrency'].includes(t)) refuse(`unknown state type ${t}`);
      if (t === 'execution') {
        if (isContainer(s) && Object.keys(s.kind.states).length) refuse('a state with children cannot become an execution state (remove or ungroup them first)');
        s.kind = { type: 'execution', script: 'def execute(self, inputs, outputs, gvm):\n    return 0\n' };
      } else if (!isContainer(s)) s.kind = { type: t, states: {}, transitions: {}, data_flows: {}, scoped_variables: {} };
      else {
        s.kind.type = t;
        if (t !== 'hierarchy') for (const [k, x] of Object.entries(s.kind.transitions)) if (x.from_state === null) delete s.kind.transitions[k];
      }
      if (t === 'barrier_concurrency' && !s.kind.states.unique_decider_state_id)
        s.kind.states.unique_decider_state_id = { id: 'unique_decider_state_id', name: 'Decider', description: null, outcomes: { '-2': { id: -2, name: 'preempted' }, '-1': { id: -1, name: 'aborted' }, 0: { id: 0, name: 'success' } }, input_data_ports: {}, output_data_ports: {}, semantic_data: {}, meta: null, kind: { type: 'decider', script: 'def execute(self, inputs, outputs, gvm):\n    return 0\n' } };
      return [parentOf(e.path) ?? e.path, `change type of ${s.name} to ${t}`];
    }
    case 'group': {
      const c = needContainer(root, e.container);
      const ids = e.states ?? [];
      if (!ids.length) refuse('nothing to group');
      for (const id of ids) if (!c.kind.states[id]) refuse(`${id} is not a child of ${c.name}`);
      let nid = e.new_state_id ?? 'GROUPX';
      while (c.kind.states[nid]) nid = 'G' + Math.random().toString(36).slice(2, 7).toUpperCase();
      const g = { id: nid, name: e.name ?? 'Group', description: null, outcomes: { '-2': { id: -2, name: 'preempted' }, '-1': { id: -1, name: 'aborted' } }, input_data_ports: {}, output_data_ports: {}, semantic_data: {}, meta: null, kind: { type: 'hierarchy', states: {}, transitions: {}, data_flows: {}, scoped_variables: {} } };
      for (const id of ids) {
        g.kind.states[id] = c.kind.states[id];
        delete c.kind.states[id];
      }
      for (const [k, t] of Object.entries(c.kind.transitions))
        if (ids.includes(t.from_state) || ids.includes(t.to_state)) {
          if (ids.includes(t.from_state) && ids.includes(t.to_state)) g.kind.transitions[k] = t;
          delete c.kind.transitions[k];
        }
      for (const [k, f] of Object.entries(c.kind.data_flows))
        if (ids.includes(f.from_state) || ids.includes(f.to_state)) {
          if (ids.includes(f.from_state) && ids.includes(f.to_state)) g.kind.data_flows[k] = f;
          delete c.kind.data_flows[k];
        }
      c.kind.states[nid] = g;
      return [e.container, `group ${ids.length} states in ${c.name}`];
    }
    case 'ungroup': {
      const pp = parentOf(e.path) ?? refuse('the root state cannot be ungrouped');
      const c = needContainer(root, pp);
      const s = needContainer(root, e.path);
      delete c.kind.states[s.id];
      for (const [id, ch] of Object.entries(s.kind.states)) c.kind.states[id] = ch;
      for (const t of Object.values(s.kind.transitions)) if (t.from_state && t.to_state !== s.id) c.kind.transitions[nextConnId(c.kind.transitions)] = { ...t, id: globalCounter - 1 };
      for (const f of Object.values(s.kind.data_flows)) if (f.from_state !== s.id && f.to_state !== s.id) c.kind.data_flows[nextConnId(c.kind.data_flows)] = { ...f, id: globalCounter - 1 };
      for (const [k, t] of Object.entries(c.kind.transitions)) if (t.from_state === s.id || t.to_state === s.id) delete c.kind.transitions[k];
      for (const [k, f] of Object.entries(c.kind.data_flows)) if (f.from_state === s.id || f.to_state === s.id) delete c.kind.data_flows[k];
      return [pp, `ungroup ${s.name}`];
    }
    case 'replace_state': {
      const pp = parentOf(e.path);
      if (!pp) {
        Object.assign(root, clone(e.state));
        return [root.id, 'replace root'];
      }
      const c = needContainer(root, pp);
      c.kind.states[e.path.slice(pp.length + 1)] = clone(e.state);
      return [pp, `replace ${e.path}`];
    }
    case 'set_runtime_value': {
      const s = need(root, e.path);
      if (s.kind.type !== 'library') refuse('only library states have runtime values');
      const k = e.kind === 'input' ? 'input' : 'output';
      const port = s[`${k}_data_ports`][e.id];
      if (!port) refuse(`library state ${e.path} has no ${k} port ${e.id}`);
      s.kind[`${k}_data_port_runtime_values`][e.id] = convert(e.value, port.data_type);
      s.kind[`use_runtime_value_${k}_data_ports`][e.id] = !!e.use_runtime_value;
      return [e.path, `runtime value of ${s.name}`];
    }
    default:
      refuse(`the mock server does not implement edit ${e.op}`);
  }
}

function convert(v, type) {
  if (typeof v !== 'string') return v;
  if (v === 'None') return null;
  if (v.length > 1 && v.startsWith('$')) return v;
  switch (type) {
    case 'int': {
      if (!/^-?\d+$/.test(v.trim())) refuse(`"${v}" is not an int`);
      return parseInt(v, 10);
    }
    case 'float': {
      const f = Number(v);
      if (!isFinite(f)) refuse(`"${v}" is not a float`);
      return f;
    }
    case 'bool':
      return ['True', 'true', '1'].includes(v.trim());
    case 'list':
    case 'dict':
      try {
        return JSON.parse(v);
      } catch {
        refuse(`"${v}" is not a ${type}`);
      }
      break;
    default:
      return v;
  }
}

function doEdit(m, edit, by, layout = false) {
  const wasClean = !m.dirty;
  const before = clone(m.model.root);
  const root = clone(m.model.root);
  const e = clone(edit);
  const [scope, description] = applyEdit(m, root, e);
  m.model.root = root;
  m.undo.push({ description, before, after: null, scope });
  m.redo = [];
  // the automatic layout of a machine opened without one keeps a clean machine clean (as the real server)
  m.dirty = !(layout && wasClean);
  publishEdit(m, e, scope, description, by);
  return { edit: e, scope };
}

function publishEdit(m, e, scope, description, by) {
  const st = scope ? stateAt(m.model.root, scope) : null;
  emit({ kind: 'edit', machine_id: m.id, description, edit: e, scope: st ? scope : m.model.root.id, state: st ?? m.model.root, dirty: m.dirty, undo: m.undo.map((u) => u.description), redo: m.redo.map((u) => u.description), by });
}

// ------------------------------------------------------------------ fake execution

function setMode(m, mode) {
  m.mode = mode;
  emit({ kind: 'execution_mode', machine_id: m.id, mode, mode_number: MODES[mode] });
}

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

class Stopped extends Error {}

function pickOutcome(s) {
  const user = Object.values(s.outcomes).filter((o) => o.id >= 0).sort((a, b) => a.id - b.id);
  if (s.kind.script) {
    const mm = /return\s+["']([^"']+)["']/.exec(s.kind.script) ?? /return\s+(\d+)/.exec(s.kind.script);
    if (mm) {
      const o = user.find((x) => x.name === mm[1] || String(x.id) === mm[1]);
      if (o) return o;
    }
  }
  return user[0] ?? s.outcomes['-1'];
}

async function gate(m, run, path) {
  for (;;) {
    if (run.stopped) throw new Stopped();
    const bp = m.breakpoints.find((b) => b.path === path && b.enabled !== false);
    if (run.runTo === path) {
      // as the real server (and RAFCON): the mode stays RUN_TO_SELECTED_STATE while it holds
      run.runTo = null;
      run.hold = true;
      emit({ kind: 'held', machine_id: m.id, path, breakpoint: false });
    } else if (bp && run.lastHeld !== path) {
      run.hold = true;
      setMode(m, 'PAUSED');
      emit({ kind: 'breakpoint_hit', machine_id: m.id, path });
      emit({ kind: 'held', machine_id: m.id, path, breakpoint: true });
    }
    if (!run.hold && !(run.stepMode && !run.stepAllowed)) break;
    if (!run.hold) emit({ kind: 'held', machine_id: m.id, path, breakpoint: false });
    run.lastHeld = path;
    await new Promise((r) => (run.wake = r));
    run.wake = null;
    if (run.stepAllowed) {
      run.stepAllowed = false;
      break;
    }
  }
  run.lastHeld = null;
}

async function runState(m, run, s, path, inputs) {
  await gate(m, run, path);
  m.active.add(path);
  emit({ kind: 'state_entered', machine_id: m.id, path, name: s.name, state_type: s.kind.type, run_id: run.id, inputs });
  run.items.push({ id: run.items.length + 1, kind: 'call', call_type: 'EXECUTE', path, name: s.name, inputs, time: Date.now() / 1000 });
  let outcome;
  const outputs = {};
  for (const p of Object.values(s.output_data_ports)) outputs[p.name] = p.default_value;
  if (isContainer(s)) {
    const k = s.kind;
    // the container's scope: its inputs, scoped variables and the outputs of its children, by (state id, port id)
    const scope = new Map();
    for (const p of Object.values(s.input_data_ports)) scope.set(`${s.id}|${p.id}`, inputs[p.name] ?? p.default_value);
    for (const p of Object.values(k.scoped_variables)) scope.set(`${s.id}|${p.id}`, p.default_value);
    for (const f of Object.values(k.data_flows))
      if (f.from_state === s.id && f.to_state === s.id && scope.has(`${s.id}|${f.from_key}`)) scope.set(`${s.id}|${f.to_key}`, scope.get(`${s.id}|${f.from_key}`));
    const inputsOf = (child) => {
      const o = {};
      for (const p of Object.values(child.input_data_ports)) o[p.name] = p.default_value;
      for (const f of Object.values(k.data_flows))
        if (f.to_state === child.id && scope.has(`${f.from_state}|${f.from_key}`)) {
          const p = child.input_data_ports[f.to_key];
          if (p) o[p.name] = scope.get(`${f.from_state}|${f.from_key}`);
        }
      return o;
    };
    const collect = (child, outs) => {
      for (const p of Object.values(child.output_data_ports)) if (p.name in outs) scope.set(`${child.id}|${p.id}`, outs[p.name]);
      for (const f of Object.values(k.data_flows))
        if (f.from_state === child.id && f.to_state === s.id && scope.has(`${child.id}|${f.from_key}`)) scope.set(`${s.id}|${f.to_key}`, scope.get(`${child.id}|${f.from_key}`));
    };
    run.collect = run.collect ?? new Map();
    if (k.type === 'hierarchy') {
      let t = Object.values(k.transitions).find((x) => x.from_state === null);
      // start from a selected state: enter the containers on its path and begin there
      if (run.startFrom && run.startFrom.startsWith(path + '/')) {
        const next = run.startFrom.slice(path.length + 1).split('/')[0];
        if (run.startFrom === `${path}/${next}`) run.startFrom = null;
        t = { from_state: null, to_state: next };
      }
      let steps = 0;
      while (t && t.to_state !== s.id) {
        if (++steps > 200) {
          outcome = s.outcomes['-1'];
          break;
        }
        const child = k.states[t.to_state];
        const co = await runState(m, run, child, `${path}/${child.id}`, inputsOf(child));
        collect(child, run.lastOutputs ?? {});
        t = Object.values(k.transitions).find((x) => x.from_state === child.id && x.from_outcome === co.id);
        if (!t) {
          outcome = co.id < 0 ? s.outcomes[String(co.id)] : s.outcomes['-1'];
          break;
        }
      }
      if (!outcome) outcome = t ? s.outcomes[String(t.to_outcome)] : s.outcomes['-1'];
      for (const p of Object.values(s.output_data_ports)) if (scope.has(`${s.id}|${p.id}`)) outputs[p.name] = scope.get(`${s.id}|${p.id}`);
    } else {
      let last = null;
      for (const child of Object.values(k.states))
        if (child.id !== 'unique_decider_state_id') {
          last = await runState(m, run, child, `${path}/${child.id}`, inputsOf(child));
          collect(child, run.lastOutputs ?? {});
        }
      if (k.states.unique_decider_state_id) await runState(m, run, k.states.unique_decider_state_id, `${path}/unique_decider_state_id`, inputsOf(k.states.unique_decider_state_id));
      outcome = Object.values(s.outcomes).find((o) => o.id >= 0) ?? s.outcomes['-1'];
      void last;
    }
  } else {
    const msg = /self\.logger\.(info|debug|warning|error)\(\s*["']([^"']*)["']/.exec(s.kind.script ?? '');
    emit({ kind: 'log', machine_id: m.id, path, level: msg ? msg[1].toUpperCase() : 'DEBUG', logger: s.name, message: msg ? msg[2] : `running ${s.name}`, time: new Date().toISOString() });
    const until = Date.now() + STEP_MS;
    while (Date.now() < until) {
      if (run.stopped) break;
      await sleep(Math.min(50, until - Date.now()));
    }
    if (run.stopped) outcome = s.outcomes['-2'];
    else outcome = pickOutcome(s);
    // a fake computation: int outputs are the input of the same name (or the first int input) plus one
    const firstInt = Object.values(s.input_data_ports).find((p) => p.data_type === 'int');
    for (const p of Object.values(s.output_data_ports))
      outputs[p.name] = p.data_type === 'int' ? Number(inputs[p.name] ?? (firstInt ? inputs[firstInt.name] : -1) ?? -1) + 1 : p.default_value;
  }
  m.active.delete(path);
  run.lastOutputs = outputs;
  emit({ kind: 'state_left', machine_id: m.id, path, outcome: { id: outcome.id, name: outcome.name }, outputs });
  run.items.push({ id: run.items.length + 1, kind: 'return', call_type: 'EXECUTE', path, name: s.name, outputs, outcome: { id: outcome.id, name: outcome.name }, time: Date.now() / 1000 });
  if (run.stopped && !run.finishing) throw new Stopped();
  return outcome;
}

async function startRun(m, opts = {}) {
  if (m.run) return;
  const run = { id: `r${m.runs.length + 1}`, startFrom: opts.startFrom ?? null, stopped: false, hold: false, stepMode: !!opts.stepMode, stepAllowed: false, runTo: opts.runTo ?? null, wake: null, items: [], started: new Date().toISOString(), finished: null, outcome: null };
  m.run = run;
  m.runs.push(run);
  m.runId = run.id;
  setMode(m, opts.stepMode ? 'STEP_MODE' : opts.runTo ? 'RUN_TO_SELECTED_STATE' : opts.only ? 'RUN_ONLY_SELECTED_STATE' : 'STARTED');
  emit({ kind: 'run_started', machine_id: m.id, run_id: run.id });
  let outcome = null;
  try {
    if (opts.only) {
      const s = stateAt(m.model.root, opts.only);
      for (const anc of ancestors(opts.only)) m.active.add(anc);
      outcome = await runState(m, run, s, opts.only, {});
    } else outcome = await runState(m, run, m.model.root, m.model.root.id, {});
  } catch (err) {
    if (!(err instanceof Stopped)) throw err;
  }
  m.active.clear();
  run.finished = new Date().toISOString();
  run.outcome = run.stopped ? { id: -2, name: 'preempted' } : outcome ? { id: outcome.id, name: outcome.name } : null;
  emit({ kind: 'run_finished', machine_id: m.id, run_id: run.id, outcome: run.outcome, outputs: {} });
  m.run = null;
  setMode(m, 'FINISHED');
}

function ancestors(path) {
  const ids = path.split('/');
  return ids.slice(0, -1).map((_, i) => ids.slice(0, i + 1).join('/'));
}

function wake(run) {
  run.wake?.();
}

// ------------------------------------------------------------------ commands

const ROLE_RANK = { viewer: 0, operator: 1, editor: 2 };
const NEEDS = {
  edit: 'editor', undo: 'editor', redo: 'editor', set_script: 'editor', insert_library: 'editor', new_machine: 'editor', open_machine: 'editor', close_machine: 'editor', save_machine: 'editor', save_machine_as: 'editor',
  start: 'operator', pause: 'operator', resume: 'operator', stop: 'operator', step_into: 'operator', step_over: 'operator', step_out: 'operator', step_back: 'operator', run_to: 'operator', run_only: 'operator', start_from_history: 'operator', add_breakpoint: 'operator', remove_breakpoint: 'operator', enable_breakpoint: 'operator', set_global_variable: 'operator', delete_global_variable: 'operator',
};

class CmdError extends Error {
  constructor(code, message) {
    super(message);
    this.code = code;
  }
}

function machineOf(msg) {
  const m = machines.get(msg.machine_id);
  if (!m) throw new CmdError('unknown_machine', `no machine ${msg.machine_id}`);
  return m;
}

function handle(client, msg) {
  const need = NEEDS[msg.cmd];
  if (need && ROLE_RANK[client.role] < ROLE_RANK[need]) throw new CmdError('forbidden', `${msg.cmd} needs role ${need}`);
  switch (msg.cmd) {
    case 'ping':
      return { seq };
    case 'get_script': {
      const s = stateAt(machineOf(msg).model.root, msg.path);
      if (!s || !('script' in s.kind)) throw new CmdError('not_found', `no script at ${msg.path}`);
      return { script: s.kind.script ?? '' };
    }
    case 'list_folder': {
      // the folders of the machines given on the command line, as `rafcon serve` allows them
      const roots = [...new Set(files.map((f) => dirname(resolve(f))))];
      const isMachine = (d) => existsSync(join(d, 'statemachine.json'));
      if (typeof msg.path !== 'string') return { roots: roots.map((r) => ({ path: r, is_machine: isMachine(r) })) };
      const dir = resolve(msg.path);
      if (!roots.some((r) => dir === r || dir.startsWith(r + '/'))) throw new CmdError('forbidden_path', `${dir} is outside the server's folders`);
      if (!existsSync(dir)) throw new CmdError('io_error', `${dir}: no such folder`);
      const folders = readdirSync(dir, { withFileTypes: true })
        .filter((e) => e.isDirectory() && !e.name.startsWith('.'))
        .map((e) => ({ name: e.name, path: join(dir, e.name), is_machine: isMachine(join(dir, e.name)) }))
        .sort((a, b) => a.name.localeCompare(b.name));
      return { path: dir, is_machine: isMachine(dir), folders };
    }
    case 'list_libraries':
      return { libraries: LIBRARIES.map(({ library_path, library_name }) => ({ library_path, library_name })), roots: LIB_ROOTS };
    case 'get_library_content': {
      const l = LIBRARIES.find((x) => x.library_path === msg.library_path && x.library_name === msg.library_name);
      if (!l) throw new CmdError('not_found', 'no such library');
      return { state: l.root };
    }
    case 'list_global_variables':
      return { global_variables: globals };
    case 'list_runs':
      return { runs: machineOf(msg).runs.map((r) => ({ run_id: r.id, started: r.started, finished: r.finished, outcome: r.outcome })) };
    case 'get_history': {
      const r = machineOf(msg).runs.find((x) => x.id === msg.run_id);
      if (!r) throw new CmdError('not_found', `no run ${msg.run_id}`);
      return { items: r.items };
    }
    case 'edit':
    case 'set_script': {
      const m = machineOf(msg);
      const edit = msg.cmd === 'set_script' ? { op: 'set_script', path: msg.path, script: msg.script } : msg.edit;
      if (!edit || typeof edit.op !== 'string') throw new CmdError('bad_request', 'edit needs an op');
      try {
        return doEdit(m, edit, client.name, msg.layout === true);
      } catch (err) {
        if (err instanceof Refused) throw Object.assign(new CmdError('edit_refused', err.message), { diagnostics: [] });
        throw new CmdError('edit_refused', String(err?.message ?? err));
      }
    }
    case 'undo':
    case 'redo': {
      const m = machineOf(msg);
      const from = msg.cmd === 'undo' ? m.undo : m.redo;
      const to = msg.cmd === 'undo' ? m.redo : m.undo;
      const u = from.pop();
      if (!u) throw new CmdError(msg.cmd === 'undo' ? 'nothing_to_undo' : 'nothing_to_redo', `nothing to ${msg.cmd}`);
      const current = clone(m.model.root);
      m.model.root = clone(u.before);
      to.push({ description: u.description, before: current, scope: u.scope });
      m.dirty = true;
      publishEdit(m, { op: msg.cmd }, m.model.root.id, `${msg.cmd} ${u.description}`, client.name);
      return { description: u.description };
    }
    case 'insert_library': {
      const m = machineOf(msg);
      const l = LIBRARIES.find((x) => x.library_path === msg.library_path && x.library_name === msg.library_name);
      if (!l) throw new CmdError('not_found', `no library ${msg.library_path}/${msg.library_name}`);
      const st = {
        id: 'LIB' + Math.random().toString(36).slice(2, 5).toUpperCase().replace(/[^A-Z]/g, 'Q'),
        name: msg.name ?? l.library_name, description: null, outcomes: clone(l.root.outcomes), input_data_ports: clone(l.root.input_data_ports), output_data_ports: clone(l.root.output_data_ports), semantic_data: {}, meta: msg.meta ?? null,
        kind: { type: 'library', library_path: l.library_path, library_name: l.library_name, version: '0.1', input_data_port_runtime_values: {}, use_runtime_value_input_data_ports: {}, output_data_port_runtime_values: {}, use_runtime_value_output_data_ports: {} },
      };
      const r = doEdit(m, { op: 'add_state', parent: msg.parent, state: st }, client.name);
      return { path: `${msg.parent}/${r.edit.state.id}` };
    }
    case 'new_machine': {
      const t = msg.state_type ?? 'hierarchy';
      const root = { id: 'ROOTST', name: msg.name ?? 'new state machine', description: null, outcomes: { '-2': { id: -2, name: 'preempted' }, '-1': { id: -1, name: 'aborted' }, 0: { id: 0, name: 'success' } }, input_data_ports: {}, output_data_ports: {}, semantic_data: {}, meta: null, kind: t === 'execution' ? { type: 'execution', script: 'def execute(self, inputs, outputs, gvm):\n    return 0\n' } : { type: t, states: {}, transitions: {}, data_flows: {}, scoped_variables: {} } };
      const m = addMachine({ root, creation_time: new Date().toISOString().slice(0, 19).replace('T', ' '), version: null, used_rafcon_version: '2.4.0', meta: {} }, null);
      emit({ kind: 'machine_opened', machine_id: m.id, machine: machineInfo(m) });
      return { machine_id: m.id };
    }
    case 'open_machine': {
      if (!existsSync(msg.path)) throw new CmdError('not_found', `no state machine at ${msg.path}`);
      const m = loadMachine(msg.path);
      emit({ kind: 'machine_opened', machine_id: m.id, machine: machineInfo(m) });
      return { machine_id: m.id };
    }
    case 'close_machine': {
      const m = machineOf(msg);
      if (m.dirty && !msg.force) throw new CmdError('unsaved_changes', `${m.model.root.name} has unsaved changes`);
      machines.delete(m.id);
      emit({ kind: 'machine_closed', machine_id: m.id });
      return {};
    }
    case 'save_machine':
    case 'save_machine_as': {
      const m = machineOf(msg);
      const path = msg.cmd === 'save_machine_as' ? resolve(msg.path) : m.path;
      if (!path) throw new CmdError('no_path', 'the machine has no folder yet: use save_machine_as');
      writeMachineFolder(m.model, path);
      m.path = path;
      m.dirty = false;
      emit({ kind: 'saved', machine_id: m.id, path });
      return { path };
    }
    case 'start': {
      const m = machineOf(msg);
      if (m.run) {
        m.run.hold = false;
        m.run.stepMode = false;
        setMode(m, 'STARTED');
        wake(m.run);
        return {};
      }
      startRun(m, msg.start_from ? { startFrom: msg.start_from } : {});
      return {};
    }
    case 'pause': {
      const m = machineOf(msg);
      if (!m.run) throw new CmdError('not_running', `machine ${m.id} is not running`);
      m.run.hold = true;
      setMode(m, 'PAUSED');
      return {};
    }
    case 'start_from_history': {
      const m = machineOf(msg);
      if (typeof msg.item !== 'number') throw new CmdError('bad_request', 'field `item` is required (a history item id)');
      throw new CmdError('not_available', `start from history is not available in the mock server (run ${msg.run_id}, item ${msg.item}, machine ${m.id})`);
    }
    case 'resume': {
      const m = machineOf(msg);
      if (!m.run) throw new CmdError('not_running', `machine ${m.id} is not running`);
      m.run.hold = false;
      m.run.stepMode = false;
      setMode(m, 'STARTED');
      wake(m.run);
      return {};
    }
    case 'stop': {
      const m = machineOf(msg);
      if (!m.run) {
        if (m.mode !== 'STOPPED') setMode(m, 'STOPPED');
        return {};
      }
      m.run.stopped = true;
      setMode(m, 'STOPPED');
      wake(m.run);
      return {};
    }
    case 'step_into':
    case 'step_over':
    case 'step_out': {
      const m = machineOf(msg);
      if (!m.run) {
        startRun(m, { stepMode: true });
        return {};
      }
      m.run.stepMode = true;
      m.run.hold = false;
      m.run.stepAllowed = true;
      setMode(m, msg.cmd === 'step_into' ? 'FORWARD_INTO' : msg.cmd === 'step_over' ? 'FORWARD_OVER' : 'FORWARD_OUT');
      wake(m.run);
      setTimeout(() => m.run && m.mode.startsWith('FORWARD') && setMode(m, 'STEP_MODE'), 20);
      return {};
    }
    case 'step_back': {
      const m = machineOf(msg);
      if (!m.run) throw new CmdError('not_running', `machine ${m.id} is not running`);
      // as the real server for now
      throw new CmdError('not_available', 'step back is not available yet');
    }
    case 'run_to': {
      const m = machineOf(msg);
      if (m.run) {
        m.run.runTo = msg.path;
        m.run.hold = false;
        m.run.stepMode = false;
        setMode(m, 'RUN_TO_SELECTED_STATE');
        wake(m.run);
      } else startRun(m, { runTo: msg.path });
      return {};
    }
    case 'run_only': {
      const m = machineOf(msg);
      if (m.run) throw new CmdError('running', 'stop the running machine first');
      startRun(m, { only: msg.path });
      return {};
    }
    case 'add_breakpoint':
    case 'remove_breakpoint':
    case 'enable_breakpoint': {
      const m = machineOf(msg);
      if (msg.cmd === 'add_breakpoint' && !m.breakpoints.some((b) => b.path === msg.path)) m.breakpoints.push({ path: msg.path, enabled: true });
      if (msg.cmd === 'remove_breakpoint') m.breakpoints = m.breakpoints.filter((b) => b.path !== msg.path);
      if (msg.cmd === 'enable_breakpoint') for (const b of m.breakpoints) if (b.path === msg.path) b.enabled = !!msg.enabled;
      emit({ kind: 'breakpoints', machine_id: m.id, breakpoints: m.breakpoints });
      return {};
    }
    case 'set_global_variable':
      globals[msg.name] = msg.value;
      emit({ kind: 'global_variable', name: msg.name, value: msg.value });
      return {};
    case 'delete_global_variable':
      if (!(msg.name in globals)) throw new CmdError('not_found', `no global variable ${msg.name}`);
      delete globals[msg.name];
      emit({ kind: 'global_variable', name: msg.name, deleted: true });
      return {};
    default:
      throw new CmdError('unknown_command', `unknown command ${msg.cmd}`);
  }
}

// ------------------------------------------------------------------ transport

const MIME = { '.html': 'text/html', '.js': 'text/javascript', '.css': 'text/css', '.png': 'image/png', '.svg': 'image/svg+xml', '.json': 'application/json', '.woff2': 'font/woff2' };

const server = createServer((req, res) => {
  const url = new URL(req.url, 'http://x');
  if (url.pathname === '/api/health') {
    res.writeHead(200, { 'content-type': 'application/json' });
    return res.end(JSON.stringify({ ok: true, protocol: 1 }));
  }
  if (url.pathname.startsWith('/api/')) {
    res.writeHead(401);
    return res.end();
  }
  let p = join(DIST, decodeURIComponent(url.pathname));
  if (!p.startsWith(DIST) || !existsSync(p) || statSync(p).isDirectory()) p = join(DIST, 'index.html');
  if (!existsSync(p)) {
    res.writeHead(404);
    return res.end('GUI not built: run npm run build');
  }
  res.writeHead(200, { 'content-type': MIME[extname(p)] ?? 'application/octet-stream' });
  res.end(readFileSync(p));
});

const wss = new WebSocketServer({ noServer: true, maxPayload: 16 * 1024 * 1024 });

server.on('upgrade', (req, socket, head) => {
  const url = new URL(req.url, 'http://x');
  const proto = String(req.headers['sec-websocket-protocol'] ?? '');
  const token = url.searchParams.get('token') ?? (/token\.([^,\s]+)/.exec(proto)?.[1] ?? String(req.headers.authorization ?? '').replace(/^Bearer /, ''));
  if (url.pathname !== '/ws' || !TOKENS.has(token)) {
    socket.write('HTTP/1.1 401 Unauthorized\r\n\r\n');
    return socket.destroy();
  }
  wss.handleUpgrade(req, socket, head, (ws) => {
    const client = { ws, ready: false, role: TOKENS.get(token), name: 'client', since: 0 };
    clients.add(client);
    ws.on('close', () => clients.delete(client));
    ws.on('message', (data) => {
      let msg;
      try {
        msg = JSON.parse(String(data));
      } catch {
        return ws.send(JSON.stringify({ type: 'reply', id: null, ok: false, error: { code: 'bad_json', message: 'not JSON' } }));
      }
      if (!msg || typeof msg !== 'object' || Array.isArray(msg)) return ws.send(JSON.stringify({ type: 'reply', id: null, ok: false, error: { code: 'bad_request', message: 'not an object' } }));
      if (msg.cmd === 'hello') {
        client.name = msg.client ?? 'client';
        ws.send(JSON.stringify({ type: 'reply', id: msg.id, ok: true, result: { protocol: 1, role: client.role, server: 'rafcon-gui mock 0.1', session: randomBytes(4).toString('hex') } }));
        const last = msg.last_seq;
        if (typeof last === 'number' && (buffer.length === 0 || buffer[0].seq <= last + 1) && last <= seq) {
          for (const ev of buffer) if (ev.seq > last) ws.send(JSON.stringify(ev));
        } else ws.send(JSON.stringify(snapshot(typeof last === 'number')));
        client.since = seq;
        client.ready = true;
        return;
      }
      if (!client.ready) return ws.send(JSON.stringify({ type: 'reply', id: msg.id ?? null, ok: false, error: { code: 'hello_first', message: 'say hello first' } }));
      try {
        const result = handle(client, msg);
        ws.send(JSON.stringify({ type: 'reply', id: msg.id, ok: true, result }));
      } catch (err) {
        const error = { code: err.code ?? 'error', message: err.message ?? String(err) };
        if (err.diagnostics) error.diagnostics = err.diagnostics;
        ws.send(JSON.stringify({ type: 'reply', id: msg.id ?? null, ok: false, error }));
      }
    });
  });
});

server.listen(PORT, '127.0.0.1', () => {
  const { port } = server.address();
  console.log(`rafcon serve: listening on http://127.0.0.1:${port}/?token=${TOKEN}`);
});
