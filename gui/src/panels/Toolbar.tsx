// Top bar: machine files, undo/redo, new states (click or drag), view modes, execution control, mode and link indicator.
import type { Actions } from '../actions';
import { shownMode, type Store } from '../model/store';

const NEW_STATES: [string, string, string][] = [
  ['execution', '+ES', 'execution state'],
  ['hierarchy', '+HS', 'hierarchy state'],
  ['preemptive_concurrency', '+PS', 'preemptive concurrency state'],
  ['barrier_concurrency', '+BS', 'barrier concurrency state'],
];

export function Toolbar({ store, actions: a }: { store: Store; actions: Actions }) {
  const m = store.machine;
  const mode = m ? shownMode(m) : '—';
  const v = store.view;
  const viewMode = v.showTransitions && v.showDataFlows ? 'both' : v.showTransitions ? 'logic' : v.showDataFlows ? 'data' : 'none';
  const running = mode === 'STARTED' || mode.startsWith('FORWARD') || mode.startsWith('RUN_') || mode === 'BACKWARD';
  const linkText =
    store.status === 'connected' ? 'connected' : store.status === 'reconnecting' ? `link lost – reconnecting${store.attempt > 1 ? ` (${store.attempt})` : ''}` : store.status;
  const b = (label: string, title: string, f: () => void, testid?: string, enabled = true) => (
    <button title={title} onClick={f} data-testid={testid} disabled={!enabled}>
      {label}
    </button>
  );
  const hasSel = store.selectedStatePaths().length > 0;
  const ed = store.canEdit;
  const op = store.canOperate;
  return (
    <div className="toolbar">
      <span className="group">
        {b('New', 'new state machine', () => {
          const name = prompt('Name of the new state machine:', 'new state machine');
          if (name) store.cmd('new_machine', { name, state_type: 'hierarchy' });
        }, 'new-machine')}
        {b('Open', 'open a state machine folder on the server', () => a.open(), 'open-machine', ed)}
        {b('Save', 'save (Ctrl-S)', () => a.save(), 'save', !!m && ed)}
        {b('Save as', 'save as (Ctrl-Shift-S)', () => a.saveAs(), 'save-as', !!m && ed)}
      </span>
      <span className="group">
        {b('↶', 'undo (Ctrl-Z)', () => a.undo(), 'undo', !!m?.undo.length && ed)}
        {b('↷', 'redo (Ctrl-Y)', () => a.redo(), 'redo', !!m?.redo.length && ed)}
      </span>
      <span className="group">
        {NEW_STATES.map(([t, label, title]) => (
          <button
            key={t}
            title={`add ${title} (click: into the selected container; or drag onto the canvas)`}
            draggable
            data-testid={`add-${t}`}
            onDragStart={(e) => e.dataTransfer.setData('application/x-rafcon', JSON.stringify({ kind: 'state', state_type: t }))}
            onClick={() => a.addState(t as any)}
            disabled={!m || !ed}
          >
            {label}
          </button>
        ))}
      </span>
      <span className="group">
        <select
          value={viewMode}
          title="view mode"
          data-testid="view-mode"
          onChange={(e) => {
            const x = e.target.value;
            store.setView({ showTransitions: x !== 'data', showDataFlows: x !== 'logic' });
          }}
        >
          <option value="both">logic + data</option>
          <option value="logic">logic only</option>
          <option value="data">data only</option>
          {viewMode === 'none' && <option value="none">nothing</option>}
        </select>
        <button title="lay out the whole machine anew (ELK), as one undoable change" data-testid="auto-layout" disabled={!m || !ed} onClick={() => m && store.autoLayoutNow(m.id)}>
          auto layout
        </button>
        <label title="show only the data flows of the selected state">
          <input type="checkbox" checked={v.onlySelectedDataFlows} data-testid="only-selected-df" onChange={(e) => store.setView({ onlySelectedDataFlows: e.target.checked, showDataFlows: e.target.checked ? false : true })} />
          selected’s flows
        </label>
      </span>
      <span className="group exec">
        {b('▶', 'start (F5)', () => (mode === 'PAUSED' || mode === 'STEP_MODE' ? a.exec('resume') : a.exec('start')), 'exec-start', !!m && op)}
        {b('❚❚', 'pause (F7)', () => a.exec('pause'), 'exec-pause', !!m && running && op)}
        {b('■', 'stop (F8)', () => a.exec('stop'), 'exec-stop', !!m && op)}
        {b('↓', 'step into (F6)', () => a.exec('step_into'), 'exec-step-into', !!m && op)}
        {b('→', 'step over (F4)', () => a.exec('step_over'), 'exec-step-over', !!m && op)}
        {b('↑', 'step out', () => a.exec('step_out'), 'exec-step-out', !!m && op)}
        {b('←', 'step back (F9)', () => a.stepBack(), 'exec-step-back', !!m && op)}
        {b('⇥', 'run to the selected state (Ctrl-Shift-R)', () => a.exec('run_to', true), 'exec-run-to', hasSel && op)}
        {b('◉', 'run only the selected state (Ctrl-Shift-K)', () => a.exec('run_only', true), 'exec-run-only', hasSel && op)}
        {b('⤷', 'start from the selected state (Ctrl-R)', () => a.exec('start', true), 'exec-start-from', hasSel && op)}
        {b('●', 'toggle a breakpoint on the selected state', () => a.toggleBreakpoint(), 'toggle-breakpoint', hasSel && op)}
      </span>
      <span className={`mode mode-${mode}`} data-testid="engine-mode" title="engine mode">
        {mode}
      </span>
      {m?.held && (
        <span
          className="held-info"
          data-testid="held-info"
          data-breakpoint={m.heldAtBreakpoint ? 'yes' : 'no'}
          title={`the execution holds before ${store.stateName(m, m.held)}${m.heldAtBreakpoint ? ' (at its breakpoint)' : ''}`}
        >
          before {store.stateName(m, m.held)}
          {m.heldAtBreakpoint && <span className="bp"> ●</span>}
        </span>
      )}
      {store.role && store.role !== 'editor' && (
        <span className="role" data-testid="role" title="this token's role: viewers only watch, operators also control the execution">
          {store.role}
        </span>
      )}
      <span className={`link link-${store.status}`} data-testid="link" title={`server link${store.role ? `, role ${store.role}` : ''}`}>
        ● {linkText}
      </span>
    </div>
  );
}
