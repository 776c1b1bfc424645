// Keyboard shortcuts of RAFCON's default configuration (rafcon-gui-layout.md 5.3) that apply to this editor.
import type { Actions } from './actions';
import type { Store } from './model/store';

function typing(e: KeyboardEvent): boolean {
  const t = e.target as HTMLElement | null;
  if (!t) return false;
  return t.tagName === 'INPUT' || t.tagName === 'TEXTAREA' || t.tagName === 'SELECT' || !!t.closest('.cm-editor');
}

export function installShortcuts(store: Store, a: Actions): () => void {
  const on = (e: KeyboardEvent) => {
    const ctrl = e.ctrlKey || e.metaKey;
    const k = e.key.toLowerCase();
    // save works everywhere, even inside the code editor
    if (ctrl && k === 's') {
      e.preventDefault();
      if (e.shiftKey) a.saveAs();
      else a.save();
      return;
    }
    if (typing(e)) return;
    const ptr = a.canvas?.pointer() ?? null;
    const run = (f: () => void) => {
      e.preventDefault();
      f();
    };
    if (ctrl && !e.shiftKey && k === 'z') return run(() => a.undo());
    if (ctrl && (k === 'y' || (e.shiftKey && k === 'z'))) return run(() => a.redo());
    if (ctrl && k === 'c') return run(() => a.copy());
    if (ctrl && k === 'x') return run(() => a.cut());
    if (ctrl && k === 'v') return run(() => a.paste(ptr));
    if (ctrl && !e.shiftKey && k === 'g') return run(() => a.group());
    if (ctrl && ((e.shiftKey && k === 'g') || k === 'u')) return run(() => a.ungroup());
    if (ctrl && e.altKey && k === 'e') return run(() => a.addState('execution', ptr));
    if (ctrl && e.altKey && k === 'h') return run(() => a.addState('hierarchy', ptr));
    if (ctrl && e.altKey && k === 'c') return run(() => a.addState('preemptive_concurrency', ptr));
    if (ctrl && e.altKey && k === 'b') return run(() => a.addState('barrier_concurrency', ptr));
    if (ctrl && e.altKey && k === 'o') return run(() => a.addOutcome());
    if (ctrl && e.altKey && k === 'n') return run(() => a.addPort('input'));
    if (ctrl && e.altKey && k === 'u') return run(() => a.addPort('output'));
    if (ctrl && e.altKey && k === 'v') return run(() => a.addPort('scoped'));
    if (ctrl && k === 'a') return run(() => a.addState('execution', ptr));
    if (ctrl && !e.shiftKey && k === 'd') return run(() => store.setView({ showDataFlows: !store.view.showDataFlows }));
    if (ctrl && !e.shiftKey && k === 't') return run(() => store.setView({ showTransitions: !store.view.showTransitions }));
    if (e.key === 'Delete') return run(() => a.deleteSelection());
    if (e.key === 'F2') return run(() => a.renameSelected());
    if (e.key === 'F5') return run(() => a.exec('start'));
    if (e.key === 'F6') return run(() => a.exec('step_into'));
    if (e.key === 'F7') return run(() => a.exec('pause'));
    if (e.key === 'F8') return run(() => a.exec('stop'));
    if (e.key === 'F4') return run(() => a.exec('step_over'));
    if (e.key === 'F9') return run(() => a.exec('step_back'));
    if (ctrl && e.shiftKey && k === 'r') return run(() => a.exec('run_to', true));
    if (ctrl && !e.shiftKey && k === 'r') return run(() => a.exec('start', true));
    if (ctrl && e.shiftKey && k === 'k') return run(() => a.exec('run_only', true));
    if (e.key === 'Escape') return run(() => store.select([]));
  };
  window.addEventListener('keydown', on);
  return () => window.removeEventListener('keydown', on);
}
