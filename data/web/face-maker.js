// The face maker (/face-maker): the landmarks of a photo face placed on a user's own
// photograph. They start where the shipped photo face has them (faces/photo), fitted to
// the middle of the picture, and are dragged into place; Preview draws the face speaking a
// sentence's visemes with the display engine itself (the same C++ as every display); Save
// writes the face file (on the default face, with this photograph's landmarks).
import createFaceModule from "./avspeech_face.js";
import { loadEngine } from "./engine.js";

const canvas = document.getElementById("landmarks");
const context = canvas.getContext("2d");
const state = document.getElementById("state");
const maker = { landmarks: null, image: null, file: null, fileBytes: null, previewFrames: 0, error: "", ready: false };
window.faceMaker = maker;  // for the tests

// The shipped photo face's text: its landmarks (the starting place) and everything else.
const referenceText = await (await fetch("face/photo")).text();
const referenceLandmarks = {};
for (const line of referenceText.split("\n")) {
  const match = /^photo\.landmark\.(\w+) (.*)$/.exec(line);
  if (!match) continue;
  const numbers = match[2].split(" ").map(Number);
  referenceLandmarks[match[1]] = [];
  for (let i = 0; i + 1 < numbers.length; i += 2) referenceLandmarks[match[1]].push([numbers[i], numbers[i + 1]]);
}
// The lips' four contours share their corners, and each eye's two lids theirs: dragging
// one moves it in all.
const sharedCorners = [["lips_upper_outer", "lips_upper_inner", "lips_lower_inner", "lips_lower_outer"],
                       ["eye_left_upper", "eye_left_lower"], ["eye_right_upper", "eye_right_lower"]];
const mouthPoses = {  // the mouth and lids the photograph shows, as a pose of the default face
  closed: {},
  apart: { jaw: 0.08 },
  smile: { jaw: 0.12, spread: 0.5, mouth_corners: 0.7, teeth: 1 },
};

let view = { scale: 1, x: 0, y: 0 };  // picture pixel p is drawn at view.x + p * view.scale

function placeInitially(width, height) {
  let x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity;
  for (const points of Object.values(referenceLandmarks))
    for (const [x, y] of points) x0 = Math.min(x0, x), y0 = Math.min(y0, y), x1 = Math.max(x1, x), y1 = Math.max(y1, y);
  // The head fills about 60 % of the picture's width, its middle a little above the picture's.
  const s = Math.min((0.6 * width) / (x1 - x0), (0.8 * height) / (y1 - y0));
  const cx = width / 2 - ((x0 + x1) / 2) * s, cy = height * 0.45 - ((y0 + y1) / 2) * s;
  maker.landmarks = {};
  for (const [name, points] of Object.entries(referenceLandmarks))
    maker.landmarks[name] = points.map(([x, y]) => [cx + x * s, cy + y * s]);
}

function draw() {
  context.clearRect(0, 0, canvas.width, canvas.height);
  if (!maker.image) return;
  view.scale = Math.min(canvas.width / maker.image.width, canvas.height / maker.image.height);
  view.x = (canvas.width - maker.image.width * view.scale) / 2;
  view.y = (canvas.height - maker.image.height * view.scale) / 2;
  context.drawImage(maker.image, view.x, view.y, maker.image.width * view.scale, maker.image.height * view.scale);
  for (const [name, points] of Object.entries(maker.landmarks)) {
    context.strokeStyle = name.startsWith("lips") ? "#f33" : name.startsWith("eye") ? "#3cf" : "#ff3";
    context.beginPath();
    points.forEach(([x, y], i) => (i ? context.lineTo : context.moveTo).call(context, view.x + x * view.scale, view.y + y * view.scale));
    context.stroke();
    context.fillStyle = context.strokeStyle;
    points.forEach(([x, y], i) => {
      if (!isHairEnd(name, i)) context.fillRect(view.x + x * view.scale - 2.5, view.y + y * view.scale - 2.5, 5, 5);
    });
  }
}

