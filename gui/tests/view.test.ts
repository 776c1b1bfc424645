// Specification of map-like navigation and level of detail (rafcon-gui-layout.md 4.12 and 5.2).
import { describe, expect, it } from 'vitest';
import { computeLayout } from '../src/model/layout';
import { fitRect, nameVisible, pan, portsVisible, stateVisible, toScreen, toWorld, wheelFactor, zoomAt } from '../src/model/view';
import { exec, hier, meta } from './helpers';

describe('camera', () => {
  it('zooms around the pointer: the canvas point under the pointer stays under it', () => {
    const cam = { x: 10, y: 20, zoom: 2 };
    const at = { x: 300, y: 200 };
    const before = toWorld(cam, at);
    const next = zoomAt(cam, at, 1.7);
    expect(next.zoom).toBeCloseTo(3.4);
    const after = toWorld(next, at);
    expect(after.x).toBeCloseTo(before.x);
    expect(after.y).toBeCloseTo(before.y);
  });

  it('zooms by 1/0.9 per wheel notch up and 0.9 per notch down, as RAFCON', () => {
    expect(wheelFactor(-100)).toBeCloseTo(1 / 0.9);
    expect(wheelFactor(100)).toBeCloseTo(0.9);
  });

  it('pans by the dragged screen distance', () => {
    const cam = pan({ x: 0, y: 0, zoom: 4 }, 40, -20);
    expect(cam).toEqual({ x: -10, y: 5, zoom: 4 });
  });

  it('fits a rectangle into the view with a 4 % margin and centres it (focus)', () => {
    const cam = fitRect(100, 100, 50, 25, 1000, 500);
    expect(cam.zoom).toBeCloseTo(Math.min(920 / 50, 460 / 25));
    const c = toScreen(cam, { x: 125, y: 112.5 });
    expect(c.x).toBeCloseTo(500);
    expect(c.y).toBeCloseTo(250);
  });
});

describe('level of detail', () => {
  const l = computeLayout(hier('R', meta([0, 0], [100, 100]), [hier('A', meta([10, 10], [40, 40]), [exec('B', meta([10, 10], [10, 10]))])]));
  const a = l.byPath.get('R/A')!;
  const b = l.byPath.get('R/A/B')!;

  it('hides a state whose smaller side is below 5 px on screen; the root is always drawn', () => {
    expect(stateVisible(b, 0.6)).toBe(true);
    expect(stateVisible(b, 0.4)).toBe(false);
    expect(stateVisible(l.root, 0.0001)).toBe(true);
  });

  it('reveals deeper levels only when zooming in', () => {
    const zoom = 0.2;
    expect(stateVisible(a, zoom)).toBe(true);
    expect(stateVisible(b, zoom)).toBe(false);
    expect(stateVisible(b, zoom * 5)).toBe(true);
  });

  it('hides names below 10 px and ports below 4 px border width', () => {
    expect(nameVisible(a, 10 / Math.min(a.nameSize.x, a.nameSize.y) + 0.01)).toBe(true);
    expect(nameVisible(a, 10 / Math.min(a.nameSize.x, a.nameSize.y) - 0.01)).toBe(false);
    expect(portsVisible(a, 4 / a.bw + 0.01)).toBe(true);
    expect(portsVisible(a, 4 / a.bw - 0.01)).toBe(false);
  });
});

describe('data value boxes (rafcon-gui-layout.md 4.7)', () => {
  it('cut strings, lists and dicts longer than 7 characters and show numbers in full', async () => {
    const { shortValue } = await import('../src/canvas/renderer');
    expect(shortValue('hello world')).toBe('hello w...');
    expect(shortValue([1, 2, 3, 4, 5])).toBe('[1,2,3,...');
    expect(shortValue(123456789)).toBe('123456789');
    expect(shortValue(null)).toBe('None');
    expect(shortValue({ __jsonqualname__: '__builtin__.tuple', items: [1, 2] })).toBe('(1, 2)');
  });
});
