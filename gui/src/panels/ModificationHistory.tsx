// Modification history: every edit in effect with the user who made it (states named by their names, as the
// server describes them), and this user's own undo and redo lists with the undo/redo buttons (each user undoes
// their own edits, docs/protocol.md section 6).
import type { Actions } from '../actions';
import type { Store } from '../model/store';

/** How the history names a user: "you" for this client's own user. */
export function userLabel(by: string, me: string): string {
  if (by === 'script') return 'the running machine';
  return by === me ? `${by} (you)` : by;
}

export function ModificationHistory({ store, actions }: { store: Store; actions: Actions }) {
  const m = store.machine;
  if (!m) return <div className="muted">no machine</div>;
  const me = store.me;
  return (
    <div className="history">
      <div className="row">
        <button onClick={() => actions.undo()} disabled={!m.undo.length} data-testid="hist-undo" title={m.undo.length ? `undo your newest edit: ${m.undo.at(-1)}` : 'you have no edit to undo'}>
          undo
        </button>
        <button onClick={() => actions.redo()} disabled={!m.redo.length} data-testid="hist-redo" title={m.redo.length ? `redo: ${m.redo.at(-1)}` : 'nothing to redo'}>
          redo
        </button>
        <span className="muted" data-testid="hist-user"> as {me}</span>
      </div>
      <div className="subhead">your edits (undo takes back the last)</div>
      <ol className="list" data-testid="undo-list">
        {m.undo.map((d, i) => (
          <li key={i}>{d}</li>
        ))}
      </ol>
      {m.redo.length > 0 && (
        <>
          <div className="subhead">undone by you (can be redone)</div>
          <ol className="list redo" data-testid="redo-list">
            {m.redo.map((d, i) => (
              <li key={i}>{d}</li>
            ))}
          </ol>
        </>
      )}
      <div className="subhead">modification history (all users)</div>
      <ol className="list small" data-testid="mods-list">
        {m.mods.slice(-200).map((x) => (
          <li key={x.id} data-by={x.by}>
            {x.description}
            <span className="muted" data-testid="edit-by"> — {userLabel(x.by, me)}</span>
          </li>
        ))}
      </ol>
    </div>
  );
}