// The point nearest a canvas position (within 10 canvas pixels): [name, index].
function pointAt(cx, cy) {
  let best = null, bestDistance = 10;
  for (const [name, points] of Object.entries(maker.landmarks || {}))
    points.forEach(([x, y], i) => {
      if (isHairEnd(name, i)) return;
      const d = Math.hypot(view.x + x * view.scale - cx, view.y + y * view.scale - cy);
      if (d < bestDistance) best = [name, i], bestDistance = d;
    });
  return best;
}

// The hair's ends are the jaw's (the jaw's are the ones dragged).
const isHairEnd = (name, index) => name === "hair" && (index === 0 || index === maker.landmarks.hair.length - 1);

// Moves a point, and the same corner in the contours that share it.
function movePoint([name, index], x, y) {
  const points = maker.landmarks[name];
  if (name === "jaw" && (index === 0 || index === points.length - 1)) {
    const hair = maker.landmarks.hair;
    hair[index === 0 ? hair.length - 1 : 0] = [x, y];
  }
  const corner = index === 0 || index === points.length - 1;
  const group = corner ? sharedCorners.find((g) => g.includes(name)) : null;
  for (const n of group || [name]) {
    const p = maker.landmarks[n];
    p[corner ? (index === 0 ? 0 : p.length - 1) : index] = [x, y];
  }
}
maker.movePoint = (name, index, x, y) => { movePoint([name, index], x, y); draw(); };

let dragging = null;
canvas.style.touchAction = "none";  // a finger drags a point, not the page
canvas.addEventListener("pointerdown", (e) => {
  dragging = pointAt(e.offsetX, e.offsetY);
  if (dragging) canvas.setPointerCapture(e.pointerId);  // released outside the canvas, it still lets go
});
canvas.addEventListener("pointermove", (e) => {
  if (!dragging) return;
  movePoint(dragging, (e.offsetX - view.x) / view.scale, (e.offsetY - view.y) / view.scale);
  draw();
});
canvas.addEventListener("pointerup", () => { dragging = null; });

document.getElementById("photo").addEventListener("change", async (e) => {
  maker.file = e.target.files[0];
  if (!maker.file) return;
  maker.fileBytes = await maker.file.arrayBuffer();
  maker.image = await createImageBitmap(new Blob([maker.fileBytes]));
  maker.error = "";
  if (maker.image.width > 4096 || maker.image.height > 4096) {
    maker.error = state.textContent = `${maker.file.name}: ${maker.image.width} x ${maker.image.height} pixels, over the 4096 x 4096 the displays take`;
    maker.image = null;
    draw();
    return;
  }
  maker.ready = false;
  placeInitially(maker.image.width, maker.image.height);
  draw();
  // The picture as the displays will decode it (the engine's decoder; a browser's own turns
  // a JPEG by its EXIF orientation, which the displays do not): the face at the pose the
  // photograph shows is the photograph.
  try {
    const engine = await loadEngine(createFaceModule, { face: faceText(), motion: "coarticulation" });
    engine.photo(maker.fileBytes);
    const pose = mouthPoses[document.getElementById("mouth").value];
    const pixels = engine.framePose(poseNames().map((n) => pose[n] || 0), maker.image.width, maker.image.height);
    maker.image = await createImageBitmap(new ImageData(new Uint8ClampedArray(pixels), maker.image.width, maker.image.height));
    engine.destroy();
  } catch (e) {
    maker.error = String(e.message || e);
  }
  state.textContent = `${maker.file.name}: ${maker.image.width} x ${maker.image.height}` + (maker.error ? ` (${maker.error})` : "");
  draw();
  maker.ready = true;
});

const rounded = (v) => Math.round(v * 100) / 100;

