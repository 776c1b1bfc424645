// Logging view: all log output of the server, filterable by level and by state.
import { useEffect, useRef, useState } from 'react';
import type { Store } from '../model/store';

const LEVELS = ['VERBOSE', 'DEBUG', 'INFO', 'WARNING', 'ERROR'];

export function LogView({ store }: { store: Store }) {
  const [min, setMin] = useState('VERBOSE');
  const [onlySel, setOnlySel] = useState(false);
  const [text, setText] = useState('');
  const ref = useRef<HTMLDivElement>(null);
  const minIdx = LEVELS.indexOf(min);
  const sel = store.selectedStatePaths()[0];
  const lines = store.logs.filter((l) => {
    if (LEVELS.indexOf(l.level) < minIdx) return false;
    if (onlySel && sel && !(l.path && (l.path === sel || l.path.startsWith(sel + '/')))) return false;
    if (text && !(`${l.message} ${l.logger} ${l.path ?? ''}`.toLowerCase().includes(text.toLowerCase()))) return false;
    return true;
  });
  useEffect(() => {
    const el = ref.current;
    if (el) el.scrollTop = el.scrollHeight;
  }, [lines.length]);
  const m = store.machine;
  const name = (p: string | null) => {
    if (!p || !m) return '';
    return store.stateName(m, p);
  };
  return (
    <div className="logview">
      <div className="row">
        <b>Log</b>
        <select value={min} onChange={(e) => setMin(e.target.value)} data-testid="log-level">
          {LEVELS.map((l) => (
            <option key={l} value={l}>
              {l} and above
            </option>
          ))}
        </select>
        <label>
          <input type="checkbox" checked={onlySel} onChange={(e) => setOnlySel(e.target.checked)} data-testid="log-only-selected" /> only the selected state
        </label>
        <input placeholder="filter text" value={text} onChange={(e) => setText(e.target.value)} />
        <span className="muted">{lines.length} lines</span>
      </div>
      <div className="loglines" ref={ref} data-testid="log-lines">
        {lines.slice(-1000).map((l) => (
          <div key={l.seq} className={`logline lv-${l.level}`}>
            <span className="lvl">{l.level}</span> <span className="lname">{name(l.path) || l.logger}</span> {l.message}
          </div>
        ))}
      </div>
    </div>
  );
}
