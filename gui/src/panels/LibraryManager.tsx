// Library manager: the libraries of the server's library paths as a tree; drag one into the machine or insert it.
import { useEffect, useState } from 'react';
import type { Actions } from '../actions';
import type { LibraryRef } from '../model/types';
import type { Store } from '../model/store';

interface Folder {
  name: string;
  folders: Map<string, Folder>;
  libs: LibraryRef[];
}

export function libraryTree(libs: LibraryRef[]): Folder {
  const root: Folder = { name: '', folders: new Map(), libs: [] };
  for (const l of libs) {
    let f = root;
    for (const part of l.library_path.split('/').filter(Boolean)) {
      if (!f.folders.has(part)) f.folders.set(part, { name: part, folders: new Map(), libs: [] });
      f = f.folders.get(part)!;
    }
    f.libs.push(l);
  }
  return root;
}

export function LibraryManager({ store, actions }: { store: Store; actions: Actions }) {
  const [roots, setRoots] = useState<{ name: string; folder: string }[]>([]);
  useEffect(() => {
    if (store.status !== 'connected') return;
    store.send('list_libraries', {}).then((r) => {
      if (r?.libraries) {
        store.libraries = r.libraries;
        store.changed();
      }
      setRoots(r?.roots ?? []);
    }, () => {});
  }, [store, store.status]);
  const insert = (l: LibraryRef) => {
    const m = store.machine;
    const c = actions.targetContainer();
    if (!m || !c) return store.toast('error', 'select a container state first');
    store.cmd('insert_library', { machine_id: m.id, parent: c.path, library_path: l.library_path, library_name: l.library_name });
  };
  const render = (f: Folder, depth: number, prefix: string): React.ReactNode => (
    <div key={prefix}>
      {[...f.folders.values()].map((c) => (
        <div key={prefix + '/' + c.name}>
          <div className="treerow folder" style={{ paddingLeft: 4 + depth * 12 }}>▾ {c.name}</div>
          {render(c, depth + 1, prefix + '/' + c.name)}
        </div>
      ))}
      {f.libs.map((l) => (
        <div
          key={`${l.library_path}/${l.library_name}`}
          className="treerow lib"
          style={{ paddingLeft: 4 + depth * 12 }}
          draggable
          data-testid="library-item"
          data-name={l.library_name}
          data-path={l.library_path}
          title="drag into a container state, or double-click to insert into the selected container"
          onDragStart={(e) => e.dataTransfer.setData('application/x-rafcon', JSON.stringify({ kind: 'library', ...l }))}
          onDoubleClick={() => insert(l)}
        >
          ◇ {l.library_name}
        </div>
      ))}
    </div>
  );
  return (
    <div className="libs">
      {roots.length > 0 && <div className="muted">library roots: {roots.map((r) => r.name).join(', ')}</div>}
      {store.libraries.length === 0 ? <div className="muted">no libraries</div> : render(libraryTree(store.libraries), 0, '')}
    </div>
  );
}
