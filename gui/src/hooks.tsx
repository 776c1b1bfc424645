// React binding of the store: components re-render when the store changes; bursts of server events (a running
// machine) re-render a panel at most every `throttleMs`, while the user's own actions re-render it at once.
import { memo, useEffect, useReducer, type ComponentType } from 'react';
import type { Store } from './model/store';

export function useStore(store: Store, throttleMs = 0): void {
  const [, render] = useReducer((x: number) => x + 1, 0);
  useEffect(() => {
    let last = 0;
    let timer: ReturnType<typeof setTimeout> | null = null;
    let seen = store.version;
    const now = () => (typeof performance !== 'undefined' ? performance.now() : Date.now());
    const fire = () => {
      timer = null;
      last = now();
      seen = store.version;
      render();
    };
    const unsub = store.subscribe(() => {
      if (store.version === seen) return;
      if (store.urgent || throttleMs === 0) {
        if (timer) clearTimeout(timer);
        return fire();
      }
      const wait = throttleMs - (now() - last);
      if (wait <= 0) fire();
      else if (!timer) timer = setTimeout(fire, wait);
    });
    // a change between the first render and this subscription
    if (store.version !== seen) fire();
    return () => {
      unsub();
      if (timer) clearTimeout(timer);
    };
  }, [store, throttleMs]);
}

/** A panel that re-renders on its own when the store changes (not with its parent), throttled as useStore. */
export function live<P extends { store: Store }>(C: ComponentType<P>, throttleMs: number): ComponentType<P> {
  const L = (props: P) => {
    useStore(props.store, throttleMs);
    return <C {...props} />;
  };
  L.displayName = `live(${C.displayName ?? C.name})`;
  return memo(L) as unknown as ComponentType<P>;
}
