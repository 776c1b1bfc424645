// State editor: name, description, type, outcomes, data ports, scoped variables, live port values and the script.
import { lazy, Suspense, useEffect, useRef, useState } from 'react';
import type { Actions } from '../actions';
import { STATE_TYPE_LABEL } from '../model/edits';
import { editText, showValue } from '../format';
import { stateAt } from '../model/layout';
import type { Store } from '../model/store';
import { isContainer, isExecution, type DataPort, type Edit, type Json, type State, type StateType } from '../model/types';

const ScriptEditor = lazy(() => import('./ScriptEditor'));

/**
 * A text field that sends its value when Enter is pressed or it loses the focus. While the user is typing, changes
 * of the value from the server (e.g. a default converted after a type change) do not overwrite the typed text.
 */
function Field({ value, onCommit, testid, multiline }: { value: string; onCommit(v: string): unknown; testid?: string; multiline?: boolean }) {
  const [v, setV] = useState(value);
  const typing = useRef(false);
  useEffect(() => {
    if (!typing.current) setV(value);
  }, [value]);
  const change = (t: string) => {
    typing.current = true;
    setV(t);
  };
  // a refused edit puts the server's value back
  const commit = async () => {
    typing.current = false;
    if (v !== value && (await onCommit(v)) === false) setV(value);
  };
  const reset = () => {
    typing.current = false;
    setV(value);
  };
  if (multiline)
    return <textarea value={v} data-testid={testid} onChange={(e) => change(e.target.value)} onBlur={commit} rows={2} />;
  return (
    <input
      value={v}
      data-testid={testid}
      onChange={(e) => change(e.target.value)}
      onBlur={commit}
      onKeyDown={(e) => {
        if (e.key === 'Enter') commit();
        if (e.key === 'Escape') reset();
      }}
    />
  );
}

