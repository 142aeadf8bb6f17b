// The avspeech protocol's transport in the browser (docs/protocol.md): one canonical-JSON
// Envelope per WebSocket text message, the same messages as on TCP. A Socket only moves them:
// each message that arrives is handed on with its receive stamp, taken before anything else,
// and it reconnects with exponential backoff and jitter when the server goes away. What the
// messages say is the display engine's (engine.js, the C++ engine compiled to WebAssembly)
// or, on the control page, control.js's.

// The WebSocket endpoint of the server that served this page.
export function endpointUrl() {
  const scheme = location.protocol === "https:" ? "wss:" : "ws:";
  return `${scheme}//${location.host}/ws`;
}

// This page's steady clock in integer nanoseconds (performance.now(): monotonic, and to the
// microsecond or better when the page is cross-origin isolated, as avspeechd serves it).
export function nowNs() {
  return BigInt(Math.round(performance.now() * 1e6));
}

export class Socket {
  // handlers: onOpen(), onMessage(text, receivedNs), onClose(), onState(text, connected).
  // now: this page's clock in BigInt nanoseconds (a worker passes the page's, not its own).
  constructor({ url = endpointUrl(), handlers = {}, now = nowNs }) {
    Object.assign(this, { url, handlers, now });
    this.firstRetryMs = 250;
    this.maxRetryMs = 5000;
    this.jitter = 0.2;  // each wait is the backoff times a random factor in [0.8, 1.2]
    this.retryMs = this.firstRetryMs;
    this.socket = null;
    this.stopped = false;
  }

  connect() {
    this.stopped = false;
    const socket = new WebSocket(this.url);
    this.socket = socket;
    this.state("connecting to " + this.url, false);
    socket.onopen = () => { if (this.handlers.onOpen) this.handlers.onOpen(); };
    socket.onmessage = (event) => {
      const receivedNs = this.now();  // t4 for a clock reply: before anything else
      if (typeof event.data === "string" && this.handlers.onMessage) this.handlers.onMessage(event.data, receivedNs);
    };
    socket.onclose = (event) => {
      if (socket !== this.socket) return;
      if (this.handlers.onClose) this.handlers.onClose();
      if (this.stopped) return;
      const wait = Math.round(this.retryMs * (1 - this.jitter + 2 * this.jitter * Math.random()));
      this.retryMs = Math.min(this.retryMs * 2, this.maxRetryMs);
      this.state(`disconnected (${event.code || "no answer"}); retrying in ${wait} ms`, false);
      this.retryTimer = setTimeout(() => this.connect(), wait);
    };
  }

  // A welcome came: the next loss waits the first backoff again.
  connected(text) {
    this.retryMs = this.firstRetryMs;
    this.state(text, true);
  }

  // For good (a refusal that retrying cannot change, or the page is done with it).
  close() {
    this.stopped = true;
    clearTimeout(this.retryTimer);
    if (this.socket) this.socket.close();
  }

  send(text) {
    if (this.socket && this.socket.readyState === WebSocket.OPEN) this.socket.send(text);
  }

  state(text, connected) {
    if (this.handlers.onState) this.handlers.onState(text, connected);
  }
}
