// A WebSocket whose messages arrive in batches from a Web Worker (src/worker/socket.worker.ts): the page gets one task
// per frame instead of one per event. It offers what the client uses of the WebSocket interface.
export class BatchedSocket {
  static readonly OPEN = 1;
  readyState = 0;
  onopen: (() => void) | null = null;
  onmessage: ((ev: { data: unknown }) => void) | null = null;
  onclose: (() => void) | null = null;
  onerror: (() => void) | null = null;
  private worker: Worker;

  constructor(url: string) {
    this.worker = new Worker(new URL('../worker/socket.worker.ts', import.meta.url), { type: 'module' });
    this.worker.onmessage = (ev) => {
      const m = ev.data as { type: string; data?: string[] };
      if (m.type === 'open') {
        this.readyState = 1;
        this.onopen?.();
      } else if (m.type === 'messages') for (const d of m.data!) this.onmessage?.({ data: d });
      else if (m.type === 'close') {
        this.readyState = 3;
        this.worker.terminate();
        this.onclose?.();
      } else if (m.type === 'error') this.onerror?.();
    };
    this.worker.postMessage({ type: 'open', url });
  }

  send(data: string) {
    this.worker.postMessage({ type: 'send', data });
  }

  close() {
    if (this.readyState >= 2) return;
    this.readyState = 2;
    this.worker.postMessage({ type: 'close' });
  }
}
