// A question of a running state (the generic dialog libraries: `dialog` events): shown as a modal, the
// operator's answer goes back with `answer_dialog`; closing it without a button answers with no option.
import { useState } from 'react';
import type { Store } from '../model/store';
import type { OperatorDialog as Question } from '../model/types';

export function OperatorDialog({ store, q }: { store: Store; q: Question }) {
  const [text, setText] = useState(q.entry ?? '');
  const [checked, setChecked] = useState<boolean[]>(q.checkboxes.map(() => false));
  const [error, setError] = useState<string | null>(null);
  const operator = store.role === 'operator' || store.role === 'editor';
  const answer = (option: number | null) => {
    store
      .send('answer_dialog', { dialog_id: q.id, option, text: q.entry === null ? null : text, checked })
      .catch((e: Error) => setError(e.message));
  };
  return (
    <div className="modal" data-testid="operator-dialog" onKeyDown={(e) => e.key === 'Escape' && operator && answer(null)}>
      <div className="dialog" role="dialog" aria-label={q.title || q.text}>
        <div className="subhead">{q.title || 'A question of the running machine'}</div>
        <div className="muted">
          asked by {q.state_name} [{q.state_path}]
        </div>
        {q.text && q.text !== q.title && <p className="od-text">{q.text}</p>}
        {q.entry !== null && (
          <input className="od-entry" data-testid="od-entry" value={text} autoFocus onChange={(e) => setText(e.target.value)} />
        )}
        {q.checkboxes.map((c, i) => (
          <label key={i} className="od-check">
            <input
              type="checkbox"
              checked={checked[i]}
              onChange={(e) => setChecked(checked.map((v, j) => (j === i ? e.target.checked : v)))}
            />
            {c}
          </label>
        ))}
        {error && (
          <div className="toast error" data-testid="od-error">
            {error}
          </div>
        )}
        <div className="fd-buttons">
          {q.options.map((o, i) => (
            <button key={i} data-testid="od-option" disabled={!operator} onClick={() => answer(i)}>
              {o}
            </button>
          ))}
          <button className="muted" data-testid="od-close" disabled={!operator} onClick={() => answer(null)}>
            close without an answer
          </button>
        </div>
        {!operator && <div className="muted">only an operator can answer</div>}
      </div>
    </div>
  );
}
