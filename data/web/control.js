// The control page (/control): speak plain text or SSML, stop, pause, resume, interrupt,
// set the face's expression, and watch the server's status and events live. A control
// client of the protocol like `avspeech say`, over the page's WebSocket.
import { Socket } from "./protocol.js";

const PROTOCOL_VERSION = 1;

// The control page's side of the protocol over a Socket: it says hello, answers requests by
// id, and tells the page what the connection does.
class Connection {
  // handlers: onWelcome(welcome), onMessage(envelope), onState(text, connected),
  // onRefused(error) -> true to stop retrying.
  constructor({ role, name, token = "", handlers = {} }) {
    Object.assign(this, { role, name, token, handlers });
    this.nextId = 1;
    this.pending = new Map();  // request id -> {resolve, reject}
    this.welcomed = false;
    this.socket = new Socket({
      handlers: {
        onOpen: () => {
          this.welcomed = false;
          this.send({ hello: { protocolVersion: PROTOCOL_VERSION, role: this.role, clientName: this.name, token: this.token } });
        },
        onMessage: (text) => {
          let envelope;
          try {
            envelope = JSON.parse(text);
          } catch (e) {
            console.warn("avspeech: not JSON from the server", e);
            return;
          }
          this.dispatch(envelope);
        },
        onClose: () => this.failAll("connection closed"),
        onState: (text, connected) => { if (this.handlers.onState) this.handlers.onState(text, connected); },
      },
    });
  }

  connect() { this.socket.connect(); }
  close() { this.socket.close(); }
  send(envelope) { this.socket.send(JSON.stringify(envelope)); }

  dispatch(envelope) {
    if (envelope.welcome) {
      this.welcomed = true;
      this.socket.connected("connected to " + (envelope.welcome.serverName || "avspeechd"));
      if (this.handlers.onWelcome) this.handlers.onWelcome(envelope.welcome);
      return;
    }
    if (envelope.error && !this.welcomed) {
      this.socket.state("refused: " + envelope.error.message, false);
      if (this.handlers.onRefused && this.handlers.onRefused(envelope.error)) this.socket.close();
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
    if (this.handlers.onMessage) this.handlers.onMessage(envelope);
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
}

const $ = (id) => document.getElementById(id);
const EMOTIONS = ["neutral", "happy", "sad", "angry", "fearful", "disgusted", "surprised"];

let connection = null;
let lastWelcome = null;  // the server's last Welcome: a new life seed is a restarted server

function log(text, kind = "") {
  const item = document.createElement("li");
  item.textContent = `${new Date().toLocaleTimeString()}  ${text}`;
  if (kind) item.className = kind;
  $("events").prepend(item);
  while ($("events").children.length > 50) $("events").lastChild.remove();
}

function showStatus(status) {
  const list = $("status-list");
  list.replaceChildren();
  const rows = [
    ["state", (status.state || "PLAYBACK_STOPPED").replace("PLAYBACK_", "").toLowerCase()],
    ["utterance", status.currentUtterance || "none"],
    ["queued", status.queuedUtterances || 0],
    ["expression", ((status.expression && status.expression.emotion) || "EMOTION_NEUTRAL").replace("EMOTION_", "").toLowerCase()],
    ["connections", status.connections || 0],
    ["audio", status.audioOutput || ""],
  ];
  for (const [name, value] of rows) {
    const dt = document.createElement("dt");
    dt.textContent = name;
    const dd = document.createElement("dd");
    dd.textContent = value;
    dd.dataset.field = name;
    list.append(dt, dd);
  }
}

async function refreshStatus() {
  try {
    showStatus((await connection.request({ getStatus: {} })).status || {});
  } catch (e) {
    /* not connected: the connection line says so */
  }
}

async function act(action, what) {
  try {
    const result = await connection.request(action);
    if (result.speak) log(`${what}: utterance ${result.speak.utterance} queued at ${result.speak.queuePosition || 0}`);
    else log(`${what}: done`);
  } catch (e) {
    log(`${what} refused: ${e.message}`);
  }
  refreshStatus();
}

function speak(interrupt) {
  const text = $("text").value;
  if (!text.trim()) return log("nothing to speak");
  const speak = { text, ssml: $("ssml").checked, rate: Number($("rate").value), interrupt };
  if ($("voice").value) speak.voice = $("voice").value;
  act({ speak }, interrupt ? "interrupt" : "speak");
}

async function loadVoices() {
  try {
    const result = await connection.request({ listVoices: {} });
    const select = $("voice");
    for (const v of (result.voices && result.voices.voices) || []) {
      const option = document.createElement("option");
      option.value = v.identifier;
      option.textContent = `${v.name} (${(v.languages || []).join(", ")})`;
      select.append(option);
    }
  } catch (e) {
    log("no voice list: " + e.message);
  }
}

function connect(token) {
  if (connection) connection.close();
  connection = new Connection({
    role: "ROLE_CONTROL",
    name: "control page",
    token,
    handlers: {
      onState: (text, connected) => {
        $("connection").textContent = text;
        $("connection").classList.toggle("connected", connected);
      },
      onWelcome: (welcome) => {
        // Events from before a restart are another server's: utterance numbers start again.
        // A new life seed tells a restart for sure; a server given a fixed one (life-seed in
        // its config) keeps it, so without one the marker cannot say which it was.
        if (lastWelcome) {
          const restarted = String(welcome.lifeSeed || "") !== String(lastWelcome.lifeSeed || "");
          log(restarted ? "── the server restarted: utterance numbers start again; the events below are the new server's ──"
                        : "── connected again (if the server restarted, its utterance numbers started again) ──",
              "separator");
        }
        lastWelcome = welcome;
        $("login").hidden = true;
        showStatus(welcome.status || {});
        connection.request({ subscribe: { words: false } }).catch(() => {});
        loadVoices();
      },
      onRefused: (error) => {
        if (error.code !== "ERROR_UNAUTHORIZED") return false;
        $("login").hidden = false;
        log(error.message);
        return true;  // wait for a token instead of retrying
      },
      onMessage: (envelope) => {
        const e = envelope.utteranceEvent;
        if (e) {
          log(`utterance ${e.utterance}: ${e.kind.toLowerCase()}${e.message ? " (" + e.message + ")" : ""}`);
          refreshStatus();
        } else if (envelope.error) {
          log("error: " + envelope.error.message);
        }
      },
    },
  });
  connection.connect();
}

for (const name of EMOTIONS) {
  const button = document.createElement("button");
  button.textContent = name;
  button.dataset.emotion = name;
  button.addEventListener("click", () =>
    act({ setExpression: { emotion: "EMOTION_" + name.toUpperCase(), intensityPercent: Number($("intensity").value) } },
        "expression " + name));
  $("emotions").append(button);
}
$("speak").addEventListener("click", () => speak(false));
$("interrupt").addEventListener("click", () => speak(true));
$("pause").addEventListener("click", () => act({ pause: {} }, "pause"));
$("resume").addEventListener("click", () => act({ resume: {} }, "resume"));
$("stop").addEventListener("click", () => act({ stop: {} }, "stop"));
$("rate").addEventListener("input", () => ($("rate-value").textContent = $("rate").value));
$("intensity").addEventListener("input", () => ($("intensity-value").textContent = $("intensity").value));
$("login-button").addEventListener("click", () => {
  sessionStorage.setItem("avspeech-token", $("token").value);
  connect($("token").value);
});
setInterval(refreshStatus, 2000);
connect(new URLSearchParams(location.search).get("token") || sessionStorage.getItem("avspeech-token") || "");
