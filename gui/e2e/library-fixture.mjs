// A library folder for the end-to-end tests, written by the tests themselves: robot/navigation/patrol (a hierarchy
// of two states fed by a scoped variable) and generic/wait (an execution state with a float input), in RAFCON's folder format.
import { mkdtempSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { writeMachineFolder } from '../dev/rafcon-folder.mjs';

const T = (x, y) => ({ __jsonqualname__: '__builtin__.tuple', items: [x, y] });
const meta = (x, y, w, h) => ({ gui: { editor_gaphas: { rel_pos: T(x, y), size: T(w, h) } } });
const outcomes = (user) => ({ '-2': { id: -2, name: 'preempted' }, '-1': { id: -1, name: 'aborted' }, ...Object.fromEntries(Object.entries(user).map(([k, v]) => [k, { id: Number(k), name: v }])) });
const exec = (id, name, script, m, inputs = {}) => ({ id, name, description: null, outcomes: outcomes({ 0: 'success' }), input_data_ports: inputs, output_data_ports: {}, semantic_data: {}, meta: m, kind: { type: 'execution', script } });
const model = (root) => ({ root, creation_time: '2026-01-01 00:00:00', version: null, used_rafcon_version: '2.4.0', meta: {} });

const patrol = {
  id: 'PATROL', name: 'patrol', description: null, outcomes: outcomes({ 0: 'done' }), input_data_ports: {}, output_data_ports: {}, semantic_data: {}, meta: meta(0, 0, 100, 60),
  kind: {
    type: 'hierarchy',
    states: {
      GOTOAA: exec('GOTOAA', 'go to waypoint', 'def execute(self, inputs, outputs, gvm):\n    return 0\n', meta(10, 20, 30, 30), {
        1: { id: 1, name: 'waypoint', data_type: 'int', default_value: 0 },
      }),
      LOOKAR: exec('LOOKAR', 'look around', 'def execute(self, inputs, outputs, gvm):\n    return 0\n', meta(55, 20, 30, 30)),
    },
    transitions: {
      1: { id: 1, from_state: null, from_outcome: null, to_state: 'GOTOAA', to_outcome: null },
      2: { id: 2, from_state: 'GOTOAA', from_outcome: 0, to_state: 'LOOKAR', to_outcome: null },
      3: { id: 3, from_state: 'LOOKAR', from_outcome: 0, to_state: 'PATROL', to_outcome: 0 },
    },
    // the patrol's scoped waypoint counter feeds the first state (a data flow inside the library's content)
    data_flows: { 4: { id: 4, from_state: 'PATROL', from_key: 5, to_state: 'GOTOAA', to_key: 1 } },
    scoped_variables: { 5: { id: 5, name: 'next_waypoint', data_type: 'int', default_value: 0 } },
  },
};
const wait = exec('WAITLB', 'wait', 'def execute(self, inputs, outputs, gvm):\n    self.preemptive_wait(inputs["duration"])\n    return 0\n', meta(0, 0, 40, 40), {
  0: { id: 0, name: 'duration', data_type: 'float', default_value: 0.1 },
});

/** Writes the library folder into a fresh temp dir; returns the folder (give it to `rafcon serve --library-path`). */
export function libraryFolder() {
  const dir = join(mkdtempSync(join(tmpdir(), 'rafcon-e2e-libs-')), 'libs');
  writeMachineFolder(model(patrol), join(dir, 'robot', 'navigation', 'patrol'));
  writeMachineFolder(model(wait), join(dir, 'generic', 'wait'));
  return dir;
}
