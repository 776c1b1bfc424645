// The state machine model as the protocol (docs/protocol.md section 3) carries it, plus protocol message types.

export type Json = null | boolean | number | string | Json[] | { [k: string]: Json };
export type JsonObject = { [k: string]: Json };

export interface Outcome {
  id: number;
  name: string;
}

export interface DataPort {
  id: number;
  name: string;
  data_type: string;
  default_value: Json;
}

export interface Transition {
  id: number;
  from_state: string | null;
  from_outcome: number | null;
  to_state: string;
  to_outcome: number | null;
}

export interface DataFlow {
  id: number;
  from_state: string;
  from_key: number;
  to_state: string;
  to_key: number;
}

export type ContainerType = 'hierarchy' | 'preemptive_concurrency' | 'barrier_concurrency';
export type StateType = 'execution' | 'decider' | ContainerType | 'library';

export interface ExecutionKind {
  type: 'execution' | 'decider';
  script: string | null;
}

export interface ContainerKind {
  type: ContainerType;
  states: Record<string, State>;
  transitions: Record<string, Transition>;
  data_flows: Record<string, DataFlow>;
  scoped_variables: Record<string, DataPort>;
}

export interface LibraryKind {
  type: 'library';
  library_path: string;
  library_name: string;
  version: string | null;
  input_data_port_runtime_values: Record<string, Json>;
  use_runtime_value_input_data_ports: Record<string, boolean>;
  output_data_port_runtime_values: Record<string, Json>;
  use_runtime_value_output_data_ports: Record<string, boolean>;
}

export type StateKind = ExecutionKind | ContainerKind | LibraryKind;

export interface State {
  id: string;
  name: string;
  description: string | null;
  outcomes: Record<string, Outcome>;
  input_data_ports: Record<string, DataPort>;
  output_data_ports: Record<string, DataPort>;
  semantic_data: JsonObject;
  meta: JsonObject | null;
  kind: StateKind;
}

export interface Model {
  root: State;
  creation_time?: string;
  version?: string | null;
  used_rafcon_version?: string;
  meta?: JsonObject;
}

export interface ExecutionInfo {
  mode: string;
  mode_number: number;
  active_states: string[];
  run_id: string | null;
}

export interface Breakpoint {
  path: string;
  enabled: boolean;
}

/** What `rafcon validate` finds in a machine (protocol.md: PROBLEM). */
export interface Problem {
  severity: 'error' | 'warning';
  code: string;
  message: string;
  file: string | null;
  state_path: string | null;
  state_names: string | null;
}

export interface MachineInfo {
  machine_id: string;
  path: string | null;
  dirty: boolean;
  model: Model;
  execution: ExecutionInfo;
  breakpoints: Breakpoint[];
  undo: string[];
  redo: string[];
  problems?: Problem[];
}

export interface LibraryRef {
  library_path: string;
  library_name: string;
}

export interface Snapshot {
  type: 'snapshot';
  seq: number;
  resync: boolean;
  machines: MachineInfo[];
  global_variables: Record<string, Json>;
  libraries: LibraryRef[];
  /** questions of running states waiting for an answer (protocol section 4) */
  dialogs?: OperatorDialog[];
}

/** A question a running state puts to the operator (the generic dialog libraries): `dialog` events. */
export interface OperatorDialog {
  id: number;
  machine_id: string;
  state_path: string;
  state_name: string;
  title: string;
  text: string;
  options: string[];
  /** a text entry with this initial text, or null */
  entry: string | null;
  checkboxes: string[];
}

/** An EDIT of protocol section 6: an object with an `op` and its fields. */
export type Edit = { op: string; [k: string]: Json | undefined };

export interface ServerEvent {
  kind: string;
  machine_id?: string;
  [k: string]: any;
}

export function isContainer(s: State): s is State & { kind: ContainerKind } {
  const t = s.kind.type;
  return t === 'hierarchy' || t === 'preemptive_concurrency' || t === 'barrier_concurrency';
}

export function isExecution(s: State): s is State & { kind: ExecutionKind } {
  return s.kind.type === 'execution' || s.kind.type === 'decider';
}

export const DECIDER_ID = 'unique_decider_state_id';
