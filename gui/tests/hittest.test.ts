// Specification of what a click on the canvas hits: ports, connections (drawn order), states, resize corners.
import { describe, expect, it } from 'vitest';
import { containerAt, cornerAt, hitTest } from '../src/model/hittest';
import { computeLayout } from '../src/model/layout';
import { bottles, exec, hier, meta, port } from './helpers';

describe('hitTest', () => {
  const l = computeLayout(bottles());
  const zoom = 6;

  it('finds the deepest state under the point', () => {
    const h = hitTest(l, { x: 30, y: 60 }, zoom);
    expect(h.type === 'state' && h.node.path).toBe('GLSUJY/PXTKIH');
    const r = hitTest(l, { x: 100, y: 20 }, zoom);
    expect(r.type === 'state' && r.node.path).toBe('GLSUJY');
  });

  it('prefers a port near the point over the state it belongs to', () => {
    const out = l.byPath.get('GLSUJY/PXTKIH')!.portByKey.get('outcome0')!;
    const h = hitTest(l, { x: out.x, y: out.y + 0.1 }, zoom);
    expect(h.type === 'port' && h.port.key).toBe('outcome0');
  });

  it('hits a transition between its end points', () => {
    const h = hitTest(l, { x: 52.8, y: 44.36 }, zoom);
    expect(h.type === 'conn' && h.conn.key).toBe('transition2');
  });

  it('ignores ports that are too small to be drawn', () => {
    const out = l.byPath.get('GLSUJY/PXTKIH')!.portByKey.get('outcome0')!;
    const h = hitTest(l, { x: out.x, y: out.y }, 0.5);
    expect(h.type).not.toBe('port');
  });

  it('does not hit data flows hidden by the view mode', () => {
    const s = hier('R', meta([0, 0], [200, 100]), [exec('A', meta([20, 20], [40, 40]), { outputs: [port(1, 'y')] })], { outputs: [port(4, 'out')], flows: [['A', 1, 'R', 4]] });
    const lay = computeLayout(s);
    const c = lay.root.conns[0];
    const mid = { x: (c.points[1].x + c.points[2].x) / 2, y: (c.points[1].y + c.points[2].y) / 2 };
    expect(hitTest(lay, mid, 5).type).toBe('conn');
    expect(hitTest(lay, mid, 5, { showDataFlows: false }).type).toBe('state');
  });
});

describe('drop targets and handles', () => {
  const l = computeLayout(bottles());
  it('drops into the deepest container under the point', () => {
    expect(containerAt(l, { x: 30, y: 60 }, 6)!.path).toBe('GLSUJY');
  });
  it('finds the resize corner of a state', () => {
    const n = l.byPath.get('GLSUJY/PXTKIH')!;
    expect(cornerAt(n, { x: n.x + n.w, y: n.y + n.h }, 6)).toBe('se');
    expect(cornerAt(n, { x: n.x, y: n.y }, 6)).toBe('nw');
    expect(cornerAt(n, { x: n.x + n.w / 2, y: n.y + n.h / 2 }, 6)).toBeNull();
  });
});
