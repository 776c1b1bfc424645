// Reads and writes state machines in RAFCON's flat folder format from/to the protocol's model JSON (mock server, e2e fixtures).
import { existsSync, mkdirSync, readdirSync, readFileSync, rmSync, statSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';

const Q = {
  execution: 'rafcon.core.states.execution_state.ExecutionState',
  hierarchy: 'rafcon.core.states.hierarchy_state.HierarchyState',
  preemptive_concurrency: 'rafcon.core.states.preemptive_concurrency_state.PreemptiveConcurrencyState',
  barrier_concurrency: 'rafcon.core.states.barrier_concurrency_state.BarrierConcurrencyState',
  decider: 'rafcon.core.states.barrier_concurrency_state.DeciderState',
  library: 'rafcon.core.states.library_state.LibraryState',
};
const TYPE_OF = Object.fromEntries(Object.entries(Q).map(([k, v]) => [v.split('.').pop(), k]));
const EL = 'rafcon.core.state_elements.';

/** JSON as RAFCON writes it: sorted keys, 4-space indent, ", " / ": " separators, ASCII only, no final newline. */
export function dumpRafconJson(v, ind = '') {
  const n = ind + '    ';
  if (Array.isArray(v)) return v.length ? `[\n${v.map((x) => n + dumpRafconJson(x, n)).join(', \n')}\n${ind}]` : '[]';
  if (v && typeof v === 'object') {
    let keys = Object.keys(v);
    const allInt = keys.length && keys.every((k) => /^-?\d+$/.test(k));
    keys = allInt ? keys.sort((a, b) => Number(a) - Number(b)) : keys.sort();
    return keys.length ? `{\n${keys.map((k) => `${n}${asciiJson(k)}: ${dumpRafconJson(v[k], n)}`).join(', \n')}\n${ind}}` : '{}';
  }
  if (typeof v === 'string') return asciiJson(v);
  return JSON.stringify(v);
}

function asciiJson(s) {
  return JSON.stringify(s).replace(/[\u007f-\uffff]/g, (c) => '\\u' + c.charCodeAt(0).toString(16).padStart(4, '0'));
}

const typeOut = (t) => ({ __type__: t.includes('.') ? t : `__builtin__.${t === 'None' ? 'NoneType' : t}` });
const typeIn = (t) => {
  const s = t && typeof t === 'object' ? t.__type__ : String(t ?? 'NoneType');
  return s.startsWith('__builtin__.') ? s.slice(12) : s.startsWith('builtins.') ? s.slice(9) : s;
};

function portsOut(ports, cls) {
  const o = {};
  for (const p of Object.values(ports ?? {}))
    o[p.id] = { __jsonqualname__: EL + cls, data_port_id: p.id, data_type: typeOut(p.data_type), default_value: p.default_value, name: p.name };
  return o;
}

function portsIn(ports) {
  const o = {};
  for (const p of Object.values(ports ?? {})) {
    const id = p.data_port_id ?? p.scoped_variable_id;
    o[id] = { id, name: p.name, data_type: typeIn(p.data_type), default_value: p.default_value ?? null };
  }
  return o;
}

export function sanitize(name) {
  return name.replace(/[ *]/g, '_').replace(/[^A-Za-z0-9_-]/g, '');
}

function coreData(s) {
  const t = s.kind.type;
  const outcomes = {};
  for (const o of Object.values(s.outcomes)) outcomes[o.id] = { __jsonqualname__: EL + 'logical_port.Outcome', name: o.name, outcome_id: o.id };
  if (t === 'library') {
    const k = s.kind;
    return {
      __jsonqualname__: Q.library, input_data_port_runtime_values: k.input_data_port_runtime_values ?? {}, library_name: k.library_name,
      library_path: k.library_path, name: s.name, outcomes, output_data_port_runtime_values: k.output_data_port_runtime_values ?? {},
      state_id: s.id, use_runtime_value_input_data_ports: k.use_runtime_value_input_data_ports ?? {},
      use_runtime_value_output_data_ports: k.use_runtime_value_output_data_ports ?? {}, version: k.version ?? '0.1',
    };
  }
  const d = {
    __jsonqualname__: Q[t], description: s.description ?? null, income: { __jsonqualname__: EL + 'logical_port.Income' },
    input_data_ports: portsOut(s.input_data_ports, 'data_port.InputDataPort'), name: s.name, outcomes,
    output_data_ports: portsOut(s.output_data_ports, 'data_port.OutputDataPort'), state_id: s.id,
  };
  if (s.kind.states) {
    d.scoped_variables = portsOut(s.kind.scoped_variables, 'scope.ScopedVariable');
    d.transitions = {};
    for (const x of Object.values(s.kind.transitions))
      d.transitions[x.id] = { __jsonqualname__: EL + 'transition.Transition', from_outcome: x.from_outcome, from_state: x.from_state, to_outcome: x.to_outcome, to_state: x.to_state, transition_id: x.id };
    d.data_flows = {};
    for (const x of Object.values(s.kind.data_flows))
      d.data_flows[x.id] = { __jsonqualname__: EL + 'data_flow.DataFlow', data_flow_id: x.id, from_key: x.from_key, from_state: x.from_state, to_key: x.to_key, to_state: x.to_state };
  }
  return d;
}

function writeState(s, dir) {
  mkdirSync(dir, { recursive: true });
  writeFileSync(join(dir, 'core_data.json'), dumpRafconJson(coreData(s)));
  if (s.meta && Object.keys(s.meta).length) writeFileSync(join(dir, 'meta_data.json'), dumpRafconJson(s.meta));
  if (s.semantic_data && Object.keys(s.semantic_data).length) writeFileSync(join(dir, 'semantic_data.json'), dumpRafconJson(s.semantic_data));
  if ((s.kind.type === 'execution' || s.kind.type === 'decider') && s.kind.script !== null && s.kind.script !== undefined)
    writeFileSync(join(dir, 'script.py'), s.kind.script);
  const keep = new Set();
  if (s.kind.states)
    for (const c of Object.values(s.kind.states)) {
      const name = `${sanitize(c.name)}_${c.id}`;
      keep.add(name);
      writeState(c, join(dir, name));
    }
  // sub-folders of states that no longer exist are deleted, as RAFCON does
  for (const e of readdirSync(dir)) {
    const p = join(dir, e);
    if (!keep.has(e) && statSync(p).isDirectory() && existsSync(join(p, 'core_data.json'))) rmSync(p, { recursive: true, force: true });
  }
}

/** Writes a model ({root, creation_time, …}) as a RAFCON 2.x flat state machine folder. */
export function writeMachineFolder(model, dir) {
  mkdirSync(dir, { recursive: true });
  writeFileSync(
    join(dir, 'statemachine.json'),
    dumpRafconJson({ creation_time: model.creation_time ?? '2026-01-01 00:00:00', state_machine_version: model.version ?? null, used_rafcon_version: model.used_rafcon_version ?? '2.4.0' }),
  );
  writeState(model.root, dir);
}

function readJson(p) {
  return JSON.parse(readFileSync(p, 'utf8'));
}

function readState(dir) {
  const d = readJson(join(dir, 'core_data.json'));
  const type = TYPE_OF[String(d.__jsonqualname__).split('.').pop()] ?? 'execution';
  const outcomes = {};
  for (const o of Object.values(d.outcomes ?? {})) outcomes[o.outcome_id] = { id: o.outcome_id, name: o.name };
  const meta = existsSync(join(dir, 'meta_data.json')) ? readJson(join(dir, 'meta_data.json')) : null;
  const semantic = existsSync(join(dir, 'semantic_data.json')) ? readJson(join(dir, 'semantic_data.json')) : {};
  const s = { id: d.state_id, name: d.name, description: d.description ?? null, outcomes, input_data_ports: portsIn(d.input_data_ports), output_data_ports: portsIn(d.output_data_ports), semantic_data: semantic, meta, kind: null };
  if (type === 'library') {
    s.kind = { type, library_path: d.library_path, library_name: d.library_name, version: d.version ?? null, input_data_port_runtime_values: d.input_data_port_runtime_values ?? {}, use_runtime_value_input_data_ports: d.use_runtime_value_input_data_ports ?? {}, output_data_port_runtime_values: d.output_data_port_runtime_values ?? {}, use_runtime_value_output_data_ports: d.use_runtime_value_output_data_ports ?? {} };
  } else if (type === 'execution' || type === 'decider') {
    const sp = join(dir, 'script.py');
    s.kind = { type, script: existsSync(sp) ? readFileSync(sp, 'utf8') : null };
  } else {
    const states = {};
    for (const e of readdirSync(dir).sort()) {
      const p = join(dir, e);
      if (statSync(p).isDirectory() && existsSync(join(p, 'core_data.json'))) {
        const c = readState(p);
        states[c.id] = c;
      }
    }
    const transitions = {};
    for (const t of Object.values(d.transitions ?? {})) transitions[t.transition_id] = { id: t.transition_id, from_state: t.from_state, from_outcome: t.from_outcome, to_state: t.to_state, to_outcome: t.to_outcome };
    const data_flows = {};
    for (const f of Object.values(d.data_flows ?? {})) data_flows[f.data_flow_id] = { id: f.data_flow_id, from_state: f.from_state, from_key: f.from_key, to_state: f.to_state, to_key: f.to_key };
    s.kind = { type, states, transitions, data_flows, scoped_variables: portsIn(d.scoped_variables) };
  }
  return s;
}

/** Reads a flat-layout machine folder (as written above, or by RAFCON ≥ 2.2) into the protocol's model JSON. */
export function readMachineFolder(dir) {
  const sm = readJson(join(dir, 'statemachine.json'));
  return { root: readState(dir), creation_time: sm.creation_time, version: sm.state_machine_version ?? null, used_rafcon_version: sm.used_rafcon_version, meta: {} };
}
