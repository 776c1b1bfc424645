// State machine tree: the hierarchy; click selects and centres a state, active states are highlighted live (a folded
// state with active states inside too). Only the rows in view are drawn.
import { memo, useEffect, useLayoutEffect, useMemo, useRef, useState } from 'react';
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

/** Height of a tree row in CSS px (fixed: the tree draws only the rows in view). */
export const ROW_H = 20;
/** Rows drawn above and below the visible ones. */
const OVERSCAN = 10;

interface Item {
  s: State;
  path: string;
  depth: number;
  hasKids: boolean;
  expanded: boolean;
}

/**
 * The rows of the tree in order: every state whose ancestors are expanded (the root always, ancestors of `forced`
 * states too), without recursion.
 */
export function treeRows(root: State, open: Set<string>, forced: Set<string>): Item[] {
  const out: Item[] = [];
  const stack: [State, string, number][] = [[root, root.id, 0]];
  while (stack.length) {
    const [s, path, depth] = stack.pop()!;
    const kids = isContainer(s) ? Object.values(s.kind.states) : [];
    const expanded = depth === 0 || open.has(path) || forced.has(path);
    out.push({ s, path, depth, hasKids: kids.length > 0, expanded });
    if (expanded) for (let i = kids.length - 1; i >= 0; i--) stack.push([kids[i], childPath(path, kids[i].id), depth + 1]);
  }
  return out;
}

export function StateTree({ store, actions }: { store: Store; actions: Actions }) {
  const [open, setOpen] = useState<Set<string>>(new Set());
  const [view, setView] = useState({ top: 0, height: 800 });
  const box = useRef<HTMLDivElement>(null);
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
  // the scrolling panel around the tree: only the rows in its view are drawn
  const scroller = () => (box.current?.closest('.panelbody') as HTMLElement | null) ?? null;
  useEffect(() => {
    const el = scroller();
    if (!el) return;
    let raf = 0;
    const read = () => {
      raf = 0;
      const top = Math.max(0, el.scrollTop - (box.current?.offsetTop ?? 0) + el.offsetTop);
      setView((v) => (v.top === top && v.height === el.clientHeight ? v : { top, height: el.clientHeight }));
    };
    const onScroll = () => (raf ||= requestAnimationFrame(read));
    read();
    el.addEventListener('scroll', onScroll, { passive: true });
    const ro = new ResizeObserver(onScroll);
    ro.observe(el);
    return () => {
      el.removeEventListener('scroll', onScroll);
      ro.disconnect();
      cancelAnimationFrame(raf);
    };
  }, []);
  const m = store.machine;
  const selPaths = store.selectedStatePaths();
  const shown = m ? store.shown(m) : null;
  // ancestors of selected states are expanded; a folded state with active states inside is marked (expanding the
  // tree along a running execution would reshuffle its rows many times a second)
  const ancestors = (paths: Iterable<string>) => {
    const out = new Set<string>();
    for (const p of paths) {
      const ids = p.split('/');
      for (let i = 1; i < ids.length; i++) out.add(ids.slice(0, i).join('/'));
    }
    return out;
  };
  const forced = ancestors(selPaths);
  const activeInside = ancestors(shown?.active ?? []);
  const items = m ? treeRows(m.model.root, open, forced) : [];
  // a state selected elsewhere (canvas, history) is scrolled into view
  const firstSel = selPaths[0] ?? null;
  const lastSel = useRef<string | null>(null);
  useLayoutEffect(() => {
    if (firstSel === lastSel.current) return;
    lastSel.current = firstSel;
    const el = scroller();
    if (!el || !firstSel) return;
    const i = items.findIndex((it) => it.path === firstSel);
    if (i < 0) return;
    const y = (box.current?.offsetTop ?? 0) - el.offsetTop + i * ROW_H;
    if (y < el.scrollTop || y + ROW_H > el.scrollTop + el.clientHeight) el.scrollTop = Math.max(0, y - el.clientHeight / 2);
  });
  if (!m || !shown)
    return (
      <div className="tree" ref={box}>
        <div className="muted">no machine</div>
      </div>
    );
  const sel = new Set(selPaths);
  const problems = problemMarks(m.problems);
  const bps = new Map(m.breakpoints.map((b) => [b.path, b]));
  const from = Math.max(0, Math.floor(view.top / ROW_H) - OVERSCAN);
  const to = Math.min(items.length, Math.ceil((view.top + view.height) / ROW_H) + OVERSCAN);
  const rows = items.slice(from, to).map(({ s, path, depth, hasKids, expanded }) => {
    const problem = problems.get(path);
    return (
      <Row
        key={path}
        s={s}
        path={path}
        depth={depth}
        hasKids={hasKids}
        expanded={expanded}
        selected={sel.has(path)}
        status={shown.active.has(path) ? 'active' : shown.waiting.has(path) ? 'waiting' : !expanded && activeInside.has(path) ? 'activein' : ''}
        held={shown.held === path}
        heldAtBreakpoint={m.heldAtBreakpoint}
        bp={bps.get(path)}
        problem={problem}
        problemText={problem ? m.problems.filter((p) => p.state_path === path).map((p) => p.message).join('\n') : ''}
        on={on}
      />
    );
  });
  return (
    <div className="tree" ref={box} data-testid="state-tree" data-rows={items.length} style={{ height: items.length * ROW_H, position: 'relative' }}>
      <div style={{ position: 'absolute', top: from * ROW_H, left: 0, right: 0 }}>{rows}</div>
    </div>
  );
}
