// Main-thread side of the ELK worker: starts it lazily, sends a machine's structure, returns meta patches.
import { layoutTree } from '../model/autolayout';
import type { MetaPatch } from '../model/meta';
import type { State } from '../model/types';

export class ElkRunner {
  private worker: Worker | null = null;
  private next = 1;
  private waiting = new Map<number, (m: Map<string, MetaPatch> | null) => void>();
  lastMs = 0;

  layout(root: State): Promise<Map<string, MetaPatch> | null> {
    if (!this.worker) {
      this.worker = new Worker(new URL('./elk.worker.ts', import.meta.url), { type: 'module' });
      this.worker.onmessage = (ev) => {
        const { id, patches, error, ms } = ev.data;
        const f = this.waiting.get(id);
        this.waiting.delete(id);
        this.lastMs = ms ?? 0;
        (window as any).__rafconElkMs = ms;
        if (error) console.warn('ELK layout failed:', error);
        f?.(patches ? new Map(patches) : null);
      };
    }
    const id = this.next++;
    return new Promise((resolve) => {
      this.waiting.set(id, resolve);
      this.worker!.postMessage({ id, tree: layoutTree(root) });
    });
  }
}
