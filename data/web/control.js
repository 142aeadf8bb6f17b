// The control page (/control): speak plain text or SSML, stop, pause, resume, interrupt,
// set the face's expression, and watch the server's status and events live. A control
// client of the protocol like `avspeech say`, over the page's WebSocket.
import { Connection } from "./protocol.js";

const $ = (id) => document.getElementById(id);
const EMOTIONS = ["neutral", "happy", "sad", "angry", "fearful", "disgusted", "surprised"];

let connection = null;

function log(text) {
  const item = document.createElement("li");
  item.textContent = `${new Date().toLocaleTimeString()}  ${text}`;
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
