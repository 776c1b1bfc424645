// React host of the canvas editor: mounts the controller, shows the view-mode bar and the right-click menu (kept
// inside the window, closed by Escape or a click elsewhere).
import { useEffect, useLayoutEffect, useRef, useState } from 'react';
import type { Actions } from '../actions';
import type { Store } from '../model/store';
import { CanvasController, type MenuRequest } from './controller';

export function CanvasView({ store, actions }: { store: Store; actions: Actions }) {
  const ref = useRef<HTMLCanvasElement>(null);
  const ctl = useRef<CanvasController | null>(null);
  const [menu, setMenu] = useState<MenuRequest | null>(null);
  useEffect(() => {
    const c = new CanvasController(ref.current!, store, actions);
    c.onMenu = setMenu;
    ctl.current = c;
    (window as any).__rafconCanvas = c;
    return () => c.dispose();
  }, [store, actions]);
  const menuRef = useRef<HTMLDivElement>(null);
  const [menuAt, setMenuAt] = useState<{ left: number; top: number } | null>(null);
  // the menu opens at the pointer, moved up and left as far as it must to stay inside the window
  useLayoutEffect(() => {
    const el = menuRef.current;
    const canvas = ref.current;
    if (!menu || !el || !canvas) return setMenuAt(null);
    const r = canvas.getBoundingClientRect();
    const pos = menuPosition(r.left + menu.x, r.top + menu.y, el.offsetWidth, el.offsetHeight, window.innerWidth, window.innerHeight);
    setMenuAt((p) => (p && p.left === pos.left && p.top === pos.top ? p : pos));
  }, [menu]);
  useEffect(() => {
    if (!menu) return;
    const key = (e: KeyboardEvent) => {
      if (e.key === 'Escape') {
        e.stopPropagation();
        setMenu(null);
      }
    };
    const down = (e: PointerEvent) => {
      if (!menuRef.current?.contains(e.target as Node)) setMenu(null);
    };
    window.addEventListener('keydown', key, true);
    window.addEventListener('pointerdown', down, true);
    return () => {
      window.removeEventListener('keydown', key, true);
      window.removeEventListener('pointerdown', down, true);
    };
  }, [menu]);
  const m = store.machine;
  const hit = menu?.hit;
  const node = hit?.type === 'state' ? hit.node : null;
  const item = (label: string, f: () => void, enabled = true) => (
    <button
      key={label}
      disabled={!enabled}
      onClick={() => {
        setMenu(null);
        f();
      }}
    >
      {label}
    </button>
  );
  const bp = node ? m?.breakpoints.find((b) => b.path === node.path) : undefined;
  const isBp = !!bp;
  const at = menu?.world ?? null;
  return (
    <div className="canvaswrap" onContextMenu={(e) => e.preventDefault()}>
      <canvas ref={ref} tabIndex={0} data-testid="editor-canvas" />
      {!m && <div className="empty">No state machine open. Use “New” or “Open”.</div>}
      {menu && (
        <div
          className="menu"
          ref={menuRef}
          style={{ position: 'fixed', left: menuAt?.left ?? 0, top: menuAt?.top ?? 0, maxHeight: window.innerHeight - 2 * MENU_MARGIN, visibility: menuAt ? 'visible' : 'hidden' }}
          data-testid="context-menu"
        >
          {item('Add execution state', () => actions.addState('execution', at, node?.container ? node : undefined))}
          {item('Add hierarchy state', () => actions.addState('hierarchy', at, node?.container ? node : undefined))}
          {item('Add preemptive concurrency state', () => actions.addState('preemptive_concurrency', at, node?.container ? node : undefined))}
          {item('Add barrier concurrency state', () => actions.addState('barrier_concurrency', at, node?.container ? node : undefined))}
          <hr />
          {item('Add outcome', () => actions.addOutcome(), !!node)}
          {item('Add input port', () => actions.addPort('input'), !!node)}
          {item('Add output port', () => actions.addPort('output'), !!node)}
          {item('Add scoped variable', () => actions.addPort('scoped'), !!node?.container)}
          <hr />
          {item('Copy', () => actions.copy(), !!node?.parent)}
          {item('Cut', () => actions.cut(), !!node?.parent)}
          {item('Paste', () => actions.paste(at))}
          {item('Delete', () => actions.deleteSelection(), hit?.type === 'conn' || !!node?.parent)}
          {item('Group', () => actions.group(), !!node?.parent)}
          {item('Ungroup', () => actions.ungroup(), !!node?.parent && node.container)}
          {item('Rename…', () => actions.renameSelected(), !!node)}
          {node?.state.kind.type === 'library' && item(node.showsContent ? 'Hide library content' : 'Show library content', () => actions.toggleLibraryContent(node))}
          <hr />
          {['execution', 'hierarchy', 'preemptive_concurrency', 'barrier_concurrency'].map((t) =>
            item(`Change type to ${t.replace('_', ' ')}`, () => actions.changeType(t), !!node && node.state.kind.type !== t && node.state.kind.type !== 'library' && node.state.kind.type !== 'decider'),
          )}
          <hr />
          {item(isBp ? 'Remove breakpoint' : 'Set breakpoint', () => actions.toggleBreakpoint(node!.path), !!node)}
          {isBp && item(bp!.enabled === false ? 'Enable breakpoint' : 'Disable breakpoint', () => actions.enableBreakpoint(node!.path, bp!.enabled === false))}
          {item('Run to here', () => actions.exec('run_to', true), !!node)}
          {item('Run only this state', () => actions.exec('run_only', true), !!node)}
          {item('Start from here', () => actions.exec('start', true), !!node)}
          {item('Focus', () => node && actions.canvas?.focus(node.path), !!node)}
        </div>
      )}
    </div>
  );
}

/** Space kept between a menu and the window's edges (CSS px). */
const MENU_MARGIN = 4;

/** Where a menu of w×h opened at the pointer (x, y) goes so that all of it lies inside a window of vw×vh. */
export function menuPosition(x: number, y: number, w: number, h: number, vw: number, vh: number): { left: number; top: number } {
  const clamp = (p: number, size: number, room: number) => Math.max(MENU_MARGIN, Math.min(p, room - size - MENU_MARGIN));
  return { left: clamp(x, w, vw), top: clamp(y, h, vh) };
}
