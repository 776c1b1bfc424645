// Execution history: the runs, each as RAFCON's tree of calls with their data and outcomes; clicking a call selects its
// state (or, while the run is replayed, shows the run at that point).
import { memo, useCallback, useEffect, useRef, useState } from 'react';
import { CallTree, visibleRows, type CallNode } from '../model/calltree';
import type { Actions } from '../actions';
import { showValue } from '../format';
import type { Run, RunItem, Store } from '../model/store';
import type { HistoryItem } from '../net/protocol';

interface ServerRun {
  run_id: string | null;
  started?: string | number | null;
  finished?: string | number | null;
  outcome?: { id: number; name: string } | null;
}

/** A run's start in ms since the epoch, from seconds, ms or a date string (unknown: 0). */
function startMs(t: string | number | null | undefined): number {
  if (typeof t === 'number') return t < 1e11 ? t * 1000 : t;
  if (typeof t === 'string') return Date.parse(t) || 0;
  return 0;
}

/** Items of get_history in whatever shape the server sends them, reduced to call/return records. */
/** A call or return item of `get_history` as the panel's run item. */
function normaliseItem(x: CallOrReturn, i: number): RunItem {
  return {
    seq: i,
    id: String(x.id),
    type: x.kind,
    path: x.path,
    name: x.name,
    data: x.kind === 'call' ? x.inputs : x.outputs,
    outcome: x.kind === 'return' ? x.outcome : null,
    time: x.time,
    // start_from_history takes calls of type EXECUTE (protocol.md)
    startable: x.kind === 'call' && x.call_type === 'EXECUTE',
    container: x.call_type === 'CONTAINER',
  };
}

/** How many rows of a run's call tree the panel shows at most (the newest calls first get cut). */
const SHOWN = 100;

type CallOrReturn = Extract<HistoryItem, { kind: 'call' | 'return' }>;

/** The panel lists calls and returns; start and concurrency records only link them. */
function isCallOrReturn(x: HistoryItem): x is CallOrReturn {
  return x.kind === 'call' || x.kind === 'return';
}

const data = (d: Record<string, unknown> | null | undefined) =>
  d && Object.keys(d).length ? Object.entries(d).map(([k, v]) => `${k}=${showValue(v as any)}`).join(', ') : '';

interface RowProps {
  node: CallNode;
  version: number;
  folded: boolean;
  current: boolean;
  pick(node: CallNode, at: 'call' | 'return'): void;
  toggle(index: number): void;
  from(node: CallNode): void;
}

/** One call with its return (a row of the tree; re-rendered only when it changes). */
const CallRow = memo(function CallRow({ node, folded, current, pick, toggle, from }: RowProps) {
  const c = node.call;
  const r = node.ret;
  return (
    <li className={`hitem callnode ${current ? 'current' : ''}`} data-testid="history-item" data-path={c.path} style={{ paddingLeft: 2 + node.depth * 12 }} onClick={() => pick(node, 'call')}>
      <span
        className="twisty"
        data-testid="call-fold"
        onClick={(e) => {
          e.stopPropagation();
          toggle(node.index);
        }}
      >
        {node.children.length ? (folded ? '▸' : '▾') : ' '}
      </span>
      <b>{c.name}</b>
      {c.container ? <span className="muted"> (children)</span> : null}
      {r ? (
        <span className="muted" data-testid="call-outcome" onClick={(e) => (e.stopPropagation(), pick(node, 'return'))}>
          {' '}
          → {r.outcome?.name ?? 'returned'}
        </span>
      ) : (
        <span className="muted"> (running)</span>
      )}
      {c.id && c.startable && (
        <button
          data-testid="history-start-from"
          className="small"
          title="start a new run from this point of the history"
          onClick={(e) => {
            e.stopPropagation();
            from(node);
          }}
        >
          ▶ from here
        </button>
      )}
      {data(c.data) && <span className="hdata"> in: {data(c.data)}</span>}
      {r && data(r.data) && <span className="hdata"> out: {data(r.data)}</span>}
    </li>
  );
});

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
    store.send('get_history', { machine_id: m.id, run_id: id }).then((r) => setItems((x) => ({ ...x, [id]: r.items.filter(isCallOrReturn).map(normaliseItem) })), () => {});
  }, [m?.id, last?.run_id, lastDone, store.status]);
  if (!m) return <div className="muted">no machine</div>;
  const live = new Map<string, Run>(m.runs.map((r) => [r.run_id, r]));
  // the runs the server keeps and those seen live, oldest first (by their start)
  const started = new Map<string, number>();
  for (const r of server) if (r.run_id) started.set(r.run_id, startMs(r.started));
  for (const r of m.runs) started.set(r.run_id, startMs(r.started));
  const ids = [...started.keys()].sort((a, b) => started.get(a)! - started.get(b)!);
  const load = (id: string) => {
    setOpen(open === id ? null : id);
    const lr = live.get(id);
    if (items[id] || (lr && !lr.finished)) return;
    store.send('get_history', { machine_id: m.id, run_id: id }).then((r) => setItems((x) => ({ ...x, [id]: r.items.filter(isCallOrReturn).map(normaliseItem) })), () => {});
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
              {isOpen && <RunTree items={list} replaying={replaying} store={store} actions={actions} runId={id} />}
            </div>
          );
        })}
    </div>
  );
}

/** A run's calls as a tree (RAFCON's execution history view); the newest SHOWN rows of it, folded calls remembered. */
function RunTree({ items, replaying, store, actions, runId }: { items: RunItem[]; replaying: boolean; store: Store; actions: Actions; runId: string }) {
  const [folded, setFolded] = useState<Set<number>>(new Set());
  const tree = useRef(new CallTree());
  tree.current.update(items);
  const ref = useRef({ store, actions, runId, replaying });
  ref.current = { store, actions, runId, replaying };
  const toggle = useCallback(
    (i: number) =>
      setFolded((f) => {
        const n = new Set(f);
        if (n.has(i)) n.delete(i);
        else n.add(i);
        return n;
      }),
    [],
  );
  const pick = useCallback((node: CallNode, at: 'call' | 'return') => {
    const { store, actions, replaying } = ref.current;
    const index = at === 'return' && node.retIndex !== null ? node.retIndex : node.index;
    // while this run is replayed, a call is a point to replay it at
    if (replaying) store.replayTo(index);
    else store.select([{ type: 'state', path: node.call.path }]);
    actions.canvas?.centre(node.call.path);
  }, []);
  const from = useCallback((node: CallNode) => ref.current.actions.startFromHistory(ref.current.runId, node.call.id!), []);
  const rows = visibleRows(tree.current.roots, folded);
  const first = Math.max(0, rows.length - SHOWN);
  const cur = replaying ? store.replay!.index : null;
  return (
    <ol className="calltree small" data-testid="call-tree">
      {first > 0 && <li className="muted">… {first} earlier calls</li>}
      {rows.slice(first).map((n) => (
        <CallRow key={n.index} node={n} version={n.version} folded={folded.has(n.index)} current={cur !== null && (cur === n.index || cur === n.retIndex)} pick={pick} toggle={toggle} from={from} />
      ))}
    </ol>
  );
}
