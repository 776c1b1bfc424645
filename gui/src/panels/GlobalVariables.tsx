// Global variable manager: list, add, edit and delete global variables; updates live while a machine runs.
import { useState } from 'react';
import { parseValue, showValue } from '../format';
import type { Store } from '../model/store';

export function GlobalVariables({ store }: { store: Store }) {
  const [name, setName] = useState('');
  const [value, setValue] = useState('');
  const [editing, setEditing] = useState<{ name: string; text: string } | null>(null);
  const names = Object.keys(store.globals).sort();
  return (
    <div className="gvm">
      <table>
        <thead>
          <tr>
            <th>name</th>
            <th>value</th>
            <th />
          </tr>
        </thead>
        <tbody>
          {names.map((n) => (
            <tr key={n} data-testid="gv-row" data-name={n}>
              <td>{n}</td>
              <td>
                {editing?.name === n ? (
                  <input
                    autoFocus
                    value={editing.text}
                    onChange={(e) => setEditing({ name: n, text: e.target.value })}
                    onKeyDown={(e) => {
                      if (e.key === 'Enter') {
                        store.cmd('set_global_variable', { name: n, value: parseValue(editing.text) });
                        setEditing(null);
                      } else if (e.key === 'Escape') setEditing(null);
                    }}
                    onBlur={() => setEditing(null)}
                  />
                ) : (
                  <span className="gvval" title="click to edit" onClick={() => setEditing({ name: n, text: JSON.stringify(store.globals[n]) })}>
                    {showValue(store.globals[n])}
                  </span>
                )}
              </td>
              <td>
                <button title="delete" onClick={() => store.cmd('delete_global_variable', { name: n })}>
                  ×
                </button>
              </td>
            </tr>
          ))}
        </tbody>
      </table>
      <form
        className="row"
        onSubmit={(e) => {
          e.preventDefault();
          if (!name) return;
          store.cmd('set_global_variable', { name, value: parseValue(value) });
          setName('');
          setValue('');
        }}
      >
        <input placeholder="name" value={name} onChange={(e) => setName(e.target.value)} data-testid="gv-name" />
        <input placeholder="value (JSON)" value={value} onChange={(e) => setValue(e.target.value)} data-testid="gv-value" />
        <button type="submit" data-testid="gv-add">
          add
        </button>
      </form>
    </div>
  );
}
