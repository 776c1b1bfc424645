// Web Worker holding the WebSocket: it passes the server's messages on in batches, at most one batch per frame
// (16 ms), so that a running machine's thousands of events a second do not starve the page's rendering.
let ws: WebSocket | null = null;
let queue: string[] = [];
let timer: ReturnType<typeof setTimeout> | null = null;
let lastFlush = 0;
const post = (m: unknown) => (self as unknown as Worker).postMessage(m);

function flush() {
  timer = null;
  lastFlush = performance.now();
  if (!queue.length) return;
  post({ type: 'messages', data: queue });
  queue = [];
}

self.onmessage = (ev: MessageEvent) => {
  const m = ev.data as { type: string; url?: string; data?: string };
  if (m.type === 'open') {
    const s = new WebSocket(m.url!);
    ws = s;
    s.onopen = () => post({ type: 'open' });
    s.onmessage = (e) => {
      queue.push(e.data as string);
      if (!timer) timer = setTimeout(flush, Math.max(0, 16 - (performance.now() - lastFlush)));
    };
    s.onclose = () => {
      if (timer) clearTimeout(timer);
      flush();
      post({ type: 'close' });
    };
    s.onerror = () => post({ type: 'error' });
  } else if (m.type === 'send') ws?.send(m.data!);
  else if (m.type === 'close') ws?.close();
};
