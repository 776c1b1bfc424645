// Specification of reading and writing meta_data.json layout values (rafcon-gui-layout.md section 1).
import { describe, expect, it } from 'vitest';
import { decodePt, patchMeta, readStateMeta, readWaypoints, tuple } from '../src/model/meta';

describe('geometric values', () => {
  it('accepts only a tuple object of exactly two numbers', () => {
    expect(decodePt(tuple(1, 2.5))).toEqual({ x: 1, y: 2.5 });
    expect(decodePt([1, 2] as any)).toBeNull();
    expect(decodePt({})).toBeNull();
    expect(decodePt({ __jsonqualname__: '__builtin__.tuple', items: [1] })).toBeNull();
    expect(decodePt({ __jsonqualname__: '__builtin__.tuple', items: [1, 'x'] })).toBeNull();
    expect(decodePt(undefined)).toBeNull();
  });

  it('treats {} waypoints as no waypoints and skips invalid points', () => {
    expect(readWaypoints({ transition1: { gui: { editor_gaphas: { waypoints: {} } } } }, 'transition1')).toEqual([]);
    expect(readWaypoints({ transition1: { gui: { editor_gaphas: { waypoints: [tuple(1, 2), [3, 4], tuple(5, 6)] } } } }, 'transition1')).toEqual([{ x: 1, y: 2 }, { x: 5, y: 6 }]);
  });

  it('reads show_content only when it is true ({} means false)', () => {
    expect(readStateMeta({ gui: { show_content: {} } }).showContent).toBe(false);
    expect(readStateMeta({ gui: { show_content: true } }).showContent).toBe(true);
  });
});

describe('patchMeta', () => {
  const original = {
    gui: { editor_gaphas: { rel_pos: tuple(1, 1), size: tuple(10, 10), background_color: false, inner_connector_pos: 'old junk' } },
    input13: { stale: true },
    outcome0: { gui: { editor_gaphas: { rel_pos: tuple(10, 2) } } },
  };

  it('writes points as __builtin__.tuple objects and keeps every key it does not touch', () => {
    const m = patchMeta(original, { relPos: { x: 5, y: 6 }, ports: { income: { x: 0.2, y: 3 } }, waypoints: { transition3: [{ x: 7, y: 8 }] } }) as any;
    expect(m.gui.editor_gaphas.rel_pos).toEqual({ __jsonqualname__: '__builtin__.tuple', items: [5, 6] });
    expect(m.gui.editor_gaphas.size).toEqual(tuple(10, 10));
    expect(m.gui.editor_gaphas.background_color).toBe(false);
    expect(m.gui.editor_gaphas.inner_connector_pos).toBe('old junk');
    expect(m.input13).toEqual({ stale: true });
    expect(m.outcome0).toEqual(original.outcome0);
    expect(m.income.gui.editor_gaphas.rel_pos).toEqual(tuple(0.2, 3));
    expect(m.transition3.gui.editor_gaphas.waypoints).toEqual([tuple(7, 8)]);
  });

  it('does not modify the meta data it was given', () => {
    const before = JSON.stringify(original);
    patchMeta(original, { relPos: { x: 99, y: 99 } });
    expect(JSON.stringify(original)).toBe(before);
  });

  it('creates the structure from nothing', () => {
    expect(patchMeta(null, { size: { x: 3, y: 4 } })).toEqual({ gui: { editor_gaphas: { size: tuple(3, 4) } } });
  });
});
