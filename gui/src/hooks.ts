// React binding of the store: components re-render when the store's version changes.
import { useSyncExternalStore } from 'react';
import type { Store } from './model/store';

export function useStore(store: Store): number {
  return useSyncExternalStore(store.subscribe, store.getVersion);
}
