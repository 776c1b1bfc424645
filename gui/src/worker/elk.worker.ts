// Web Worker that lays out a machine with ELK (layered), container by container, bottom-up; loaded lazily.
import { applyFrames, patchesToArray, treePorts, type LayoutTree, type Placement } from '../model/autolayout';
import type { MetaPatch, Pt } from '../model/meta';

interface ElkLike {
  layout(g: any): Promise<any>;
}

let elk: ElkLike | null = null;

async function getElk(): Promise<ElkLike> {
  if (!elk) {
    const mod: any = await import('elkjs/lib/elk.bundled.js');
    const ELK = mod.default ?? mod;
    elk = new ELK() as ElkLike;
  }
  return elk;
}

/** Lays out every container's children with ELK's layered algorithm (left to right, along the transitions). */
async function layoutAll(tree: LayoutTree): Promise<Map<string, MetaPatch>> {
  const e = await getElk();
  // ELK is asynchronous but applyFrames is synchronous: first compute the child placements bottom-up.
  const placements = new Map<string, Placement>();
  const sizeOf = async (t: LayoutTree): Promise<void> => {
    if (!t.children.length) return;
    for (const c of t.children) await sizeOf(c);
    // sizes of the children are needed: compute them with a dry run of the frames below
    const graph = {
      id: 'root',
      layoutOptions: {
        'elk.algorithm': 'layered',
        'elk.direction': 'RIGHT',
        'elk.spacing.nodeNode': '24',
        'elk.layered.spacing.nodeNodeBetweenLayers': '36',
        'elk.padding': '[top=0,left=0,bottom=0,right=0]',
        'elk.aspectRatio': '1.6',
        // children come in execution order: loops are broken against it, so the flow reads left to right
        'elk.layered.cycleBreaking.strategy': 'MODEL_ORDER',
        'elk.layered.considerModelOrder.strategy': 'NODES_AND_EDGES',
        'elk.layered.wrapping.strategy': t.children.length > 3 ? 'SINGLE_EDGE' : 'OFF',
      },
      // ports at RAFCON's default positions, so that the routes end where the connections are drawn
      children: t.children.map((c, i) => ({
        id: `n${i}`,
        width: c.w,
        height: c.h,
        layoutOptions: { 'elk.portConstraints': 'FIXED_POS' },
        ports: treePorts(c).map((p) => ({ id: `n${i}.${p.key}`, x: p.x, y: p.y, width: 0, height: 0, layoutOptions: { 'elk.port.side': p.side } })),
      })),
      edges: t.edges.map(([a, b], i) => ({ id: `e${i}`, sources: [`n${a}.outcome${t.edgeInfo?.[i]?.outcome ?? 0}`], targets: [`n${b}.income`] })),
    };
    const res = await e.layout(graph);
    const positions: Pt[] = res.children.map((c: any) => ({ x: c.x ?? 0, y: c.y ?? 0 }));
    // the bounding box of the children and of the routes between them
    const bendsAll: Pt[] = (res.edges ?? []).flatMap((e: any) => e.sections?.[0]?.bendPoints ?? []);
    const minX = Math.min(...positions.map((p) => p.x), ...bendsAll.map((p) => p.x));
    const minY = Math.min(...positions.map((p) => p.y), ...bendsAll.map((p) => p.y));
    let cw = 0, ch = 0;
    positions.forEach((p, i) => {
      p.x -= minX;
      p.y -= minY;
      cw = Math.max(cw, p.x + t.children[i].w);
      ch = Math.max(ch, p.y + t.children[i].h);
    });
    for (const b of bendsAll) {
      cw = Math.max(cw, b.x - minX);
      ch = Math.max(ch, b.y - minY);
    }
    const waypoints: Record<string, Pt[]> = {};
    for (const e of res.edges ?? []) {
      const info = t.edgeInfo?.[Number(String(e.id).slice(1))];
      const bends = e.sections?.[0]?.bendPoints ?? [];
      if (info && bends.length) waypoints[`transition${info.id}`] = bends.map((p: Pt) => ({ x: p.x - minX, y: p.y - minY }));
    }
    placements.set(t.path, { positions, cw, ch, waypoints });
    // give this container its size now so that its parent's ELK run sees it
    const out = new Map<string, MetaPatch>();
    const copy: LayoutTree = { ...t, children: t.children.map((c) => ({ ...c, children: [] })) };
    applyFrames(copy, () => placements.get(t.path)!, out);
    t.w = copy.w;
    t.h = copy.h;
  };
  await sizeOf(tree);
  const out = new Map<string, MetaPatch>();
  applyFrames(tree, (t) => placements.get(t.path)!, out);
  out.set(tree.path, { ...(out.get(tree.path) ?? {}), relPos: { x: 0, y: 0 } });
  return out;
}

self.onmessage = async (ev: MessageEvent) => {
  const { id, tree } = ev.data as { id: number; tree: LayoutTree };
  try {
    const t0 = performance.now();
    const m = await layoutAll(tree);
    (self as any).postMessage({ id, patches: patchesToArray(m), ms: performance.now() - t0 });
  } catch (err) {
    (self as any).postMessage({ id, error: String(err) });
  }
};
