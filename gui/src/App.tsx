// The window layout as in RAFCON: toolbar and tabs on top, trees left, canvas centre, state editor right, logs below;
// the side panels and the log panel can be resized (drag their edge), folded and detached into windows of their own
// (`?panel=left|right|bottom`), and keep their sizes across reloads.
import { useEffect, useRef, useState, type PointerEvent as ReactPointerEvent } from 'react';
import type { Actions } from './actions';
import { CanvasView as CanvasViewPanel } from './canvas/CanvasView';
import { live, useStore } from './hooks';
import type { Store } from './model/store';
import { FileDialog } from './panels/FileDialog';
import { ExecutionHistory as ExecutionHistoryPanel } from './panels/ExecutionHistory';
import { GlobalVariables as GlobalVariablesPanel } from './panels/GlobalVariables';
import { LibraryManager as LibraryManagerPanel } from './panels/LibraryManager';
import { LogView as LogViewPanel } from './panels/LogView';
import { ModificationHistory as ModificationHistoryPanel } from './panels/ModificationHistory';
import { OperatorDialog } from './panels/OperatorDialog';
import { Problems as ProblemsPanel } from './panels/Problems';
import { ReplayBar as ReplayBarPanel } from './panels/ReplayBar';
import { StateEditor as StateEditorPanel } from './panels/StateEditor';
import { StateTree as StateTreePanel } from './panels/StateTree';
import { Tabs as TabsPanel } from './panels/Tabs';
import { Toolbar as ToolbarPanel } from './panels/Toolbar';
import { installShortcuts } from './shortcuts';

// each panel re-renders by itself; while a machine runs at most a few times a second (the canvas every frame)
const CanvasView = live(CanvasViewPanel, 250);
const ExecutionHistory = live(ExecutionHistoryPanel, 500);
const GlobalVariables = live(GlobalVariablesPanel, 250);
const LibraryManager = live(LibraryManagerPanel, 250);
const LogView = live(LogViewPanel, 500);
const ModificationHistory = live(ModificationHistoryPanel, 250);
const Problems = live(ProblemsPanel, 250);
const ReplayBar = live(ReplayBarPanel, 100);
const StateEditor = live(StateEditorPanel, 150);
const StateTree = live(StateTreePanel, 250);
const Tabs = live(TabsPanel, 250);
const Toolbar = live(ToolbarPanel, 100);

type LeftTab = 'tree' | 'libraries' | 'globals' | 'history' | 'execution' | 'problems';

/** Sizes (CSS px) and folding of the panels around the canvas. */
export interface PanelSizes {
  left: number;
  right: number;
  bottom: number;
  leftFolded: boolean;
  rightFolded: boolean;
  bottomFolded: boolean;
}

const PANELS_KEY = 'rafcon-rs.panels';
const DEFAULT_PANELS: PanelSizes = { left: 270, right: 330, bottom: 170, leftFolded: false, rightFolded: false, bottomFolded: false };
/** width or height of a folded panel: room for its unfold button */
const FOLDED = 22;
const MIN_PANEL = 120;

/** A panel's new size while its edge is dragged by `delta` px, kept between MIN_PANEL and most of the window. */
export function dragSize(start: number, delta: number, windowSize: number): number {
  return Math.round(Math.max(MIN_PANEL, Math.min(windowSize * 0.75, start + delta)));
}

function loadPanels(): PanelSizes {
  try {
    return { ...DEFAULT_PANELS, ...JSON.parse(localStorage.getItem(PANELS_KEY) ?? '{}') };
  } catch {
    return DEFAULT_PANELS;
  }
}

/** The bar between two panels: dragging it resizes the panel on its `side`. */
function Splitter({ side, sizes, set }: { side: 'left' | 'right' | 'bottom'; sizes: PanelSizes; set(p: PanelSizes): void }) {
  const drag = useRef<{ at: number; size: number } | null>(null);
  const folded = sizes[`${side}Folded`];
  const vertical = side !== 'bottom';
  const down = (e: ReactPointerEvent) => {
    if (folded) return;
    (e.target as HTMLElement).setPointerCapture(e.pointerId);
    drag.current = { at: vertical ? e.clientX : e.clientY, size: sizes[side] };
  };
  const move = (e: ReactPointerEvent) => {
    const d = drag.current;
    if (!d) return;
    const now = vertical ? e.clientX : e.clientY;
    // the left panel grows to the right, the right and bottom panels grow towards the canvas
    const delta = side === 'left' ? now - d.at : d.at - now;
    set({ ...sizes, [side]: dragSize(d.size, delta, vertical ? window.innerWidth : window.innerHeight) });
  };
  return (
    <div
      className={`splitter ${vertical ? 'v' : 'h'} ${folded ? 'off' : ''}`}
      data-testid={`split-${side}`}
      title={folded ? '' : 'drag to resize'}
      onPointerDown={down}
      onPointerMove={move}
      onPointerUp={() => (drag.current = null)}
    />
  );
}

function FoldButton({ side, sizes, set }: { side: 'left' | 'right' | 'bottom'; sizes: PanelSizes; set(p: PanelSizes): void }) {
  const k = `${side}Folded` as const;
  const folded = sizes[k];
  const icon = side === 'left' ? (folded ? '»' : '«') : side === 'right' ? (folded ? '«' : '»') : folded ? '︽' : '︾';
  return (
    <button className={`fold fold-${side}`} data-testid={`fold-${side}`} title={folded ? 'show the panel' : 'fold the panel'} onClick={() => set({ ...sizes, [k]: !folded })}>
      {icon}
    </button>
  );
}

