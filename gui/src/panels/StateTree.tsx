// State machine tree: the hierarchy; click selects and centres a state, active states are highlighted live.
import { memo, useMemo, useRef, useState } from 'react';
import type { Actions } from '../actions';
import { childPath } from '../model/layout';
import { problemMarks, type Store } from '../model/store';
import { isContainer, type Breakpoint, type State } from '../model/types';

const TYPE_ICON: Record<string, string> = {
  execution: 'E',
  decider: 'D',
  hierarchy: 'H',
  preemptive_concurrency: 'P',
  barrier_concurrency: 'B',
  library: 'L',
};

interface RowProps {
  s: State;
  path: string;
  depth: number;
  hasKids: boolean;
  expanded: boolean;
  selected: boolean;
  status: string;
  held: boolean;
  heldAtBreakpoint: boolean;
  bp: Breakpoint | undefined;
  problem: 'error' | 'warning' | undefined;
  problemText: string;
  on: Handlers;
}

interface Handlers {
  click(path: string): void;
  dbl(path: string): void;
  twist(path: string): void;
  bp(path: string, enable: boolean): void;
}

/** One row of the tree; re-rendered only when what it shows changes (its state, status, selection…). */
const Row = memo(function Row({ s, path, depth, hasKids, expanded, selected, status, held, heldAtBreakpoint, bp, problem, problemText, on }: RowProps) {
  return (
    <div
      className={`treerow ${selected ? 'sel' : ''} ${status} ${held ? 'held' : ''}`}
      style={{ paddingLeft: 4 + depth * 12 }}
      data-path={path}
      data-testid="tree-row"
      onClick={() => on.click(path)}
      onDoubleClick={() => on.dbl(path)}
    >
      <span
        className="twisty"
        onClick={(e) => {
          e.stopPropagation();
          on.twist(path);
        }}
      >
        {hasKids ? (expanded ? '▾' : '▸') : ' '}
      </span>
      <span className={`ticon t-${s.kind.type}`}>{TYPE_ICON[s.kind.type]}</span>
      <span className="tname">{s.name}</span>
      {problem && (
        <span className={`pmark ${problem}`} data-testid="problem-mark" title={problemText}>
          {problem === 'error' ? '✖' : '⚠'}
        </span>
      )}
      {held && (
        <span className="heldmark" data-testid="held-mark" title={heldAtBreakpoint ? 'the execution holds before this state (breakpoint)' : 'the execution holds before this state'}>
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
            on.bp(path, bp.enabled === false);
          }}
        >
          {bp.enabled === false ? '○' : '●'}
        </span>
      )}
      <span className="tid">{s.id}</span>
    </div>
  );
});

export function StateTree({ store, actions }: { store: Store; actions: Actions }) {
  const [open, setOpen] = useState<Set<string>>(new Set());
  const ref = useRef({ store, actions, open });
  ref.current = { store, actions, open };
  const on = useMemo<Handlers>(
    () => ({
      click: (path) => {
        ref.current.store.select([{ type: 'state', path }]);
        ref.current.actions.canvas?.centre(path);
      },
      dbl: (path) => ref.current.actions.canvas?.focus(path),
      twist: (path) => {
        const n = new Set(ref.current.open);
        if (n.has(path)) n.delete(path);
        else n.add(path);
        setOpen(n);
      },
      bp: (path, enable) => ref.current.actions.enableBreakpoint(path, enable),
    }),
    [],
  );
  const m = store.machine;
  if (!m) return <div className="muted">no machine</div>;
  const sel = new Set(store.selectedStatePaths());
  const shown = store.shown(m);
  const problems = problemMarks(m.problems);
  const bps = new Map(m.breakpoints.map((b) => [b.path, b]));
  // ancestors of selected and active states are always expanded
  const forced = new Set<string>();
  for (const p of [...sel, ...shown.active]) {
    const ids = p.split('/');
    for (let i = 1; i < ids.length; i++) forced.add(ids.slice(0, i).join('/'));
  }
  const rows: React.ReactNode[] = [];
  const walk = (s: State, path: string, depth: number) => {
    const kids = isContainer(s) ? Object.values(s.kind.states) : [];
    const expanded = depth === 0 || open.has(path) || forced.has(path);
    const problem = problems.get(path);
    rows.push(
      <Row
        key={path}
        s={s}
        path={path}
        depth={depth}
        hasKids={kids.length > 0}
        expanded={expanded}
        selected={sel.has(path)}
        status={shown.active.has(path) ? 'active' : shown.waiting.has(path) ? 'waiting' : ''}
        held={shown.held === path}
        heldAtBreakpoint={m.heldAtBreakpoint}
        bp={bps.get(path)}
        problem={problem}
        problemText={problem ? m.problems.filter((p) => p.state_path === path).map((p) => p.message).join('\n') : ''}
        on={on}
      />,
    );
    if (expanded) for (const c of kids) walk(c, childPath(path, c.id), depth + 1);
  };
  walk(m.model.root, m.model.root.id, 0);
  return <div className="tree">{rows}</div>;
}
