// Modification history: the machine's undo and redo lists from the server, every applied edit, undo/redo buttons.
import type { Actions } from '../actions';
import type { Store } from '../model/store';

export function ModificationHistory({ store, actions }: { store: Store; actions: Actions }) {
  const m = store.machine;
  if (!m) return <div className="muted">no machine</div>;
  return (
    <div className="history">
      <div className="row">
        <button onClick={() => actions.undo()} disabled={!m.undo.length} data-testid="hist-undo">
          undo
        </button>
        <button onClick={() => actions.redo()} disabled={!m.redo.length} data-testid="hist-redo">
          redo
        </button>
      </div>
      <div className="subhead">done</div>
      <ol className="list" data-testid="undo-list">
        {m.undo.map((d, i) => (
          <li key={i}>{d}</li>
        ))}
      </ol>
      {m.redo.length > 0 && (
        <>
          <div className="subhead">undone (can be redone)</div>
          <ol className="list redo" data-testid="redo-list">
            {m.redo.map((d, i) => (
              <li key={i}>{d}</li>
            ))}
          </ol>
        </>
      )}
      <div className="subhead">edits seen in this session</div>
      <ol className="list small">
        {m.mods.slice(-200).map((x) => (
          <li key={x.seq}>
            {x.description}
            {x.by ? <span className="muted"> — {x.by}</span> : null}
          </li>
        ))}
      </ol>
    </div>
  );
}
