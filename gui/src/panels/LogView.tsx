// Logging view: the log output of the selected machine (and the server's own), filterable by level, state and text;
// states are named by their path of names inside the machine, files by their path inside the machine's folder.
import { useEffect, useRef, useState } from 'react';
import type { Store } from '../model/store';
import { isContainer, type State } from '../model/types';

const LEVELS = ['VERBOSE', 'DEBUG', 'INFO', 'WARNING', 'ERROR'];
/** lines kept on the page (the newest; the filter still sees all) */
const SHOWN = 400;

/** A state's path inside its machine by names ("Task 2/Race 2128"); the root is the machine itself. */
export function namePath(root: State, path: string): string {
  const ids = path.split('/');
  if (ids[0] !== root.id) return path;
  const names: string[] = [];
  let s: State = root;
  for (let i = 1; i < ids.length; i++) {
    const c: State | undefined = isContainer(s) ? s.kind.states[ids[i]] : undefined;
    if (!c) {
      names.push(...ids.slice(i));
      break;
    }
    names.push(c.name);
    s = c;
  }
  return names.length ? names.join('/') : root.name;
}

export function LogView({ store }: { store: Store }) {
  const [min, setMin] = useState('VERBOSE');
  const [onlySel, setOnlySel] = useState(false);
  const [text, setText] = useState('');
  const ref = useRef<HTMLDivElement>(null);
  const minIdx = LEVELS.indexOf(min);
  const sel = store.selectedStatePaths()[0];
  const m = store.machine;
  const lines = store.logs.filter((l) => {
    if (l.machine_id !== null && l.machine_id !== m?.id) return false;
    if (LEVELS.indexOf(l.level) < minIdx) return false;
    if (onlySel && sel && !(l.path && (l.path === sel || l.path.startsWith(sel + '/')))) return false;
    if (text && !(`${l.message} ${l.logger} ${l.path ?? ''}`.toLowerCase().includes(text.toLowerCase()))) return false;
    return true;
  });
  useEffect(() => {
    const el = ref.current;
    if (el) el.scrollTop = el.scrollHeight;
  }, [lines.length]);
  const name = (p: string | null) => (p && m ? namePath(m.model.root, p) : '');
  const folder = m?.path ? m.path.replace(/[\\/]+$/, '') : null;
  const text_ = (t: string) => (folder ? t.split(folder + '/').join('').split(folder).join('.') : t);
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
        {lines.slice(-SHOWN).map((l) => (
          <div key={l.seq} className={`logline lv-${l.level}`} data-testid="log-line">
            <span className="lvl">{l.level}</span> <span className="lname">{name(l.path) || l.logger}</span> {text_(l.message)}
          </div>
        ))}
      </div>
    </div>
  );
}
