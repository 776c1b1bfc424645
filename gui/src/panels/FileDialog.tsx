// Open / save-as dialog: browses the server's folders with `list_folder` (only those the server may use).
import { useEffect, useState } from 'react';
import type { Store } from '../model/store';
import type { DialogRequest } from '../model/types';

export interface FolderEntry {
  name: string;
  path: string;
  is_machine: boolean;
}

export type { DialogRequest };

/** The parent of a server path (either separator), or null at the top. */
export function parentFolder(path: string): string | null {
  const t = path.replace(/[\\/]+$/, '');
  const i = Math.max(t.lastIndexOf('/'), t.lastIndexOf('\\'));
  if (i <= 0) return i === 0 && t.length > 1 ? t.slice(0, 1) : null;
  return t.slice(0, i);
}

/** Joins a folder and a name with the folder's separator. */
export function joinFolder(dir: string, name: string): string {
  const sep = dir.includes('\\') && !dir.includes('/') ? '\\' : '/';
  return dir.endsWith(sep) ? dir + name : dir + sep + name;
}

export function FileDialog({ store, req, close }: { store: Store; req: DialogRequest; close(): void }) {
  const [roots, setRoots] = useState<FolderEntry[]>([]);
  const [dir, setDir] = useState<string | null>(null);
  const [dirIsMachine, setDirIsMachine] = useState(false);
  const [folders, setFolders] = useState<FolderEntry[]>([]);
  const [error, setError] = useState<string | null>(null);
  const [name, setName] = useState(req.name ?? '');
  const [chosen, setChosen] = useState<string | null>(null);

  const browse = (path: string | null, fallback = false) => {
    setError(null);
    setChosen(null);
    if (path === null) {
      setDir(null);
      setFolders([]);
      return;
    }
    store.send('list_folder', { path }).then(
      (r) => {
        if (!('folders' in r)) return;
        setDir(r.path);
        setDirIsMachine(r.is_machine);
        setFolders(r.folders);
      },
      (e: any) => (fallback ? browse(null) : setError(e?.message ?? String(e))),
    );
  };

  useEffect(() => {
    store.send('list_folder', {}).then(
      (r) => {
        const rs: FolderEntry[] = ('roots' in r ? r.roots : []).map((x) => ({ name: x.path, path: x.path, is_machine: x.is_machine }));
        setRoots(rs);
        // start next to the current machine when the server lets us look there, else at the list of its folders
        const start = req.start ?? null;
        if (start) browse(start, true);
      },
      (e: any) => setError(e?.message ?? String(e)),
    );
  }, []);

  const target = req.mode === 'open' ? chosen ?? (dirIsMachine ? dir : null) : dir !== null && name.trim() ? joinFolder(dir, name.trim()) : null;
  const up = dir !== null ? (roots.some((r) => r.path === dir) ? null : parentFolder(dir)) : null;
  const accept = (p: string | null) => {
    if (!p) return;
    close();
    req.done(p);
  };
  const list: FolderEntry[] = dir === null ? roots : folders;
  return (
    <div className="modal" data-testid="file-dialog" onKeyDown={(e) => e.key === 'Escape' && close()}>
      <div className="dialog">
        <div className="subhead">{req.mode === 'open' ? 'Open a state machine' : 'Save the state machine as'}</div>
        <div className="fd-where" data-testid="fd-where">
          {dir === null ? 'folders of the server' : dir}
          {dirIsMachine && dir !== null && <span className="muted"> (a state machine)</span>}
        </div>
        <div className="fd-list" data-testid="fd-list">
          {dir !== null && (
            <div className="treerow fd-entry" data-testid="fd-up" onClick={() => browse(up)}>
              ↑ ..
            </div>
          )}
          {list.map((f) => (
            <div
              key={f.path}
              className={`treerow fd-entry ${chosen === f.path ? 'sel' : ''}`}
              data-testid="fd-entry"
              data-name={dir === null ? f.path : f.name}
              title={f.is_machine ? 'a state machine folder' : 'a folder'}
              onClick={() => (req.mode === 'open' && f.is_machine ? setChosen(f.path) : browse(f.path))}
              onDoubleClick={() => (req.mode === 'open' && f.is_machine ? accept(f.path) : browse(f.path))}
            >
              <span className={f.is_machine ? 'fd-machine' : 'fd-folder'}>{f.is_machine ? '◆' : '▸'}</span> {dir === null ? f.path : f.name}
              {f.is_machine && <span className="muted"> — state machine</span>}
            </div>
          ))}
          {list.length === 0 && <div className="muted">no sub-folders</div>}
        </div>
        {req.mode === 'save' && (
          <label className="fld">
            folder name
            <input value={name} data-testid="fd-name" onChange={(e) => setName(e.target.value)} onKeyDown={(e) => e.key === 'Enter' && accept(target)} />
          </label>
        )}
        {error && (
          <div className="toast error" data-testid="fd-error">
            {error}
          </div>
        )}
        <div className="fd-buttons">
          <span className="muted fd-target" data-testid="fd-target">
            {target ?? (req.mode === 'open' ? 'choose a state machine (◆)' : 'choose a folder and a name')}
          </span>
          <button onClick={close} data-testid="fd-cancel">
            Cancel
          </button>
          <button disabled={!target} onClick={() => accept(target)} data-testid="fd-ok">
            {req.mode === 'open' ? 'Open' : 'Save'}
          </button>
        </div>
      </div>
    </div>
  );
}