// The face file: on the default face, with this photograph.
function faceFile() {
  const landmarks = {};
  for (const [name, points] of Object.entries(maker.landmarks)) landmarks[name] = { xy: points.flat().map(rounded) };
  const colours = {};  // the photo face's own (its background, the mouth's inside), as the preview shows
  for (const line of referenceText.split("\n")) {
    const match = /^colour\.(background|cavity|teeth|tongue) (.*)$/.exec(line);
    if (match) colours[match[1]] = match[2];
  }
  return {
    name: document.getElementById("name").value,
    description: "A face from a photograph, made with avspeech's face maker.",
    base: "default",
    look: { colours },
    photo: { image: maker.file.name, provenance: "the user's own photograph", landmarks,
             pose: mouthPoses[document.getElementById("mouth").value], headTurnShare: 0.4 },
  };
}

// The same face as the display engine's text: the shipped photo face's, with these landmarks.
function faceText() {
  const kept = referenceText.split("\n").filter((l) => l && !l.startsWith("photo."));
  kept.push("photo.image " + maker.file.name, "photo.head_turn_share 0.4");
  const pose = mouthPoses[document.getElementById("mouth").value];
  for (const name of poseNames()) kept.push(`photo.pose.${name} ${pose[name] || 0}`);
  for (const [name, points] of Object.entries(maker.landmarks)) kept.push(`photo.landmark.${name} ${points.flat().map(rounded).join(" ")}`);
  return kept.join("\n") + "\n";
}

// The pose parameters in the engine's order: as the face text lists the rest pose's.
function poseNames() {
  return referenceText.split("\n").filter((l) => l.startsWith("viseme.sil.")).map((l) => l.split(" ")[0].slice(11));
}
function visemePose(name) {
  const values = {};
  for (const line of referenceText.split("\n")) {
    const match = new RegExp(`^viseme\\.${name}\\.(\\w+) (.*)$`).exec(line);
    if (match) values[match[1]] = Number(match[2]);
  }
  return poseNames().map((n) => values[n] || 0);
}

// "Hello, this is my own face.": its visemes, 110 ms each, eased from one to the next.
const sentence = ["sil", "E", "E", "DD", "ou", "sil", "TH", "ih", "SS", "ih", "SS", "PP", "aa", "ou", "nn", "FF", "E", "SS", "sil", "sil"];
let previewTimer = null, previewEngine = null;
document.getElementById("preview").addEventListener("click", async () => {
  const error = document.getElementById("preview-error");
  error.textContent = "";
  maker.error = "";
  if (previewTimer) clearInterval(previewTimer);
  try {
    if (!maker.file) throw new Error("choose a photograph first");
    if (previewEngine) previewEngine.destroy();
    const engine = previewEngine = await loadEngine(createFaceModule, { face: faceText(), motion: "coarticulation" });
    engine.photo(maker.fileBytes);
    const out = document.getElementById("preview-face");
    const draw2d = out.getContext("2d");
    const poses = sentence.map(visemePose);
    const start = performance.now();
    const step = () => {
      const t = ((performance.now() - start) / 110) % poses.length;
      const k = Math.floor(t), w = (1 - Math.cos(Math.PI * (t - k))) / 2;
      const a = poses[k], b = poses[(k + 1) % poses.length];
      const pixels = engine.framePose(a.map((v, i) => v + (b[i] - v) * w), out.width, out.height);
      draw2d.putImageData(new ImageData(new Uint8ClampedArray(pixels), out.width, out.height), 0, 0);
      maker.previewFrames++;
    };
    step();
    previewTimer = setInterval(step, 33);
  } catch (e) {
    maker.error = error.textContent = String(e.message || e);
  }
});

document.getElementById("save").addEventListener("click", () => {
  if (!maker.file || !maker.image) return;
  const link = document.createElement("a");
  link.href = URL.createObjectURL(new Blob([JSON.stringify(faceFile(), null, 1)], { type: "application/json" }));
  link.download = document.getElementById("name").value + ".json";
  link.click();
});
