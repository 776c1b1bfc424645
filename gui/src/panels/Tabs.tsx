// One tab per open state machine; an asterisk marks unsaved changes.
import type { Actions } from '../actions';
import type { Store } from '../model/store';

export function Tabs({ store }: { store: Store; actions: Actions }) {
  return (
    <div className="tabs" role="tablist">
      {store.order.map((id) => {
        const m = store.machines.get(id)!;
        const name = m.model.root.name;
        return (
          <div key={id} role="tab" aria-selected={store.current === id} className={`tab ${store.current === id ? 'on' : ''}`} data-testid={`tab-${id}`} onClick={() => {
            store.current = id;
            store.selection = [];
            store.changed();
          }}>
            <span className="tabname">{name}</span>
            {m.dirty && <span className="dirty" data-testid="dirty" title="unsaved changes">*</span>}
            <button
              className="close"
              title="close"
              onClick={(e) => {
                e.stopPropagation();
                const force = m.dirty ? confirm(`${name} has unsaved changes. Close anyway?`) : false;
                if (m.dirty && !force) return;
                store.cmd('close_machine', { machine_id: id, force });
              }}
            >
              ×
            </button>
          </div>
        );
      })}
    </div>
  );
}
