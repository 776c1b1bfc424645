// Specification of the WebSocket client: hello with last_seq, replies matched by id, reconnect after a lost link.
import { afterEach, beforeEach, describe, expect, it, vi } from 'vitest';
import { Client, ProtocolError, wsUrlFromPage } from '../src/net/client';

class FakeSocket {
  static OPEN = 1;
  static all: FakeSocket[] = [];
  readyState = 0;
  sent: any[] = [];
  onopen: (() => void) | null = null;
  onmessage: ((e: { data: string }) => void) | null = null;
  onclose: (() => void) | null = null;
  onerror: (() => void) | null = null;
  constructor(public url: string) {
    FakeSocket.all.push(this);
  }
  send(t: string) {
    this.sent.push(JSON.parse(t));
  }
  close() {
    this.readyState = 3;
    this.onclose?.();
  }
  open() {
    this.readyState = 1;
    this.onopen?.();
  }
  recv(m: unknown) {
    this.onmessage?.({ data: JSON.stringify(m) });
  }
  replyHello() {
    const h = this.sent.find((m) => m.cmd === 'hello');
    this.recv({ type: 'reply', id: h.id, ok: true, result: { protocol: 1, role: 'editor' } });
  }
}

beforeEach(() => {
  FakeSocket.all = [];
  vi.stubGlobal('WebSocket', FakeSocket);
  vi.useFakeTimers();
});
afterEach(() => {
  vi.useRealTimers();
  vi.unstubAllGlobals();
});

function client() {
  const statuses: string[] = [];
  const messages: any[] = [];
  const c = new Client('ws://h/ws?token=t', { onStatus: (s) => statuses.push(s), onMessage: (m) => messages.push(m) });
  c.start();
  return { c, statuses, messages };
}

describe('Client', () => {
  it('says hello first, with protocol 1 and no last_seq, and is connected after the reply', () => {
    const { c, statuses } = client();
    const ws = FakeSocket.all[0];
    ws.open();
    expect(ws.sent[0]).toMatchObject({ cmd: 'hello', protocol: 1, last_seq: null });
    ws.replyHello();
    expect(c.status).toBe('connected');
    expect(c.role).toBe('editor');
    expect(statuses.at(-1)).toBe('connected');
  });

  it('matches replies to commands by id and turns error replies into ProtocolErrors', async () => {
    const { c } = client();
    const ws = FakeSocket.all[0];
    ws.open();
    ws.replyHello();
    const ok = c.command('ping', {});
    const bad = c.command('edit', { machine_id: 'm1', edit: { op: 'remove_state', path: 'X' } });
    const [p, e] = ws.sent.slice(1);
    ws.recv({ type: 'reply', id: e.id, ok: false, error: { code: 'edit_refused', message: 'no' } });
    ws.recv({ type: 'reply', id: p.id, ok: true, result: { seq: 5 } });
    await expect(ok).resolves.toEqual({ seq: 5 });
    await expect(bad).rejects.toBeInstanceOf(ProtocolError);
    await expect(bad).rejects.toMatchObject({ code: 'edit_refused', message: 'no' });
  });

  it('passes snapshots and events on and remembers the last sequence number', () => {
    const { c, messages } = client();
    const ws = FakeSocket.all[0];
    ws.open();
    ws.replyHello();
    ws.recv({ type: 'snapshot', seq: 7, machines: [] });
    ws.recv({ type: 'event', seq: 8, event: { kind: 'log' } });
    expect(messages.map((m) => m.type)).toEqual(['snapshot', 'event']);
    expect(c.lastSeq).toBe(8);
  });

  it('reconnects by itself after the link is lost and resumes with last_seq', async () => {
    const { c, statuses } = client();
    const ws = FakeSocket.all[0];
    ws.open();
    ws.replyHello();
    ws.recv({ type: 'event', seq: 41, event: { kind: 'log' } });
    const pending = c.command('ping', {});
    ws.close();
    expect(statuses.at(-1)).toBe('reconnecting');
    await expect(pending).rejects.toMatchObject({ code: 'disconnected' });
    vi.advanceTimersByTime(300);
    const ws2 = FakeSocket.all[1];
    expect(ws2).toBeDefined();
    ws2.open();
    expect(ws2.sent[0]).toMatchObject({ cmd: 'hello', last_seq: 41 });
    ws2.replyHello();
    expect(c.status).toBe('connected');
  });

  it('treats a silent link as lost (no answer to pings for 12 s)', () => {
    const { statuses } = client();
    const ws = FakeSocket.all[0];
    ws.open();
    ws.replyHello();
    vi.advanceTimersByTime(16000);
    expect(ws.readyState).toBe(3);
    expect(statuses).toContain('reconnecting');
  });

  it('refuses commands while not connected', async () => {
    const { c } = client();
    await expect(c.command('ping', {})).rejects.toMatchObject({ code: 'disconnected' });
  });
});

describe('wsUrlFromPage', () => {
  it('connects to /ws on the page’s host with the token of the page URL', () => {
    expect(wsUrlFromPage({ protocol: 'http:', host: '127.0.0.1:8766', search: '?token=abc' } as Location)).toBe('ws://127.0.0.1:8766/ws?token=abc');
    expect(wsUrlFromPage({ protocol: 'https:', host: 'x', search: '?token=a%20b' } as Location)).toBe('wss://x/ws?token=a%20b');
  });
});
