// The replay bar over the canvas: steps through a finished run's history, the canvas showing each point of it.
import type { Store } from '../model/store';

export function ReplayBar({ store }: { store: Store }) {
  const r = store.replay;
  if (!r || r.machine !== store.current) return null;
  const it = r.items[r.index];
  const n = r.items.length;
  return (
    <div className="replaybar" data-testid="replay-bar">
      <b>replay of {r.label}</b>
      <button title="first item" onClick={() => store.replayTo(0)} disabled={r.index === 0}>
        |◀
      </button>
      <button title="previous item" data-testid="replay-prev" onClick={() => store.replayTo(r.index - 1)} disabled={r.index === 0}>
        ◀
      </button>
      <input
        type="range"
        min={0}
        max={n - 1}
        value={r.index}
        data-testid="replay-slider"
        onChange={(e) => store.replayTo(Number(e.target.value))}
      />
      <button title="next item" data-testid="replay-next" onClick={() => store.replayTo(r.index + 1)} disabled={r.index === n - 1}>
        ▶
      </button>
      <button title="last item" onClick={() => store.replayTo(n - 1)} disabled={r.index === n - 1}>
        ▶|
      </button>
      <span data-testid="replay-position">
        {r.index + 1} / {n}: {it.type === 'call' ? '→' : '←'} {it.name}
        {it.container ? ' (children)' : ''}
        {it.outcome ? ` [${it.outcome.name}]` : ''}
      </span>
      <button title="show the live execution again" data-testid="replay-end" onClick={() => store.endReplay()}>
        ✕ end replay
      </button>
    </div>
  );
}
