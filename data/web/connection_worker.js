// The display's socket in a worker of its own, so that messages are stamped as they arrive,
// not when the page's main thread is done drawing a frame: at 1920x1080 in software a frame
// can hold the main thread for tens of milliseconds, and a clock reply's t4 stamped after it
// would be that much late (measured: p99 sync error 9.8 ms with the connection on the main
// thread, docs/benchmarks.md). Times are given in the page's clock: this worker's
// performance.now() plus the difference of the two time origins.
//
// From the page: {start: {url, timeOriginMs}}, {send: text}, {connected: text}, {stop: true}.
// To the page: {open}, {message: text, receivedNs}, {close}, {state, text}.
import { Socket } from "./protocol.js";

let socket = null;
let originDeltaMs = 0;  // the page's clock minus this worker's

const pageNowNs = () => BigInt(Math.round((performance.now() + originDeltaMs) * 1e6));

self.onmessage = ({ data }) => {
  if (data.start) {
    originDeltaMs = performance.timeOrigin - data.start.timeOriginMs;
    socket = new Socket({
      url: data.start.url,
      now: pageNowNs,
      handlers: {
        onOpen: () => self.postMessage({ open: true }),
        onMessage: (message, receivedNs) => self.postMessage({ message, receivedNs }),
        onClose: () => self.postMessage({ close: true }),
        onState: (text) => self.postMessage({ state: true, text }),
      },
    });
    socket.connect();
  } else if (!socket) {
    return;
  } else if (data.send !== undefined) {
    socket.send(data.send);
  } else if (data.connected) {
    socket.connected(data.connected);
  } else if (data.stop) {
    socket.close();
  }
};
