// Problems: what the server's checks find in the machine (RAFCON's rules, unreachable states, outcomes nothing
// leads on from, missing libraries and scripts), current while it is edited; clicking one selects its state.
import type { Actions } from '../actions';
import { stateAt } from '../model/layout';
import type { Store } from '../model/store';

export function Problems({ store, actions }: { store: Store; actions: Actions }) {
  const m = store.machine;
  if (!m) return <div className="muted">no machine</div>;
  if (!m.problems.length) return <div className="muted" data-testid="no-problems">no problems found</div>;
  return (
    <ol className="list problems" data-testid="problem-list">
      {m.problems.map((p, i) => {
        const there = !!p.state_path && !!stateAt(m.model.root, p.state_path);
        return (
          <li
            key={i}
            className={`problem ${p.severity} ${there ? 'clickable' : ''}`}
            data-testid="problem"
            data-code={p.code}
            data-path={p.state_path ?? ''}
            title={p.file ?? undefined}
            onClick={() => {
              if (!there || !p.state_path) return;
              store.select([{ type: 'state', path: p.state_path }]);
              actions.canvas?.centre(p.state_path);
            }}
          >
            <span className={`sev ${p.severity}`}>{p.severity === 'error' ? '✖' : '⚠'}</span>
            <span className="pmsg">{p.message}</span>
            {p.state_names && <div className="muted small">{p.state_names}</div>}
          </li>
        );
      })}
    </ol>
  );
}
