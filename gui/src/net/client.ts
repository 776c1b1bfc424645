// WebSocket client of the rafcon-rs protocol: hello with last_seq, commands with replies, reconnect, liveness pings.
import type * as P from './protocol';

/** A command's name, and the fields the command has besides `cmd` (docs/protocol.md section 6). */
export type CommandName = P.Command['cmd'];
export type CommandFields<C extends CommandName> = Omit<Extract<P.Command, { cmd: C }>, 'cmd'>;

/** The `result` of each command's successful reply, by command. */
export type CommandResults = P.CommandResults;

export type LinkStatus = 'connecting' | 'connected' | 'reconnecting' | 'unauthorized';

/** An error reply's `error`, or one the client makes itself (`disconnected`, `timeout`). */
export interface CommandError {
  code: P.ErrorCode | 'disconnected' | 'timeout' | 'error';
  message: string;
  diagnostics?: P.Diagnostic[] | null;
}

export class ProtocolError extends Error {
  code: CommandError['code'];
  diagnostics?: P.Diagnostic[] | null;
  constructor(e: CommandError) {
    super(e.message);
    this.code = e.code;
    this.diagnostics = e.diagnostics;
  }
}

export interface ClientHandlers {
  onStatus(s: LinkStatus, info: { attempt: number; role?: string; user?: string }): void;
  /** snapshot or event or lagged */
  onMessage(msg: Exclude<P.ServerMessage, { type: 'reply' }>): void;
}

interface Pending {
  resolve: (v: P.CommandResult) => void;
  reject: (e: Error) => void;
  timer: ReturnType<typeof setTimeout>;
}

export function wsUrlFromPage(loc: Location): string {
  const token = new URLSearchParams(loc.search).get('token') ?? '';
  const proto = loc.protocol === 'https:' ? 'wss:' : 'ws:';
  const ws = new URLSearchParams(loc.search).get('ws');
  if (ws) return `${ws}${ws.includes('?') ? '&' : '?'}token=${encodeURIComponent(token)}`;
  return `${proto}//${loc.host}/ws?token=${encodeURIComponent(token)}`;
}

/** What the client uses of a WebSocket. */
export interface SocketLike {
  readyState: number;
  onopen: (() => void) | null;
  onmessage: ((ev: { data: unknown }) => void) | null;
  onclose: (() => void) | null;
  onerror: (() => void) | null;
  send(data: string): void;
  close(): void;
}

export class Client {
  private ws: SocketLike | null = null;
  private nextId = 1;
  private pending = new Map<number, Pending>();
  private attempt = 0;
  private pingTimer: ReturnType<typeof setInterval> | null = null;
  private lastHeard = 0;
  private closed = false;
  lastSeq: number | null = null;
  role: string | undefined;
  /** the session's user, as the server names it (hello's reply): whose edits this client undoes */
  user: string | undefined;
  status: LinkStatus = 'connecting';

  constructor(
    private url: string,
    private h: ClientHandlers,
    private clientName = 'rafcon-rs gui',
    /** makes the socket (a WebSocket, or one that batches messages in a worker) */
    private socket: (url: string) => SocketLike = (u) => new WebSocket(u) as unknown as SocketLike,
  ) {}

  /** The name this client gives itself in hello (the server names it in the edits it makes). */
  get name(): string {
    return this.clientName;
  }

  start() {
    this.closed = false;
    this.open();
  }

  stop() {
    this.closed = true;
    this.ws?.close();
    if (this.pingTimer) clearInterval(this.pingTimer);
  }

  /** Drops the link as if the network failed (used by the tests of the connection indicator). */
  dropLink() {
    this.ws?.close();
  }

  private setStatus(s: LinkStatus) {
    this.status = s;
    this.h.onStatus(s, { attempt: this.attempt, role: this.role, user: this.user });
  }

