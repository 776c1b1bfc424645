// Modification history: the machine's undo and redo lists from the server, every applied edit with who made it,
// states named by their names inside the machine; undo/redo buttons (each user undoes their own edits).
import type { Actions } from '../actions';
import { otherUsersEdit, type MachineState, type Store } from '../model/store';
import { namePath } from './LogView';

/** An edit's description with the state paths in it (ids from the root on) given as paths of names. */
export function describe(m: MachineState, text: string): string {
  const root = m.model.root.id;
  const esc = root.replace(/[.*+?^${}()|[\]\\]/g, '\\$&');
  return text.replace(new RegExp(`(?<![\\w/])${esc}(?:/[^\\s/"',;:()]+)*`, 'g'), (p) => `“${namePath(m.model.root, p)}”`);
}

export function ModificationHistory({ store, actions }: { store: Store; actions: Actions }) {
  const m = store.machine;
  if (!m) return <div className="muted">no machine</div>;
  const me = store.clientName;
  const who = (by: string | null) => (by === null ? null : by === me ? 'you' : by);
  const otherUndo = otherUsersEdit(m, 'undo', me);
  const otherRedo = otherUsersEdit(m, 'redo', me);
  return (
    <div className="history">
      <div className="row">
        <button onClick={() => actions.undo()} disabled={!m.undo.length || !!otherUndo} data-testid="hist-undo" title={otherUndo ? `the newest edit is ${otherUndo}’s` : 'undo your newest edit'}>
          undo
        </button>
        <button onClick={() => actions.redo()} disabled={!m.redo.length || !!otherRedo} data-testid="hist-redo" title={otherRedo ? `the newest undone edit is ${otherRedo}’s` : 'redo'}>
          redo
        </button>
      </div>
      <div className="subhead">done</div>
      <ol className="list" data-testid="undo-list">
        {m.undo.map((d, i) => (
          <li key={i}>
            {describe(m, d)}
            {who(m.undoBy[i]) && <span className="muted" data-testid="edit-by"> — {who(m.undoBy[i])}</span>}
          </li>
        ))}
      </ol>
      {m.redo.length > 0 && (
        <>
          <div className="subhead">undone (can be redone)</div>
          <ol className="list redo" data-testid="redo-list">
            {m.redo.map((d, i) => (
              <li key={i}>
                {describe(m, d)}
                {who(m.redoBy[i]) && <span className="muted"> — {who(m.redoBy[i])}</span>}
              </li>
            ))}
          </ol>
        </>
      )}
      <div className="subhead">edits seen in this session</div>
      <ol className="list small" data-testid="mods-list">
        {m.mods.slice(-200).map((x) => (
          <li key={x.seq}>
            {describe(m, x.description)}
            {who(x.by) ? <span className="muted"> — {who(x.by)}</span> : null}
          </li>
        ))}
      </ol>
    </div>
  );
}
