// Builders of small models for the unit tests.
import { tuple } from '../src/model/meta';
import type { DataPort, JsonObject, State } from '../src/model/types';

export const T = tuple;

export function meta(rel: [number, number] | null, size: [number, number] | null, extra: JsonObject = {}): JsonObject {
  const g: JsonObject = {};
  if (rel) g.rel_pos = T(rel[0], rel[1]);
  if (size) g.size = T(size[0], size[1]);
  return { gui: { editor_gaphas: g }, ...extra };
}

const outcomes = (user: Record<number, string> = { 0: 'success' }) => ({
  '-2': { id: -2, name: 'preempted' },
  '-1': { id: -1, name: 'aborted' },
  ...Object.fromEntries(Object.entries(user).map(([k, v]) => [k, { id: Number(k), name: v }])),
});

export function exec(id: string, m: JsonObject | null, o: { outcomes?: Record<number, string>; inputs?: DataPort[]; outputs?: DataPort[] } = {}): State {
  return {
    id, name: id.toLowerCase(), description: null, outcomes: outcomes(o.outcomes),
    input_data_ports: Object.fromEntries((o.inputs ?? []).map((p) => [String(p.id), p])),
    output_data_ports: Object.fromEntries((o.outputs ?? []).map((p) => [String(p.id), p])),
    semantic_data: {}, meta: m, kind: { type: 'execution', script: 'def execute(self, inputs, outputs, gvm):\n    return 0\n' },
  };
}

export function hier(id: string, m: JsonObject | null, states: State[], o: { transitions?: [string | null, number | null, string, number | null][]; flows?: [string, number, string, number][]; inputs?: DataPort[]; outputs?: DataPort[]; scoped?: DataPort[]; outcomes?: Record<number, string> } = {}): State {
  return {
    ...exec(id, m, o),
    kind: {
      type: 'hierarchy',
      states: Object.fromEntries(states.map((s) => [s.id, s])),
      transitions: Object.fromEntries((o.transitions ?? []).map(([a, b, c, d], i) => [String(i + 1), { id: i + 1, from_state: a, from_outcome: b, to_state: c, to_outcome: d }])),
      data_flows: Object.fromEntries((o.flows ?? []).map(([a, b, c, d], i) => [String(i + 50), { id: i + 50, from_state: a, from_key: b, to_state: c, to_key: d }])),
      scoped_variables: Object.fromEntries((o.scoped ?? []).map((p) => [String(p.id), p])),
    },
  };
}

export const port = (id: number, name: string, data_type = 'int'): DataPort => ({ id, name, data_type, default_value: 0 });

/** The worked example of rafcon-gui-layout.md section 6 (numbers from that document), reduced to three states. */
export function bottles(): State {
  const sing = exec('PXTKIH', {
    gui: { editor_gaphas: { rel_pos: T(14.576, 41.26), size: T(30.804, 29.685) } },
    income: { gui: { editor_gaphas: { rel_pos: T(0.594, 2.968) } } },
    outcome0: { gui: { editor_gaphas: { rel_pos: T(30.21, 2.968) } } },
  }, { outcomes: { 0: 'done' } });
  const decimate = exec('NDIVLD', {
    gui: { editor_gaphas: { rel_pos: T(60.294, 41.56), size: T(29.082, 29.385) } },
    income: { gui: { editor_gaphas: { rel_pos: T(60.876 - 60.294, 44.498 - 41.56) } } },
  });
  return hier('GLSUJY', {
    gui: { editor_gaphas: { rel_pos: T(0, 0), size: T(149.671, 86.579) } },
    income: { gui: { editor_gaphas: { rel_pos: T(1.732, 47.653) } } },
    outcome0: { gui: { editor_gaphas: { rel_pos: T(147.94, 72.08) } } },
    transition8: { gui: { editor_gaphas: { waypoints: [] } } },
    unknown_key: { keep: 'me' },
  }, [sing, decimate], {
    outcomes: { 0: 'the end' },
    transitions: [[null, null, 'PXTKIH', null], ['PXTKIH', 0, 'NDIVLD', null], ['NDIVLD', 0, 'GLSUJY', 0]],
  });
}
