// The state machine model and the protocol's messages as the GUI uses them: the protocol's types generated from
// the server's Rust types (src/net/protocol, docs/protocol.md), under the names the GUI gives them.
import type * as P from '../net/protocol';

export type Json = P.Value;
export type JsonObject = { [k: string]: Json };

export type Outcome = P.Outcome;
export type DataPort = P.DataPort;
export type Transition = P.Transition;
export type DataFlow = P.DataFlow;
export type State = P.State;
export type Model = P.StateMachine;
export type StateKind = P.StateKind;

export type ContainerType = 'hierarchy' | 'preemptive_concurrency' | 'barrier_concurrency';
export type StateType = 'execution' | 'decider' | ContainerType | 'library';
export type ExecutionKind = Extract<StateKind, { type: 'execution' | 'decider' }>;
export type ContainerKind = { type: ContainerType } & P.Container;
export type LibraryKind = { type: 'library' } & P.LibraryState;

export type ExecutionInfo = P.ExecutionView;
export type Breakpoint = P.BreakpointView;
/** What `rafcon validate` finds in a machine (protocol.md: PROBLEM). */
export type Problem = P.Diagnostic;
export type MachineInfo = P.Machine;
export type LibraryRef = P.LibraryRef;
export type Snapshot = P.Snapshot;
/** A question a running state puts to the operator (the generic dialog libraries): `dialog` events. */
export type OperatorDialog = P.Dialog;
/** An EDIT of protocol section 6. */
export type Edit = P.Edit;
export type ServerEvent = P.Event;
export type ServerMessage = P.ServerMessage;

export function isContainer(s: State): s is State & { kind: ContainerKind } {
  const t = s.kind.type;
  return t === 'hierarchy' || t === 'preemptive_concurrency' || t === 'barrier_concurrency';
}

export function isExecution(s: State): s is State & { kind: ExecutionKind } {
  return s.kind.type === 'execution' || s.kind.type === 'decider';
}

export const DECIDER_ID = 'unique_decider_state_id';

/** The open / save-as dialog the GUI shows (panels/FileDialog). */
export interface DialogRequest {
  mode: 'open' | 'save';
  /** the folder to start in (e.g. the machine's own folder's parent) */
  start?: string | null;
  /** proposed folder name for save as */
  name?: string;
  done(path: string): void;
}