export function StateEditor({ store, actions }: { store: Store; actions: Actions }) {
  const m = store.machine;
  const path = store.selectedStatePaths()[0] ?? m?.model.root.id;
  const s = m && path ? stateAt(m.model.root, path) : null;
  const [script, setScript] = useState<{ path: string; text: string } | null>(null);
  const needFetch = !!(s && isExecution(s) && s.kind.script === null);
  useEffect(() => {
    if (!needFetch || !m || !path) return;
    store.send('get_script', { machine_id: m.id, path }).then((r) => setScript({ path, text: r?.script ?? '' }), () => {});
  }, [needFetch, m?.id, path]);
  if (!m || !s || !path) return <div className="muted">select a state</div>;
  const edit = (e: Edit) => store.edit(m.id, e);
  const shown = store.shown(m);
  const values = shown.values.get(path);
  const running = shown.active.has(path);
  const lib = s.kind.type === 'library';
  const portTable = (kind: 'input' | 'output' | 'scoped', ports: Record<string, DataPort>) => (
    <table className="ports" data-testid={`ports-${kind}`}>
      <tbody>
        {Object.values(ports).map((p) => (
          <tr key={p.id}>
            <td>
              <Field value={p.name} onCommit={(name) => edit({ op: 'rename_port', path, kind, id: p.id, name })} />
            </td>
            <td>
              <Field value={p.data_type} onCommit={(data_type) => edit({ op: 'set_port_type', path, kind, id: p.id, data_type })} />
            </td>
            <td>
              <Field value={editText(p.default_value)} onCommit={(t) => edit({ op: 'set_port_default', path, kind, id: p.id, default_value: t })} />
            </td>
            <td>
              {!lib && (
                <button title="remove" onClick={() => edit({ op: 'remove_port', path, kind, id: p.id })}>
                  ×
                </button>
              )}
            </td>
          </tr>
        ))}
      </tbody>
    </table>
  );
  // a library state's ports: the library's defaults, or the runtime values set on this use of it
  const runtimeTable = (kind: 'input' | 'output', ports: Record<string, DataPort>) => {
    if (s.kind.type !== 'library') return null;
    const k = s.kind;
    const values = (kind === 'input' ? k.input_data_port_runtime_values : k.output_data_port_runtime_values) ?? {};
    const flags = (kind === 'input' ? k.use_runtime_value_input_data_ports : k.use_runtime_value_output_data_ports) ?? {};
    return (
      <table className="ports" data-testid={`runtime-${kind}`}>
        <thead>
          <tr className="muted">
            <td>port</td>
            <td>type</td>
            <td title="use the runtime value instead of the library's default">use</td>
            <td>runtime value</td>
          </tr>
        </thead>
        <tbody>
          {Object.values(ports).map((p) => {
            const id = String(p.id);
            const use = flags[id] === true;
            const has = Object.prototype.hasOwnProperty.call(values, id);
            const value = has ? values[id] : p.default_value;
            const set = (v: Json, u: boolean) => edit({ op: 'set_runtime_value', path, kind, id: p.id, value: v, use_runtime_value: u });
            // the value the server has now: a click right after a value was committed must not send the one drawn before
            const latest = (): Json => {
              const now = store.machine && stateAt(store.machine.model.root, path);
              const nk = now && now.kind.type === 'library' ? now.kind : k;
              const vs = (kind === 'input' ? nk.input_data_port_runtime_values : nk.output_data_port_runtime_values) ?? {};
              return Object.prototype.hasOwnProperty.call(vs, id) ? vs[id] : p.default_value;
            };
            return (
              <tr key={p.id} data-testid="runtime-row" data-port={p.name}>
                <td>{p.name}</td>
                <td className="muted">{p.data_type}</td>
                <td>
                  <input type="checkbox" checked={use} data-testid="runtime-use" onChange={(e) => set(latest() ?? null, e.target.checked)} />
                </td>
                <td className={use ? '' : 'muted'}>
                  <Field value={editText(value)} testid="runtime-value" onCommit={(t) => set(t, true)} />
                </td>
              </tr>
            );
          })}
        </tbody>
      </table>
    );
  };
  const scriptText = isExecution(s) ? (s.kind.script ?? (script?.path === path ? script.text : null)) : null;
  return (
    <div className="stateeditor" data-testid="state-editor">
      <div className="subhead">
        {STATE_TYPE_LABEL[s.kind.type]} state <span className="muted">{path}</span>
      </div>
      <label className="fld">
        name <Field value={s.name} testid="state-name" onCommit={(name) => edit({ op: 'set_name', path, name })} />
      </label>
      {!lib && (
        <label className="fld">
          description <Field multiline value={s.description ?? ''} testid="state-description" onCommit={(description) => edit({ op: 'set_description', path, description })} />
        </label>
      )}
      {!lib && s.kind.type !== 'decider' && (
        <label className="fld">
          type
          <select value={s.kind.type} data-testid="state-type" onChange={(e) => edit({ op: 'change_state_type', path, state_type: e.target.value as StateType })} disabled={path === m.model.root.id && false}>
            {['execution', 'hierarchy', 'preemptive_concurrency', 'barrier_concurrency'].map((t) => (
              <option key={t} value={t}>
                {STATE_TYPE_LABEL[t]}
              </option>
            ))}
          </select>
        </label>
      )}
      {lib && s.kind.type === 'library' && (
        <div className="muted">
          library {s.kind.library_path}/{s.kind.library_name}
        </div>
      )}
      {(running || values) && (
        <div className="live" data-testid="live-values">
          <div className="subhead">{running ? 'running — port values' : 'last port values'}</div>
          {values?.inputs && Object.entries(values.inputs).map(([k, v]) => <div key={'i' + k}>in {k} = {showValue(v)}</div>)}
          {values?.outputs && Object.entries(values.outputs).map(([k, v]) => <div key={'o' + k}>out {k} = {showValue(v)}</div>)}
          {values?.outcome && <div>outcome: {values.outcome.name}</div>}
        </div>
      )}
      <div className="subhead">
        outcomes {!lib && <button onClick={() => actions.addOutcome(store.layout(m).byPath.get(path))} data-testid="add-outcome">+</button>}
      </div>
      <table className="ports" data-testid="outcomes">
        <tbody>
          {Object.values(s.outcomes)
            .filter((o) => o.id >= 0)
            .map((o) => (
              <tr key={o.id}>
                <td className="muted">{o.id}</td>
                <td>
                  <Field value={o.name} onCommit={(name) => edit({ op: 'rename_outcome', path, id: o.id, name })} />
                </td>
                <td>
                  {!lib && (
                    <button title="remove" onClick={() => edit({ op: 'remove_outcome', path, id: o.id })}>
                      ×
                    </button>
                  )}
                </td>
              </tr>
            ))}
        </tbody>
      </table>
      <div className="subhead">
        input ports {!lib && <button onClick={() => actions.addPort('input', store.layout(m).byPath.get(path))} data-testid="add-input">+</button>}
      </div>
      {lib ? runtimeTable('input', s.input_data_ports) : portTable('input', s.input_data_ports)}
      <div className="subhead">
        output ports {!lib && <button onClick={() => actions.addPort('output', store.layout(m).byPath.get(path))} data-testid="add-output">+</button>}
      </div>
      {lib ? runtimeTable('output', s.output_data_ports) : portTable('output', s.output_data_ports)}
      {isContainer(s) && (
        <>
          <div className="subhead">
            scoped variables <button onClick={() => actions.addPort('scoped', store.layout(m).byPath.get(path))} data-testid="add-scoped">+</button>
          </div>
          {portTable('scoped', s.kind.scoped_variables)}
        </>
      )}
      {isExecution(s) && scriptText !== null && (
        <Suspense fallback={<div className="muted">loading editor…</div>}>
          <ScriptEditor docKey={`${m.id}|${path}`} text={scriptText} onSave={(t) => store.edit(m.id, { op: 'set_script', path, script: t })} />
        </Suspense>
      )}
    </div>
  );
}

export type { State };
