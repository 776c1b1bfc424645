// The window layout as in RAFCON: toolbar and tabs on top, trees left, canvas centre, state editor right, logs below.
import { useEffect, useState } from 'react';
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

export function App({ store, actions }: { store: Store; actions: Actions }) {
  useStore(store, 250);
  const [left, setLeft] = useState<LeftTab>('tree');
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
  return (
    <div className="app">
      <Toolbar store={store} actions={actions} />
      <Tabs store={store} actions={actions} />
      <div className="main">
        <div className="left panel">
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
        </div>
        <div className="centre">
          <ReplayBar store={store} />
          <CanvasView store={store} actions={actions} />
        </div>
        <div className="right panel">
          <StateEditor store={store} actions={actions} />
        </div>
      </div>
      <div className="bottom panel">
        <LogView store={store} />
      </div>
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
    </div>
  );
}
