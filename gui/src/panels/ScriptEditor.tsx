// The script.py source in CodeMirror 6 with Python highlighting; saved through the server (set_script).
import { python } from '@codemirror/lang-python';
import { EditorView, basicSetup } from 'codemirror';
import { keymap } from '@codemirror/view';
import { useEffect, useRef, useState } from 'react';

export interface ScriptEditorProps {
  /** the server's current text */
  text: string;
  onSave(text: string): Promise<boolean>;
  readOnly?: boolean;
}

export default function ScriptEditor({ text, onSave }: ScriptEditorProps) {
  const host = useRef<HTMLDivElement>(null);
  const view = useRef<EditorView | null>(null);
  const base = useRef(text);
  const [dirty, setDirty] = useState(false);
  const save = async () => {
    const v = view.current;
    if (!v) return;
    const t = v.state.doc.toString();
    if (await onSave(t)) {
      base.current = t;
      setDirty(false);
    }
  };
  const saveRef = useRef(save);
  saveRef.current = save;
  useEffect(() => {
    const v = new EditorView({
      doc: text,
      parent: host.current!,
      extensions: [
        basicSetup,
        python(),
        EditorView.theme({ '&': { height: '100%' }, '.cm-scroller': { fontFamily: 'DejaVu Sans Mono, monospace', fontSize: '12px' } }, { dark: true }),
        keymap.of([{ key: 'Mod-Enter', run: () => (saveRef.current(), true) }]),
        EditorView.updateListener.of((u) => {
          if (u.docChanged) setDirty(u.state.doc.toString() !== base.current);
        }),
      ],
    });
    view.current = v;
    return () => v.destroy();
  }, []);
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
  return (
    <div className="script">
      <div className="row">
        <b>script.py</b>
        <button onClick={save} disabled={!dirty} data-testid="script-save" title="save the script (Ctrl-Enter)">
          save script
        </button>
        {dirty && <span className="dirty">modified</span>}
        {text !== base.current && dirty && <span className="warn">changed on the server meanwhile</span>}
      </div>
      <div className="cmhost" ref={host} data-testid="script-editor" />
    </div>
  );
}
