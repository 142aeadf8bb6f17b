// The display engine (client/engine/avspeech_engine.h) compiled to WebAssembly, as a
// JavaScript object: the same C interface the native display and Python use, called through
// the module's exports. Times are BigInt nanoseconds (the module is built with WASM_BIGINT,
// so an int64 crosses as a BigInt, exactly); strings go in and out as UTF-8. `createModule`:
// the module's factory (the page's avspeech_face.js; the tests' build for node).
export async function loadEngine(createModule, config) {
  const m = await createModule();
  const encoder = new TextEncoder();
  let outgoing = { at: m._malloc(64 * 1024), capacity: 64 * 1024 };

  // Calls f(pointer, length) with `text` as NUL-terminated UTF-8 in the module's memory.
  const withText = (text, f) => {
    const bytes = encoder.encode(text);
    const at = m._malloc(bytes.length + 1);
    m.HEAPU8.set(bytes, at);
    m.HEAPU8[at + bytes.length] = 0;
    try {
      return f(at, bytes.length);
    } finally {
      m._free(at);
    }
  };
  const string = (pointer) => m.UTF8ToString(pointer);
  const handle = withText(JSON.stringify(config), (at) => m._avs_engine_create(at));
  const error = () => string(m._avs_engine_error(handle));
  if (error()) throw new Error(error());

  return {
    error,
    destroy: () => m._avs_engine_destroy(handle),
    // A photo face's picture: the bytes of its file (an ArrayBuffer), decoded by the engine.
    photo: (fileBytes) => {
      const bytes = new Uint8Array(fileBytes);
      const at = m._malloc(bytes.length);
      m.HEAPU8.set(bytes, at);
      try {
        if (!m._avs_engine_photo(handle, at, bytes.length)) throw new Error(error());
      } finally {
        m._free(at);
      }
    },
    connected: (nowNs) => m._avs_engine_connected(handle, nowNs),
    disconnected: (nowNs) => m._avs_engine_disconnected(handle, nowNs),
    // 0 taken, -1 refused (the reason in error()).
    receive: (text, receivedNs) => withText(text, (at, length) => m._avs_engine_receive(handle, at, length, receivedNs)),
    // The next message to send now, or null.
    takeOutgoing(nowNs) {
      let length = m._avs_engine_take_outgoing(handle, nowNs, outgoing.at, outgoing.capacity);
      if (length > outgoing.capacity) {  // kept by the engine: again with room for it
        m._free(outgoing.at);
        outgoing = { at: m._malloc(length), capacity: length };
        length = m._avs_engine_take_outgoing(handle, nowNs, outgoing.at, outgoing.capacity);
      }
      return length ? new TextDecoder().decode(m.HEAPU8.subarray(outgoing.at, outgoing.at + length)) : null;
    },
    nextWakeNs: () => m._avs_engine_next_wake_ns(handle),
    // The connection's news ({welcome}, {refused}, {message}), or null.
    nextEvent() {
      const text = string(m._avs_engine_next_event(handle));
      return text ? JSON.parse(text) : null;
    },
    setFrameRate: (fps) => m._avs_engine_set_frame_rate(handle, fps),
    setSteadyHead: (steady) => m._avs_engine_set_steady_head(handle, steady ? 1 : 0),
    view: (localNs) => JSON.parse(string(m._avs_engine_view_json(handle, localNs))),
    // The face for the frame at localNs as RGBA bytes in the module's memory (a view of
    // them, valid until the next frame), or null.
    frame(localNs, width, height) {
      const at = m._avs_engine_frame(handle, localNs, width, height);
      return at ? new Uint8ClampedArray(m.HEAPU8.buffer, at, width * height * 4) : null;
    },
    framePose(pose, width, height) {
      const values = new Float64Array(pose);
      const at = m._malloc(values.byteLength);
      m.HEAPF64.set(values, at / 8);
      const pixels = m._avs_engine_paint_pose(handle, at, values.length, width, height);
      m._free(at);
      if (!pixels) throw new Error(error());
      return new Uint8Array(m.HEAPU8.buffer, pixels, width * height * 4);
    },
    frameLogLine: (localNs) => string(m._avs_engine_frame_log_line(handle, localNs)),
    // For replaying recorded sessions: the view at a server instant, what became of the last
    // timeline chunk, and a timeline as the model knows it (null: none).
    viewAtServer: (serverNs) => JSON.parse(string(m._avs_engine_view_at_server_json(handle, serverNs))),
    lastChunkOutcome: () => string(m._avs_engine_last_chunk_outcome(handle)),
    timeline: (utterance) => JSON.parse(string(m._avs_engine_timeline_json(handle, BigInt(utterance)))),
  };
}