  private open() {
    this.setStatus(this.attempt === 0 && this.lastSeq === null ? 'connecting' : 'reconnecting');
    let ws: SocketLike;
    try {
      ws = this.socket(this.url);
    } catch {
      this.scheduleReconnect();
      return;
    }
    this.ws = ws;
    let helloDone = false;
    ws.onopen = () => {
      this.lastHeard = Date.now();
      const id = this.nextId++;
      this.sendRaw({ id, cmd: 'hello', protocol: 1, last_seq: this.lastSeq, client: this.clientName });
      this.pending.set(id, {
        resolve: (r) => {
          helloDone = true;
          this.role = (r as P.Welcome).role;
          this.user = (r as P.Welcome).user;
          this.attempt = 0;
          this.setStatus('connected');
        },
        reject: (e) => {
          if ((e as ProtocolError).code === 'forbidden') this.setStatus('unauthorized');
          ws.close();
        },
        timer: setTimeout(() => ws.close(), 15000),
      });
    };
    ws.onmessage = (ev) => {
      this.lastHeard = Date.now();
      let msg: P.ServerMessage;
      try {
        msg = JSON.parse(ev.data as string) as P.ServerMessage;
      } catch {
        return;
      }
      if (msg.type === 'reply') {
        const id = msg.id;
        const p = typeof id === 'number' ? this.pending.get(id) : undefined;
        if (!p) return;
        this.pending.delete(id as number);
        clearTimeout(p.timer);
        if (msg.ok) p.resolve(msg.result ?? {});
        else p.reject(new ProtocolError(msg.error ?? { code: 'error', message: 'unknown error' }));
        return;
      }
      if (msg.type === 'event' || msg.type === 'snapshot') this.lastSeq = msg.seq;
      this.h.onMessage(msg);
    };
    ws.onclose = () => {
      if (this.ws !== ws) return;
      this.ws = null;
      for (const [id, p] of this.pending) {
        clearTimeout(p.timer);
        p.reject(new ProtocolError({ code: 'disconnected', message: 'the connection to the server was lost' }));
        this.pending.delete(id);
      }
      if (this.pingTimer) clearInterval(this.pingTimer);
      this.pingTimer = null;
      if (!helloDone && this.status === 'unauthorized') return;
      if (!this.closed) this.scheduleReconnect();
    };
    ws.onerror = () => {};
    if (this.pingTimer) clearInterval(this.pingTimer);
    // A silent link (no reply to pings) counts as lost: close it so that the reconnect logic takes over.
    this.pingTimer = setInterval(() => {
      if (!this.ws || this.ws.readyState !== 1) return;
      if (Date.now() - this.lastHeard > 12000) {
        this.ws.close();
        return;
      }
      this.command('ping', {}, 10000).catch(() => {});
    }, 4000);
  }

  private scheduleReconnect() {
    this.attempt++;
    this.setStatus('reconnecting');
    const delay = Math.min(5000, 250 * Math.pow(2, Math.min(this.attempt - 1, 5)));
    setTimeout(() => {
      if (!this.closed) this.open();
    }, delay);
  }

  private sendRaw(o: unknown) {
    this.ws?.send(JSON.stringify(o));
  }

  /** Sends a command and resolves with its result (rejects with ProtocolError on an error reply). */
  command<C extends CommandName>(cmd: C, fields: CommandFields<C>, timeoutMs = 30000): Promise<CommandResults[C]> {
    if (!this.ws || this.ws.readyState !== 1 || this.status !== 'connected')
      return Promise.reject(new ProtocolError({ code: 'disconnected', message: 'not connected to the server' }));
    const id = this.nextId++;
    return new Promise<CommandResults[C]>((resolve, reject) => {
      const timer = setTimeout(() => {
        this.pending.delete(id);
        reject(new ProtocolError({ code: 'timeout', message: `no reply to ${cmd}` }));
      }, timeoutMs);
      this.pending.set(id, { resolve: (r) => resolve(r as CommandResults[C]), reject, timer });
      this.sendRaw({ id, cmd, ...fields });
    });
  }
}
