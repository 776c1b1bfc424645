// The execution history as RAFCON's tree of calls: each call of a state with the calls made while it ran inside it.
import { parentPath } from './layout';
import type { RunItem } from './run';

export interface CallNode {
  call: RunItem;
  /** index of the call in the run's items (replay, history ids) */
  index: number;
  /** the matching return, null while the state runs (or when the run was stopped) */
  ret: RunItem | null;
  retIndex: number | null;
  children: CallNode[];
  depth: number;
  /** bumped when the node changes (its return arrived): rows re-render only then */
  version: number;
}

/**
 * Builds the tree from a run's call and return records, oldest first, incrementally (a live run's records only grow;
 * the nodes built stay the same objects). A call nests in the latest call of its parent state that has not returned;
 * a container's record of running its children (RAFCON's call type CONTAINER) nests in the container's own call. A
 * return closes the latest open call of its state. Calls whose parent is not open (a run started from a state, a
 * run-only run) are at the top.
 */
export class CallTree {
  roots: CallNode[] = [];
  size = 0;
  private done = 0;
  private items: RunItem[] | null = null;
  private open = new Map<string, CallNode[]>();

  update(items: RunItem[]): this {
    if (items !== this.items || items.length < this.done) {
      this.items = items;
      this.roots = [];
      this.size = 0;
      this.done = 0;
      this.open = new Map();
    }
    for (; this.done < items.length; this.done++) this.add(items[this.done], this.done);
    return this;
  }

  private latest(path: string | null): CallNode | null {
    const l = path === null ? undefined : this.open.get(path);
    return l && l.length ? l[l.length - 1] : null;
  }

  private add(it: RunItem, index: number) {
    if (it.type === 'call') {
      const parent = it.container ? this.latest(it.path) : this.latest(parentPath(it.path));
      const node: CallNode = { call: it, index, ret: null, retIndex: null, children: [], depth: parent ? parent.depth + 1 : 0, version: 0 };
      (parent ? parent.children : this.roots).push(node);
      if (parent) parent.version++;
      this.size++;
      const l = this.open.get(it.path) ?? [];
      l.push(node);
      this.open.set(it.path, l);
    } else {
      const node = this.open.get(it.path)?.pop();
      if (node) {
        node.ret = it;
        node.retIndex = index;
        node.version++;
      }
    }
  }
}

export function callTree(items: RunItem[]): CallNode[] {
  return new CallTree().update(items).roots;
}

/** The rows shown: the nodes in order, the children of folded nodes left out. */
export function visibleRows(roots: CallNode[], folded: Set<number>): CallNode[] {
  const out: CallNode[] = [];
  const stack: CallNode[] = [...roots].reverse();
  while (stack.length) {
    const n = stack.pop()!;
    out.push(n);
    if (!folded.has(n.index)) for (let i = n.children.length - 1; i >= 0; i--) stack.push(n.children[i]);
  }
  return out;
}
