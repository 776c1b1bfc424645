// State machine tree: the hierarchy; click selects and centres a state, active states are highlighted live.
import { useState } from 'react';
import type { Actions } from '../actions';
import { childPath } from '../model/layout';
import { problemMarks, type Store } from '../model/store';
import { isContainer, type State } from '../model/types';

const TYPE_ICON: Record<string, string> = {
  execution: 'E',
  decider: 'D',
  hierarchy: 'H',
  preemptive_concurrency: 'P',
  barrier_concurrency: 'B',
  library: 'L',
};

export function StateTree({ store, actions }: { store: Store; actions: Actions }) {
  const [open, setOpen] = useState<Set<string>>(new Set());
  const m = store.machine;
  if (!m) return <div className="muted">no machine</div>;
  const sel = new Set(store.selectedStatePaths());
  const shown = store.shown(m);
  const problems = problemMarks(m.problems);
  // ancestors of selected and active states are always expanded
  const forced = new Set<string>();
  for (const p of [...sel, ...shown.active]) {
    const ids = p.split('/');
    for (let i = 1; i < ids.length; i++) forced.add(ids.slice(0, i).join('/'));
  }
  const row = (s: State, path: string, depth: number): React.ReactNode => {
    const kids = isContainer(s) ? Object.values(s.kind.states) : [];
    const expanded = depth === 0 || open.has(path) || forced.has(path);
    const bp = m.breakpoints.find((b) => b.path === path);
    const status = shown.active.has(path) ? 'active' : shown.waiting.has(path) ? 'waiting' : '';
    return (
      <div key={path}>
        <div
          className={`treerow ${sel.has(path) ? 'sel' : ''} ${status} ${shown.held === path ? 'held' : ''}`}
          style={{ paddingLeft: 4 + depth * 12 }}
          data-path={path}
          data-testid="tree-row"
          onClick={() => {
            store.select([{ type: 'state', path }]);
            actions.canvas?.centre(path);
          }}
          onDoubleClick={() => actions.canvas?.focus(path)}
        >
          <span
            className="twisty"
            onClick={(e) => {
              e.stopPropagation();
              const n = new Set(open);
              if (n.has(path)) n.delete(path);
              else n.add(path);
              setOpen(n);
            }}
          >
            {kids.length ? (expanded ? '▾' : '▸') : ' '}
          </span>
          <span className={`ticon t-${s.kind.type}`}>{TYPE_ICON[s.kind.type]}</span>
          <span className="tname">{s.name}</span>
          {problems.has(path) && (
            <span className={`pmark ${problems.get(path)}`} data-testid="problem-mark" title={m.problems.filter((p) => p.state_path === path).map((p) => p.message).join('\n')}>
              {problems.get(path) === 'error' ? '✖' : '⚠'}
            </span>
          )}
          {shown.held === path && (
            <span className="heldmark" data-testid="held-mark" title={m.heldAtBreakpoint ? 'the execution holds before this state (breakpoint)' : 'the execution holds before this state'}>
              ❚❚
            </span>
          )}
          {bp && (
            <span
              className={`bp ${bp.enabled === false ? 'off' : 'on'}`}
              data-testid="bp"
              title={bp.enabled === false ? 'disabled breakpoint (click to enable)' : 'breakpoint (click to disable)'}
              onClick={(e) => {
                e.stopPropagation();
                actions.enableBreakpoint(path, bp.enabled === false);
              }}
            >
              {bp.enabled === false ? '○' : '●'}
            </span>
          )}
          <span className="tid">{s.id}</span>
        </div>
        {expanded && kids.map((c) => row(c, childPath(path, c.id), depth + 1))}
      </div>
    );
  };
  return <div className="tree">{row(m.model.root, m.model.root.id, 0)}</div>;
}
