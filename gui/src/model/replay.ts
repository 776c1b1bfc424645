// Replaying a finished run on the canvas: the execution as it was at one item of the run's history.
import type { PortValues, RunItem } from './run';

export interface Replay {
  machine: string;
  run: string;
  /** "run 3", for the replay bar */
  label: string;
  items: RunItem[];
  /** the item shown: items[0..index] have happened */
  index: number;
}

/** What the canvas, the tree and the state editor show of an execution. */
export interface Shown {
  active: Set<string>;
  waiting: Set<string>;
  held: string | null;
  values: PortValues;
}

const cache = new WeakMap<RunItem[], Map<number, Shown>>();

/**
 * The execution after items[0..index]: a state is active from its (first) call to its (last) return; the state that has just
 * returned waits for its successor; each state shows the last inputs and outputs it had.
 */
export function replayAt(items: RunItem[], index: number): Shown {
  let byIndex = cache.get(items);
  if (!byIndex) cache.set(items, (byIndex = new Map()));
  const hit = byIndex.get(index);
  if (hit) return hit;
  // a child container has two records (its parent's EXECUTE and its own CONTAINER): open calls are counted
  const open = new Map<string, number>();
  const values: Shown['values'] = new Map();
  const last = Math.min(index, items.length - 1);
  for (let i = 0; i <= last; i++) {
    const it = items[i];
    const v = { ...(values.get(it.path) ?? {}) };
    if (it.type === 'call') {
      open.set(it.path, (open.get(it.path) ?? 0) + 1);
      v.inputs = it.data ?? {};
      delete v.outputs;
      delete v.outcome;
    } else {
      const left = (open.get(it.path) ?? 1) - 1;
      if (left > 0) open.set(it.path, left);
      else open.delete(it.path);
      v.outputs = it.data ?? {};
      if (it.outcome) v.outcome = it.outcome;
    }
    values.set(it.path, v);
  }
  const active = new Set(open.keys());
  const now = items[last];
  const shown: Shown = { active, waiting: new Set(now?.type === 'return' ? [now.path] : []), held: null, values };
  if (byIndex.size > 64) byIndex.clear();
  byIndex.set(index, shown);
  return shown;
}
