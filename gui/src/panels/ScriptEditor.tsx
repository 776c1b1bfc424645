// The script.py source in CodeMirror 6 with Python highlighting, indented by 4 spaces; saved through the server
// (set_script). It can take the whole window. A save after someone else changed the script on the server meanwhile
// is not written over theirs: the editor shows both texts and lets the user choose.
import { indentWithTab } from '@codemirror/commands';
import { python } from '@codemirror/lang-python';
import { indentUnit } from '@codemirror/language';
import { EditorState, type Extension } from '@codemirror/state';
import { EditorView, basicSetup } from 'codemirror';
import { keymap } from '@codemirror/view';
import { useEffect, useRef, useState } from 'react';

export interface ScriptEditorProps {
  /** the script shown (machine and state path): another one starts a fresh document (and undo history) */
  docKey: string;
  /** the server's current text */
  text: string;
  onSave(text: string): Promise<boolean>;
  readOnly?: boolean;
}

/** What a save does, given the text the editing began from, the server's text now and the user's text. */
export function saveDecision(base: string, server: string, mine: string): 'save' | 'nothing' | 'conflict' {
  if (mine === server) return 'nothing';
  if (server === base) return 'save';
  return 'conflict';
}

export default function ScriptEditor({ docKey, text, onSave }: ScriptEditorProps) {
  const host = useRef<HTMLDivElement>(null);
  const view = useRef<EditorView | null>(null);
  /** the server's text the user's editing began from */
  const base = useRef(text);
  const [dirty, setDirty] = useState(false);
  const [max, setMax] = useState(false);
  const [conflict, setConflict] = useState<{ theirs: string; mine: string } | null>(null);
  const textRef = useRef(text);
  textRef.current = text;
  const write = async (t: string) => {
    if (await onSave(t)) {
      base.current = t;
      setDirty(view.current ? view.current.state.doc.toString() !== t : false);
      setConflict(null);
    }
  };
  const save = async () => {
    const v = view.current;
    if (!v) return;
    const mine = v.state.doc.toString();
    const d = saveDecision(base.current, textRef.current, mine);
    if (d === 'conflict') return setConflict({ theirs: textRef.current, mine });
    if (d === 'nothing') {
      base.current = mine;
      return setDirty(false);
    }
    await write(mine);
  };
  const saveRef = useRef(save);
  saveRef.current = save;
  const extensions = useRef<Extension[]>([]);
  useEffect(() => {
    extensions.current = [
      basicSetup,
      python(),
      // Python is indented by 4 spaces (PEP 8, and RAFCON's script editor); Tab indents the selection
      indentUnit.of('    '),
      EditorState.tabSize.of(4),
      keymap.of([indentWithTab]),
      EditorView.theme({ '&': { height: '100%' }, '.cm-scroller': { fontFamily: 'DejaVu Sans Mono, monospace', fontSize: '12px' } }, { dark: true }),
      keymap.of([{ key: 'Mod-Enter', run: () => (saveRef.current(), true) }]),
      EditorView.updateListener.of((u) => {
        if (u.docChanged) setDirty(u.state.doc.toString() !== base.current);
      }),
    ];
    const v = new EditorView({ doc: text, parent: host.current!, extensions: extensions.current });
    view.current = v;
    shown.current = docKey;
    return () => v.destroy();
  }, []);
  // one editor for every script (building it costs more than the rest of the state editor): another state's script
  // replaces the document
  const shown = useRef(docKey);
  useEffect(() => {
    const v = view.current;
    if (!v || shown.current === docKey) return;
    shown.current = docKey;
    base.current = text;
    v.setState(EditorState.create({ doc: text, extensions: extensions.current }));
    setDirty(false);
    setConflict(null);
  }, [docKey]);
  // take the server's text when it changes and nothing local is pending
  useEffect(() => {
    const v = view.current;
    if (!v) return;
    if (text !== base.current && !dirty) {
      base.current = text;
      v.dispatch({ changes: { from: 0, to: v.state.doc.length, insert: text } });
      setDirty(false);
    }
  }, [text, dirty]);
  useEffect(() => {
    if (!max) return;
    // Escape only leaves the whole-window view (it does not also clear the selection, as it does elsewhere)
    const key = (e: KeyboardEvent) => {
      if (e.key !== 'Escape' || conflict) return;
      e.stopPropagation();
      setMax(false);
    };
    window.addEventListener('keydown', key, true);
    return () => window.removeEventListener('keydown', key, true);
  }, [max, conflict]);
  const takeTheirs = () => {
    const v = view.current;
    if (!v || !conflict) return;
    base.current = textRef.current;
    v.dispatch({ changes: { from: 0, to: v.state.doc.length, insert: textRef.current } });
    setDirty(false);
    setConflict(null);
  };
  return (
    <div className={`script ${max ? 'max' : ''}`} data-testid="script">
      <div className="row">
        <b>script.py</b>
        <button onClick={save} disabled={!dirty} data-testid="script-save" title="save the script (Ctrl-Enter)">
          save script
        </button>
        <button onClick={() => setMax(!max)} data-testid="script-maximize" title={max ? 'back into the state editor (Escape)' : 'use the whole window'}>
          {max ? '⤡ restore' : '⤢ maximize'}
        </button>
        {dirty && <span className="dirty">modified</span>}
        {text !== base.current && dirty && !conflict && <span className="warn">changed on the server meanwhile</span>}
      </div>
      {conflict && (
        <div className="conflict" data-testid="script-conflict" role="alert">
          <div className="row">
            <span className="warn">Someone else saved this script after you began editing it.</span>
            <button onClick={() => write(conflict.mine)} data-testid="conflict-keep-mine" title="write your text over theirs">
              save mine over theirs
            </button>
            <button onClick={takeTheirs} data-testid="conflict-take-theirs" title="drop your changes and edit theirs">
              take theirs
            </button>
            <button onClick={() => setConflict(null)} data-testid="conflict-close" title="keep editing (your text stays unsaved)">
              keep editing
            </button>
          </div>
          <div className="both">
            <div>
              <div className="muted">theirs (on the server)</div>
              <pre data-testid="conflict-theirs">{conflict.theirs}</pre>
            </div>
            <div>
              <div className="muted">yours</div>
              <pre data-testid="conflict-mine">{conflict.mine}</pre>
            </div>
          </div>
        </div>
      )}
      <div className="cmhost" ref={host} data-testid="script-editor" />
    </div>
  );
}
