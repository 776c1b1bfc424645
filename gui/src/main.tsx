// Entry point: connects to the server named by the page URL (?token=) and mounts the GUI.
import { createRoot } from 'react-dom/client';
import { App } from './App';
import { Actions } from './actions';
import { Store } from './model/store';
import { BatchedSocket } from './net/batched';
import { Client, wsUrlFromPage } from './net/client';
import './styles.css';

const store = new Store();
const actions = new Actions(store);
// each browser tab is a client of its own, also after a reload: with a token that names no user, the tab is the
// user (its edits are its own to undo; docs/protocol.md section 1)
const NAME_KEY = 'rafcon-rs.client';
const name = sessionStorage.getItem(NAME_KEY) ?? `browser ${Math.random().toString(36).slice(2, 6)}`;
sessionStorage.setItem(NAME_KEY, name);
store.clientName = name;
const client = new Client(
  wsUrlFromPage(window.location),
  {
    onStatus: (s, info) => store.setStatus(s, info.attempt, info.role, info.user),
    onMessage: (msg) => store.handleMessage(msg),
  },
  name,
  typeof Worker !== 'undefined' ? (u) => new BatchedSocket(u) : undefined,
);
store.send = (cmd, fields) => client.command(cmd, fields ?? {});
// for the end-to-end tests and benchmarks
(window as any).__rafcon = { store, actions, client };
// the windows of one browser tab (a detached panel and the main window) follow each other's selection
if (typeof BroadcastChannel !== 'undefined') {
  const ch = new BroadcastChannel(`rafcon-rs.selection.${name}`);
  let applying = false;
  store.onSelect = (machine, items) => !applying && ch.postMessage({ machine, items });
  ch.onmessage = (ev) => {
    applying = true;
    try {
      store.selectFromElsewhere(ev.data.machine, ev.data.items);
      const states = store.selectedStatePaths();
      if (states.length === 1) actions.canvas?.centre(states[0]);
    } finally {
      applying = false;
    }
  };
}
client.start();
const panel = new URLSearchParams(window.location.search).get('panel');
createRoot(document.getElementById('root')!).render(<App store={store} actions={actions} detached={panel === 'left' || panel === 'right' || panel === 'bottom' ? panel : null} />);
