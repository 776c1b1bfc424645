// The runs of a machine as the client records them from execution events and history items.
import type { Json } from './types';

export interface RunItem {
  seq: number;
  /** history item id (items from get_history; start_from_history needs it) */
  id?: string;
  type: 'call' | 'return';
  path: string;
  name: string;
  data: Record<string, Json> | null;
  outcome?: { id: number; name: string } | null;
  time: number;
  /** a start_from_history point (a call the server can start from) */
  startable?: boolean;
  /** a container's record of running its children (RAFCON's call type CONTAINER), besides its parent's EXECUTE record */
  container?: boolean;
}

export interface Run {
  run_id: string;
  started: number;
  finished: number | null;
  outcome: { id: number; name: string } | null;
  items: RunItem[];
}

/** The latest port values and outcome of each state, by state path. */
export type PortValues = Map<string, { inputs?: Record<string, Json>; outputs?: Record<string, Json>; outcome?: { id: number; name: string } }>;
