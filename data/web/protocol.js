// The avspeech protocol over a WebSocket (docs/protocol.md): one canonical-JSON Envelope per
// text message, the same messages as on TCP. A Connection says hello, answers requests by
// id, and reconnects with exponential backoff and jitter when the server goes away.

export const PROTOCOL_VERSION = 1;

// The WebSocket endpoint of the server that served this page.
export function endpointUrl() {
  const scheme = location.protocol === "https:" ? "wss:" : "ws:";
  return `${scheme}//${location.host}/ws`;
}

export class Connection {
  // role: "ROLE_DISPLAY" or "ROLE_CONTROL"; handlers: onWelcome(welcome), onMessage(envelope,
  // receivedNs), onState(text, connected), onRefused(error) -> true to stop retrying.
  // now: this page's clock in BigInt nanoseconds (a worker passes the page's, not its own).
  constructor({ url = endpointUrl(), role, name, token = "", handlers = {}, now = nowNs }) {
    Object.assign(this, { url, role, name, token, handlers, now });
    this.firstRetryMs = 250;
    this.maxRetryMs = 5000;
    this.retryMs = this.firstRetryMs;
    this.nextId = 1;
    this.pending = new Map();  // request id -> {resolve, reject}
    this.socket = null;
    this.welcomed = false;
    this.stopped = false;
  }

  connect() {
    this.stopped = false;
    this.welcomed = false;
    const socket = new WebSocket(this.url);
    this.socket = socket;
    this.state("connecting to " + this.url, false);
    socket.onopen = () => {
      this.send({ hello: { protocolVersion: PROTOCOL_VERSION, role: this.role, clientName: this.name,
                           token: this.token } });
      if (this.handlers.onOpen) this.handlers.onOpen();
    };
    socket.onmessage = (event) => {
      const receivedNs = this.now();  // t4 for a clock reply: before anything else
      let envelope;
      try {
        envelope = JSON.parse(event.data);
      } catch (e) {
        console.warn("avspeech: not JSON from the server", e);
        return;
      }
      this.dispatch(envelope, receivedNs);
    };
    socket.onclose = (event) => {
      if (socket !== this.socket) return;
      this.failAll("connection closed");
      if (this.handlers.onClose) this.handlers.onClose();
      if (this.stopped) return;
      const wait = Math.round(this.retryMs * (0.8 + 0.4 * Math.random()));
      this.retryMs = Math.min(this.retryMs * 2, this.maxRetryMs);
      this.state(`disconnected (${event.code || "no answer"}); retrying in ${wait} ms`, false);
      this.retryTimer = setTimeout(() => this.connect(), wait);
    };
  }

  close() {
    this.stopped = true;
    clearTimeout(this.retryTimer);
    if (this.socket) this.socket.close();
  }

  dispatch(envelope, receivedNs) {
    if (envelope.welcome) {
      this.welcomed = true;
      this.retryMs = this.firstRetryMs;
      this.state("connected to " + (envelope.welcome.serverName || "avspeechd"), true);
      if (this.handlers.onWelcome) this.handlers.onWelcome(envelope.welcome);
      return;
    }
    if (envelope.error && !this.welcomed) {
      this.state("refused: " + envelope.error.message, false);
      if (this.handlers.onRefused && this.handlers.onRefused(envelope.error)) this.stopped = true;
      return;
    }
    const answer = envelope.result || envelope.error;
    const id = answer && answer.requestId;
    if (id && this.pending.has(id)) {
      const { resolve, reject } = this.pending.get(id);
      this.pending.delete(id);
      if (envelope.result) resolve(envelope.result);
      else reject(new Error(envelope.error.message || envelope.error.code));
      return;
    }
    if (this.handlers.onMessage) this.handlers.onMessage(envelope, receivedNs);
  }

  send(envelope) {
    if (this.socket && this.socket.readyState === WebSocket.OPEN) this.socket.send(JSON.stringify(envelope));
  }

  // Sends a request (e.g. {speak: {text: "Hi"}}); resolves with its Result, rejects with its Error.
  request(action) {
    const id = String(this.nextId++);
    return new Promise((resolve, reject) => {
      if (!this.welcomed) return reject(new Error("not connected"));
      this.pending.set(id, { resolve, reject });
      this.send({ request: { id, ...action } });
    });
  }

  failAll(why) {
    for (const { reject } of this.pending.values()) reject(new Error(why));
    this.pending.clear();
  }

  state(text, connected) {
    if (this.handlers.onState) this.handlers.onState(text, connected);
  }
}

// This page's steady clock in integer nanoseconds (performance.now(): monotonic, and to the
// microsecond or better when the page is cross-origin isolated, as avspeechd serves it).
export function nowNs() {
  return BigInt(Math.round(performance.now() * 1e6));
}
