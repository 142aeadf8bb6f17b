// The display's connection in a worker of its own, so that the clock exchange is stamped as
// the messages arrive, not when the page's main thread is done drawing a frame: at
// 1920x1080 in software a frame can hold the main thread for tens of milliseconds, and a
// clock reply's t4 stamped after it would be that much late (measured: p99 sync error
// 9.8 ms with the connection on the main thread, docs/benchmarks.md). Times are given in
// the page's clock: this worker's performance.now() plus the difference of the two time
// origins.
//
// From the page: {start: {role, name, token, timeOriginMs}}, {send: envelope}, {clock: true}.
// To the page: {open}, {welcome}, {message, receivedNs}, {close}, {state, text}, {refused}.
import { Connection } from "./protocol.js";

let connection = null;
let originDeltaMs = 0;  // the page's clock minus this worker's

const pageNowNs = () => BigInt(Math.round((performance.now() + originDeltaMs) * 1e6));

self.onmessage = ({ data }) => {
  if (data.start) {
    originDeltaMs = performance.timeOrigin - data.start.timeOriginMs;
    connection = new Connection({
      url: data.start.url,
      role: data.start.role,
      name: data.start.name,
      token: data.start.token,
      now: pageNowNs,
      handlers: {
        onOpen: () => self.postMessage({ open: true }),
        onWelcome: (welcome) => self.postMessage({ welcome }),
        onMessage: (message, receivedNs) => self.postMessage({ message, receivedNs: Number(receivedNs) }),
        onClose: () => self.postMessage({ close: true }),
        onState: (text) => self.postMessage({ state: true, text }),
        onRefused: (error) => {
          self.postMessage({ refused: error });
          return error.code === "ERROR_UNAUTHORIZED" || error.code === "ERROR_VERSION_MISMATCH";
        },
      },
    });
    connection.connect();
  } else if (data.clock && connection) {
    connection.send({ clockRequest: { clientSendNs: String(pageNowNs()) } });  // t1, just before it goes out
  } else if (data.send && connection) {
    connection.send(data.send);
  }
};
