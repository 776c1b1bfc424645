// Specification of replaying a run: the execution as it was at one item of its history.
import { describe, expect, it } from 'vitest';
import { replayAt } from '../src/model/replay';
import type { RunItem } from '../src/model/store';

const call = (path: string, data: Record<string, number> = {}): RunItem => ({ seq: 0, type: 'call', path, name: path, data, time: 0 });
const ret = (path: string, data: Record<string, number> = {}, outcome = { id: 0, name: 'success' }): RunItem => ({ seq: 0, type: 'return', path, name: path, data, outcome, time: 0 });

// root → A (in 1, out 2) → B (in 2, out 3) → root returns
const run = [call('R'), call('R/A', { x: 1 }), ret('R/A', { y: 2 }), call('R/B', { x: 2 }), ret('R/B', { y: 3 }, { id: 1, name: 'done' }), ret('R', {})];

describe('replaying a run', () => {
  it('shows the states between their call and their return as active', () => {
    expect([...replayAt(run, 0).active]).toEqual(['R']);
    expect([...replayAt(run, 1).active]).toEqual(['R', 'R/A']);
    expect([...replayAt(run, 2).active]).toEqual(['R']);
    expect([...replayAt(run, 5).active]).toEqual([]);
  });

  it('the state that has just returned waits for its successor', () => {
    expect([...replayAt(run, 2).waiting]).toEqual(['R/A']);
    expect([...replayAt(run, 3).waiting]).toEqual([]);
  });

  it('each state shows the inputs of its call and the outputs and outcome of its return, as they were then', () => {
    expect(replayAt(run, 1).values.get('R/A')).toEqual({ inputs: { x: 1 } });
    expect(replayAt(run, 2).values.get('R/A')).toEqual({ inputs: { x: 1 }, outputs: { y: 2 }, outcome: { id: 0, name: 'success' } });
    expect(replayAt(run, 3).values.get('R/B')).toEqual({ inputs: { x: 2 } });
    expect(replayAt(run, 4).values.get('R/B')?.outcome).toEqual({ id: 1, name: 'done' });
    expect(replayAt(run, 2).values.has('R/B')).toBe(false);
  });

  it('a state run again shows its new call without the outputs of its last return', () => {
    const loop = [call('R'), call('R/A', { x: 1 }), ret('R/A', { y: 2 }), call('R/A', { x: 2 })];
    expect(replayAt(loop, 3).values.get('R/A')).toEqual({ inputs: { x: 2 } });
  });

  it('a child container is active from its parent\'s call record to its return record, its own two in between', () => {
    const nested = [call('R'), call('R/H'), call('R/H'), call('R/H/A'), ret('R/H/A'), ret('R/H'), ret('R/H')];
    expect([...replayAt(nested, 5).active]).toEqual(['R', 'R/H']);
    expect([...replayAt(nested, 6).active]).toEqual(['R']);
  });

  it('concurrent branches are active together', () => {
    const par = [call('R'), call('R/P'), call('R/P/A'), call('R/P/B'), ret('R/P/A'), ret('R/P/B')];
    expect([...replayAt(par, 3).active]).toEqual(['R', 'R/P', 'R/P/A', 'R/P/B']);
    expect([...replayAt(par, 4).active]).toEqual(['R', 'R/P', 'R/P/B']);
  });
});
