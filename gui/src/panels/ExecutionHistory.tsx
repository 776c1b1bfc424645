// Execution history: the runs, each call and return with its data; clicking an item selects and highlights the state.
import { useEffect, useState } from 'react';
import type { Actions } from '../actions';
import { showValue } from '../format';
import type { Run, RunItem, Store } from '../model/store';

interface ServerRun {
  run_id: string;
  started?: string | number;
  finished?: string | number | null;
  outcome?: { id: number; name: string } | null;
}

/** Items of get_history in whatever shape the server sends them, reduced to call/return records. */
function normaliseItem(x: any, i: number): RunItem {
  const type = String(x.type ?? x.kind ?? x.call_type ?? '').toLowerCase().includes('return') ? 'return' : 'call';
  return {
    seq: typeof x.seq === 'number' ? x.seq : i,
    id: typeof x.id === 'string' || typeof x.id === 'number' ? String(x.id) : typeof x.history_item_id === 'string' ? x.history_item_id : undefined,
    type,
    path: x.path ?? x.state_path ?? '',
    name: x.name ?? x.state_name ?? x.path ?? '',
    data: x.data ?? (type === 'call' ? x.inputs ?? x.input_data : x.outputs ?? x.output_data) ?? null,
    outcome: x.outcome ?? null,
    time: x.time ?? x.timestamp ?? 0,
    // start_from_history takes calls of type EXECUTE (protocol.md); servers without call_type: any call
    startable: type === 'call' && (x.call_type === undefined || x.call_type === 'EXECUTE'),
    container: x.call_type === 'CONTAINER',
  };
}

/** How many items of a run the panel lists (the newest). */
const SHOWN = 500;

/** The panel lists calls and returns; start and concurrency records only link them. */
function isCallOrReturn(x: any): boolean {
  const k = String(x?.kind ?? x?.type ?? 'call');
  return k !== 'start' && k !== 'concurrency';
}

export function ExecutionHistory({ store, actions }: { store: Store; actions: Actions }) {
  const m = store.machine;
  const [server, setServer] = useState<ServerRun[]>([]);
  const [items, setItems] = useState<Record<string, RunItem[]>>({});
  const [open, setOpen] = useState<string | null>(null);
  const nRuns = m?.runs.length ?? 0;
  useEffect(() => {
    if (!m || store.status !== 'connected') return;
    store.send('list_runs', { machine_id: m.id }).then((r) => setServer(r?.runs ?? []), () => setServer([]));
  }, [m?.id, nRuns, store.status]);
  const last = m?.runs.at(-1);
  const lastDone = !!last?.finished;
  // the newest finished run is read from the server at once: its items carry the ids "from here" needs
  useEffect(() => {
    if (!m || store.status !== 'connected' || !last || !lastDone) return;
    const id = last.run_id;
    store.send('get_history', { machine_id: m.id, run_id: id }).then((r) => setItems((x) => ({ ...x, [id]: (r?.items ?? []).filter(isCallOrReturn).map(normaliseItem) })), () => {});
  }, [m?.id, last?.run_id, lastDone, store.status]);
  if (!m) return <div className="muted">no machine</div>;
  const live = new Map<string, Run>(m.runs.map((r) => [r.run_id, r]));
  const ids = [...new Set([...server.map((r) => r.run_id), ...m.runs.map((r) => r.run_id)])];
  const load = (id: string) => {
    setOpen(open === id ? null : id);
    const lr = live.get(id);
    if (items[id] || (lr && !lr.finished)) return;
    store.send('get_history', { machine_id: m.id, run_id: id }).then((r) => setItems((x) => ({ ...x, [id]: (r?.items ?? []).filter(isCallOrReturn).map(normaliseItem) })), () => {});
  };
  return (
    <div className="exechist">
      {ids.length === 0 && <div className="muted">no runs yet</div>}
      {ids
        .slice()
        .reverse()
        .map((id, k) => {
          const lr = live.get(id);
          const sr = server.find((r) => r.run_id === id);
          const outcome = lr?.outcome ?? sr?.outcome;
          // the server's record (with item ids) once loaded, else what the events showed live
          const list = items[id]?.length ? items[id] : lr?.items ?? [];
          const isOpen = open === id || (open === null && k === 0);
          const label = `run ${ids.length - k}`;
          const replaying = store.replay?.machine === m.id && store.replay.run === id;
          const finished = lr ? !!lr.finished : true;
          // the panel lists the newest SHOWN items; `shownFrom` is the index of the first in `list`
          const shownFrom = Math.max(0, list.length - SHOWN);
          return (
            <div key={id} className="run" data-testid="run">
              <div className="runhead" onClick={() => load(id)}>
                {isOpen ? '▾' : '▸'} {label} {outcome ? `→ ${outcome.name}` : lr && !lr.finished ? '(running)' : ''}
                {finished && list.length > 0 && !replaying && (
                  <button
                    className="small"
                    data-testid="replay-start"
                    title="replay this run on the canvas, item by item"
                    onClick={(e) => {
                      e.stopPropagation();
                      setOpen(id);
                      store.startReplay(m.id, id, label, list);
                    }}
                  >
                    ⏵ replay
                  </button>
                )}
              </div>
              {isOpen && (
                <ol className="list small">
                  {shownFrom > 0 && <li className="muted">… {shownFrom} earlier items</li>}
                  {list.slice(shownFrom).map((it, i) => (
                    <li
                      key={i}
                      className={`hitem ${it.type} ${replaying && store.replay!.index === shownFrom + i ? 'current' : ''}`}
                      data-testid="history-item"
                      onClick={() => {
                        // while this run is replayed, an item is a point to replay it at
                        if (replaying) store.replayTo(shownFrom + i);
                        else store.select([{ type: 'state', path: it.path }]);
                        actions.canvas?.centre(it.path);
                      }}
                    >
                      <b>{it.type === 'call' ? '→' : '←'}</b> {it.name}
                      {it.container ? <span className="muted"> (children)</span> : null}
                      {it.outcome ? <span className="muted"> [{it.outcome.name}]</span> : null}
                      {it.id && it.startable && (
                        <button
                          data-testid="history-start-from"
                          className="small"
                          title="start a new run from this point of the history"
                          onClick={(e) => {
                            e.stopPropagation();
                            actions.startFromHistory(id, it.id!);
                          }}
                        >
                          ▶ from here
                        </button>
                      )}
                      {it.data && Object.keys(it.data).length > 0 && (
                        <span className="hdata">
                          {' '}
                          {Object.entries(it.data)
                            .map(([k2, v]) => `${k2}=${showValue(v)}`)
                            .join(', ')}
                        </span>
                      )}
                    </li>
                  ))}
                </ol>
              )}
            </div>
          );
        })}
    </div>
  );
}