export function App({ store, actions, detached = null }: { store: Store; actions: Actions; detached?: 'left' | 'right' | 'bottom' | null }) {
  useStore(store, 250);
  const [left, setLeft] = useState<LeftTab>('tree');
  const [sizes, setSizesState] = useState<PanelSizes>(loadPanels);
  const setSizes = (p: PanelSizes) => {
    setSizesState(p);
    localStorage.setItem(PANELS_KEY, JSON.stringify(p));
  };
  const lw = sizes.leftFolded ? FOLDED : sizes.left;
  const rw = sizes.rightFolded ? FOLDED : sizes.right;
  const bh = sizes.bottomFolded ? FOLDED : sizes.bottom;
  useEffect(() => installShortcuts(store, actions), [store, actions]);
  const tabs: [LeftTab, string][] = [
    ['tree', 'State machine'],
    ['libraries', 'Libraries'],
    ['globals', 'Global variables'],
    ['history', 'History'],
    ['execution', 'Execution'],
    ['problems', 'Problems'],
  ];
  const problems = store.machine?.problems ?? [];
  const errors = problems.filter((p) => p.severity === 'error').length;
  const leftBody = (
    <>
      <div className="paneltabs">
        {tabs.map(([k, label]) => (
          <button key={k} className={left === k ? 'on' : ''} data-tab={k} onClick={() => setLeft(k)}>
            {label}
            {k === 'problems' && problems.length > 0 && (
              <span className={`count ${errors ? 'error' : 'warning'}`} data-testid="problem-count">
                {problems.length}
              </span>
            )}
          </button>
        ))}
      </div>
      <div className="panelbody">
        {left === 'tree' && <StateTree store={store} actions={actions} />}
        {left === 'libraries' && <LibraryManager store={store} actions={actions} />}
        {left === 'globals' && <GlobalVariables store={store} />}
        {left === 'history' && <ModificationHistory store={store} actions={actions} />}
        {left === 'execution' && <ExecutionHistory store={store} actions={actions} />}
        {left === 'problems' && <Problems store={store} actions={actions} />}
      </div>
    </>
  );
  const rightBody = <StateEditor store={store} actions={actions} />;
  const bottomBody = <LogView store={store} />;
  const overlays = (
    <>
      {store.dialog && (
        <FileDialog
          key={store.dialog.mode + (store.dialog.start ?? '')}
          store={store}
          req={store.dialog}
          close={() => {
            store.dialog = null;
            store.changed();
          }}
        />
      )}
      {store.questions.length > 0 && <OperatorDialog key={store.questions[0].id} store={store} q={store.questions[0]} />}
      <div className="toasts">
        {store.toasts.map((t) => (
          <div key={t.id} className={`toast ${t.kind}`} role={t.kind === 'error' ? 'alert' : 'status'}>
            {t.text}
          </div>
        ))}
      </div>
    </>
  );
  // a panel detached into a window of its own: only that panel
  if (detached)
    return (
      <div className="app detached" data-testid={`detached-${detached}`}>
        <div className={`${detached} panel`}>{detached === 'left' ? leftBody : detached === 'right' ? rightBody : bottomBody}</div>
        {overlays}
      </div>
    );
  const detach = (side: 'left' | 'right' | 'bottom') => {
    const u = new URL(window.location.href);
    u.searchParams.set('panel', side);
    window.open(u.toString(), `rafcon-rs-${side}`, side === 'bottom' ? 'width=900,height=400' : 'width=480,height=800');
    setSizes({ ...sizes, [`${side}Folded`]: true });
  };
  const detachButton = (side: 'left' | 'right' | 'bottom') => (
    <button className={`detach detach-${side}`} data-testid={`detach-${side}`} title="detach the panel into a window of its own" onClick={() => detach(side)}>
      ⧉
    </button>
  );
  return (
    <div className="app" style={{ gridTemplateRows: `auto auto 1fr 5px ${bh}px` }}>
      <Toolbar store={store} actions={actions} />
      <Tabs store={store} actions={actions} />
      <div className="main" style={{ gridTemplateColumns: `${lw}px 5px 1fr 5px ${rw}px` }}>
        <div className={`left panel ${sizes.leftFolded ? 'folded' : ''}`} data-testid="panel-left">
          <FoldButton side="left" sizes={sizes} set={setSizes} />
          {detachButton('left')}
          {leftBody}
        </div>
        <Splitter side="left" sizes={sizes} set={setSizes} />
        <div className="centre">
          <ReplayBar store={store} />
          <CanvasView store={store} actions={actions} />
        </div>
        <Splitter side="right" sizes={sizes} set={setSizes} />
        <div className={`right panel ${sizes.rightFolded ? 'folded' : ''}`} data-testid="panel-right">
          <FoldButton side="right" sizes={sizes} set={setSizes} />
          {detachButton('right')}
          {rightBody}
        </div>
      </div>
      <Splitter side="bottom" sizes={sizes} set={setSizes} />
      <div className={`bottom panel ${sizes.bottomFolded ? 'folded' : ''}`} data-testid="panel-bottom">
        <FoldButton side="bottom" sizes={sizes} set={setSizes} />
        {detachButton('bottom')}
        {bottomBody}
      </div>
      {overlays}
    </div>
  );
}
