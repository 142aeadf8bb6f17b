"""Lip sync for any voice, measured (issue 24): audio that eSpeak NG did not make, whose
phones' times are known, through `avspeech render --audio`, in its two modes:

  transcript     the sentence given: eSpeak NG renders it and the rendition is aligned
                 onto the audio;
  no-transcript  the audio alone: phone recognition;
  live           the same at the look-ahead live capture asks for (audio-input.json's
                 live.look_ahead_ms): the recognizer decides on less of what follows.

The audio and its truth come from festival (tests/scripts/festival_say.sh's voices: kal with
texts/tuning.txt, the set the analysers may be tuned on; ked and slt with texts/heldout.txt,
sentences that are in no tuning text). Festival writes where each phone ends; its boundaries
are moved onto the sound itself wherever the project's acoustic check
(bench/acoustic/avspeech_acoustic_check) finds the change they stand for, as festival puts
many of them 10-35 ms before the sound changes (its stop closures start while the vowel
still sounds). The figures:

  * with a transcript, |timeline phoneme start - true start| per class of phone, over the
    phones that an edit-distance alignment of the two phone sequences pairs within one
    class (festival's and eSpeak NG's lexicons and schwas differ), and the share paired;
  * in both modes, the share of 10 ms frames whose viseme class (viseme-classes.json) is
    the truth's, and the share of true p b m during which the timeline shows PP;
  * CPU seconds per second of audio (each render's own rusage) and the real-time factor.

The suite's step (bench/suite/any_voice_step.py) calls run() and draws, reports and checks
what it returns; this file knows nothing of the suite."""
import bisect
import concurrent.futures
import json
import os
import re
import subprocess
import time
import wave

HERE = os.path.dirname(os.path.abspath(__file__))

SETS = [("tuning", "tuning.txt", ["kal"]), ("held-out", "heldout.txt", ["ked", "slt"])]
MODES = ["transcript", "no-transcript", "live"]
PHONE_CLASSES = ["stops", "fricatives/affricates", "nasals", "vowels/diphthongs", "liquids/glides", "pauses"]
LANGUAGE = "en-us"
FRAME_S = 0.010
# A boundary moved onto the sound keeps at least this much of each phone on either side.
MIN_PHONE_S = 0.005
# Edit costs of the alignment of festival's phones with the timeline's.
SAME_SYMBOL, SAME_CLASS, OTHER_CLASS, GAP = 0.0, 0.5, 1.6, 1.0
BILABIALS = ("p", "b", "m")


def percentile(values, p):
    """Nearest rank, as avspeech_acoustic_check's (None when empty)."""
    if not values:
        return None
    v = sorted(values)
    rank = -(-p * len(v) // 100)  # ceil
    return v[min(max(int(rank), 1), len(v)) - 1]


# --- phones, visemes and their classes --------------------------------------------------

class VisemeMapping:
    """data/visemes/espeak-ipa.json looked up as common/viseme_mapping.cpp does: the
    language's own entries first (the longest code that is a prefix of the language at a
    '-'), then the general ones; the whole symbol, then with the "strip" marks removed, then
    split into the longest known pieces; else the fallback."""

    def __init__(self, path, language):
        with open(path, encoding="utf-8") as f:
            data = json.load(f)
        self.general = {e["ipa"]: e["visemes"] for e in data["phonemes"]}
        matching = [l for l in data.get("languages", []) if language == l["language"] or
                    language.startswith(l["language"] + "-")]
        matching.sort(key=lambda l: -len(l["language"]))
        self.own = {e["ipa"]: e["visemes"] for e in matching[0]["phonemes"]} if matching else {}
        self.strip = data["strip"]
        self.ignore = set(data.get("ignore", []))
        self.first_share = data["firstShare"]
        self.fallback = [data["fallback"]]
        self.longest = max(len(k) for k in list(self.general) + list(self.own))

    def _find(self, symbol):
        return self.own.get(symbol) or self.general.get(symbol)

    def stripped(self, ipa):
        for mark in self.strip:
            ipa = ipa.replace(mark, "")
        return ipa

    def visemes(self, ipa):
        """The phoneme's visemes ([] when it is dropped: a lone modifier, a language switch)."""
        if not ipa:
            return ["sil"]
        if ipa in self.ignore or (len(ipa) >= 3 and ipa[0] == "(" and ipa[-1] == ")"):
            return []
        found = self._find(ipa)
        if found:
            return found
        base = self.stripped(ipa)
        if not base:
            return []
        found = self._find(base)
        if found:
            return found
        parts, i = [], 0
        while i < len(base):
            for n in range(min(self.longest, len(base) - i), 0, -1):
                piece = self._find(base[i:i + n])
                if piece:
                    parts += piece
                    i += n
                    break
            else:
                return self.fallback
        simple = [v for k, v in enumerate(parts) if k == 0 or parts[k - 1] != v]
        return [simple[0], simple[-1]] if len(simple) > 2 else simple


class Arpabet:
    """data/visemes/arpabet-ipa.json: festival's phone names (ARPAbet, lower case) as IPA;
    silence is the empty phoneme."""

    def __init__(self, path):
        with open(path, encoding="utf-8") as f:
            data = json.load(f)
        self.phones = {k.lower(): v for k, v in data["phones"].items()}
        self.silence = {s.lower() for s in data["silence"]}

    def ipa(self, phone):
        phone = phone.lower()
        if phone in self.silence:
            return ""
        if phone not in self.phones:
            raise ValueError("festival phone %r is not in arpabet-ipa.json" % phone)
        return self.phones[phone]


def viseme_classes(path):
    """viseme name -> its class, from viseme-classes.json (every viseme in one class)."""
    with open(path, encoding="utf-8") as f:
        data = json.load(f)
    table = {}
    for c in data["classes"]:
        for v in c["visemes"]:
            if v in table:
                raise ValueError("%s: viseme %s is in two classes" % (path, v))
            table[v] = c["class"]
    return table, [c["class"] for c in data["classes"]]


_AFFRICATES = ("tʃ", "dʒ", "ts", "dz", "tɕ", "dʑ")
_STOPS = set("pbtdkɡgcɟqʈɖʔɾ")
_NASALS = set("mnŋɲɳɴɱ")
_LIQUIDS = set("lɫɭʎrʀɹʁɻwjɥɰʋʍ")
_FRICATIVES = set("fvθðszʃʒçxɣχhɦβɸʂʐɕʑʝ")


def phone_class(ipa, mapping):
    """The class of a phone by its first sound (affricates with the fricatives, the tap ɾ with
    the stops); the same table for festival's phones and the timeline's."""
    base = mapping.stripped(ipa)
    if not ipa or not base:
        return "pauses"
    if base.startswith(_AFFRICATES):
        return "fricatives/affricates"
    first = base[0]
    if first in _STOPS:
        return "stops"
    if first in _NASALS:
        return "nasals"
    if first in _LIQUIDS:
        return "liquids/glides"
    if first in _FRICATIVES:
        return "fricatives/affricates"
    return "vowels/diphthongs"


def _symbol(ipa, mapping):
    """A phone's symbol for the alignment's identity test: no length or stress marks, and the
    ASCII g and r as eSpeak NG's ɡ and ɹ."""
    return mapping.stripped(ipa).replace("g", "ɡ").replace("r", "ɹ")


class Phone:
    __slots__ = ("ipa", "start", "end", "cls", "symbol", "visemes", "index", "raw")

    def __init__(self, ipa, start, end, mapping, visemes=None, index=0, raw=None):
        self.ipa, self.start, self.end, self.index = ipa, start, end, index
        self.raw = start if raw is None else raw  # the truth's: festival's own start
        self.cls = phone_class(ipa, mapping)
        self.symbol = _symbol(ipa, mapping)
        self.visemes = visemes if visemes is not None else mapping.visemes(ipa)


def _merge_pauses(phones):
    """Adjacent pauses as one; phones of no length left out (nothing of them is seen)."""
    out = []
    for p in phones:
        if p.end <= p.start:
            continue
        if out and p.cls == "pauses" and out[-1].cls == "pauses":
            out[-1].end = p.end
            continue
        out.append(p)
    return out


# --- festival: the audio and its truth ----------------------------------------------------

def festival_voices(script):
    """VOICE -> festival's voice function, as tests/scripts/festival_say.sh chooses them."""
    with open(script) as f:
        return dict(re.findall(r"^\s*(\w+)\)\s*voice_call=(\S+?)\s*;;", f.read(), re.M))


def _scheme_string(text):
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def synthesize(script, voice, sentences, directory):
    """Every sentence spoken by festival in one process, as festival_say.sh speaks one text
    file (the same calls; its text file is a line, whose newline becomes a space), into
    directory/NN.wav and NN.segs. The first sentence is also spoken by festival_say.sh
    itself: both must give the same bytes."""
    voices = festival_voices(script)
    if voice not in voices:
        raise RuntimeError("%s knows no voice %s" % (script, voice))
    os.makedirs(directory, exist_ok=True)
    prefixes = [os.path.join(directory, "%02d" % (i + 1)) for i in range(len(sentences))]
    lines = ["(%s)" % voices[voice]]
    for prefix, sentence in zip(prefixes, sentences):
        lines += ["(set! utt (Utterance Text %s))" % _scheme_string(sentence + " "), "(utt.synth utt)",
                  "(utt.save.wave utt %s 'riff)" % _scheme_string(prefix + ".wav"),
                  "(utt.save.segs utt %s)" % _scheme_string(prefix + ".segs")]
    scheme = os.path.join(directory, "festival.scm")
    with open(scheme, "w") as f:
        f.write("\n".join(lines) + "\n")
    done = subprocess.run(["festival", "-b", scheme], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    missing = [p for p in prefixes if not (os.path.getsize(p + ".wav") if os.path.exists(p + ".wav") else 0)]
    if done.returncode != 0 or missing:
        raise RuntimeError("festival (%s) failed: %s" % (voice, done.stdout[-500:]))
    check = os.path.join(directory, "festival_say")
    with open(check + ".txt", "w") as f:
        f.write(sentences[0] + "\n")
    subprocess.run(["bash", script, check + ".txt", voice, check], check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)
    for ext in (".wav", ".segs"):
        with open(check + ext, "rb") as a, open(prefixes[0] + ext, "rb") as b:
            if a.read() != b.read():
                raise RuntimeError("festival in one process and festival_say.sh differ on %s%s" % (prefixes[0], ext))
    return prefixes


def read_segs(path):
    """festival's segments: (phone, start s, end s), each starting where the one before ends."""
    out, previous = [], 0.0
    with open(path) as f:
        for line in f:
            fields = line.split()
            if len(fields) != 3 or line.startswith("#"):
                continue
            end = float(fields[0])
            out.append((fields[2], previous, end))
            previous = end
    return out


def wav_info(path):
    with wave.open(path) as w:
        return w.getframerate(), w.getnframes()


def write_truth_timeline(path, segs, arpabet, rate):
    """festival's phones as a timeline (at the recording's rate), for the acoustic check."""
    phonemes = []
    for phone, start, end in segs:
        a, b = round(start * rate), round(end * rate)
        phonemes.append({"ipa": arpabet.ipa(phone), "start": str(a), "duration": str(b - a)})
    with open(path, "w", encoding="utf-8") as f:
        json.dump({"sample_rate": rate, "end": str(round(segs[-1][2] * rate)), "final": True, "phonemes": phonemes},
                  f, ensure_ascii=False)


def read_landmarks(offsets_tsv):
    """avspeech_acoustic_check --offsets: label -> [(boundary s, landmark s, what was measured)]."""
    out = {}
    with open(offsets_tsv, encoding="utf-8") as f:
        for line in f:
            if line.startswith("#"):
                continue
            label, measured, _, at, offset = line.rstrip("\n").split("\t")
            at = float(at)
            out.setdefault(label, []).append((at, at - float(offset) / 1000, measured))
    return out


def correct_truth(segs, landmarks):
    """Each boundary festival gives (every phone's start but the first), moved onto the
    landmark the acoustic check found for it, unless that would leave a phone shorter than
    MIN_PHONE_S. Returns the starts and, per boundary, (what the check measured there or
    None, festival's time - the sound's in s or None, whether it was moved)."""
    starts = [s for _, s, _ in segs]
    moved = list(starts)
    found = [None] * len(segs)
    for at, landmark, measured in landmarks:
        i = min(range(1, len(segs)), key=lambda k: abs(starts[k] - at), default=None)
        if i is not None and abs(starts[i] - at) < 0.0006:
            found[i] = (landmark, measured)
    end = segs[-1][2]
    report = []
    for i in range(1, len(segs)):
        if not found[i]:
            report.append((None, None, False))
            continue
        landmark, measured = found[i]
        upper = (moved[i + 1] if i + 1 < len(segs) else end) - MIN_PHONE_S
        applied = moved[i - 1] + MIN_PHONE_S <= landmark <= upper
        if applied:
            moved[i] = landmark
        report.append((measured, starts[i] - landmark, applied))
    return moved, report


# --- the timelines avspeech render wrote ---------------------------------------------------

def read_timeline(path, mapping):
    """(phones, viseme track [(viseme, start s, end s)]): int64 values are strings, a
    missing field is 0, a missing viseme is sil."""
    with open(path, encoding="utf-8") as f:
        chunk = json.load(f)
    rate = float(chunk["sample_rate"])
    first_viseme = {}
    track = []
    for v in chunk.get("visemes", []):
        start = int(v.get("start", 0)) / rate
        name = v.get("viseme", "") or "sil"
        track.append((name, start, start + int(v.get("duration", 0)) / rate))
        first_viseme.setdefault(int(v.get("phoneme", 0)), name)
    phones = []
    for index, p in enumerate(chunk.get("phonemes", [])):
        ipa = p.get("ipa", "")
        start = int(p.get("start", 0)) / rate
        own = first_viseme.get(index)
        phone = Phone(ipa, start, start + int(p.get("duration", 0)) / rate, mapping, index=index)
        if own:
            phone.visemes = [own] + phone.visemes[1:]
        phones.append(phone)
    return phones, track


# --- comparing ------------------------------------------------------------------------------

def align(truth, timeline):
    """Edit-distance alignment: [(i, j)] pairs of truth and timeline indexes (None: a gap)."""
    n, m = len(truth), len(timeline)

    def cost(a, b):
        if a.symbol == b.symbol:
            return SAME_SYMBOL
        return SAME_CLASS if a.cls == b.cls else OTHER_CLASS

    d = [[0.0] * (m + 1) for _ in range(n + 1)]
    for i in range(1, n + 1):
        d[i][0] = i * GAP
    for j in range(1, m + 1):
        d[0][j] = j * GAP
    for i in range(1, n + 1):
        for j in range(1, m + 1):
            d[i][j] = min(d[i - 1][j - 1] + cost(truth[i - 1], timeline[j - 1]), d[i - 1][j] + GAP, d[i][j - 1] + GAP)
    pairs, i, j = [], n, m
    while i > 0 or j > 0:
        if i > 0 and j > 0 and abs(d[i][j] - d[i - 1][j - 1] - cost(truth[i - 1], timeline[j - 1])) < 1e-9:
            pairs.append((i - 1, j - 1))
            i, j = i - 1, j - 1
        elif i > 0 and abs(d[i][j] - d[i - 1][j] - GAP) < 1e-9:
            pairs.append((i - 1, None))
            i -= 1
        else:
            pairs.append((None, j - 1))
            j -= 1
    return pairs[::-1]


def boundary_errors(truth, timeline):
    """Per truth phone after the first: its class, timeline start - true start (s) and the
    same against festival's own start, when aligned with a timeline phone of its class;
    None when not. Also the counts of pairs across classes."""
    out, across = [], 0
    for i, j in align(truth, timeline):
        if i is None or i == 0:
            continue
        t = truth[i]
        if j is not None and timeline[j].cls == t.cls:
            out.append((t.cls, timeline[j].start - t.start, timeline[j].start - t.raw))
        else:
            across += j is not None
            out.append((t.cls, None, None))
    return out, across


def _lookup(spans, starts, t):
    """The span (of a list sorted by start) that holds time t, or None."""
    k = bisect.bisect_right(starts, t) - 1
    if k >= 0 and spans[k][1] <= t < spans[k][2]:
        return spans[k]
    return None


def frames(truth, timeline, track, mapping):
    """Per 10 ms frame of the speech (from the first true sound's start to the last's end):
    (true viseme, timeline viseme) by each phone's first viseme on both sides, and the same
    as drawn (the timeline's viseme track; the truth's phones through the mapping's
    segments: a second viseme from firstShare of the phone on). And per true p b m:
    whether the track shows PP on a frame inside it."""
    sounds = [p for p in truth if p.cls != "pauses"]
    if not sounds:
        return [], [], []
    t_spans = [(p, p.start, p.end) for p in truth]
    t_starts = [p.start for p in truth]
    l_spans = [(p, p.start, p.end) for p in timeline]
    l_starts = [p.start for p in timeline]
    v_spans = sorted(((v, a, b) for v, a, b in track if b > a), key=lambda s: s[1])
    v_starts = [s[1] for s in v_spans]

    def first(spans, starts, t):
        span = _lookup(spans, starts, t)
        return (span[0].visemes[0] if span[0].visemes else "sil") if span else "sil"

    def shown_truth(t):
        span = _lookup(t_spans, t_starts, t)
        if not span:
            return "sil"
        p = span[0]
        if len(p.visemes) < 2:
            return p.visemes[0] if p.visemes else "sil"
        return p.visemes[1] if t >= p.start + mapping.first_share * (p.end - p.start) else p.visemes[0]

    def shown(t):
        span = _lookup(v_spans, v_starts, t)
        return span[0] if span else "sil"

    begin, end = sounds[0].start, sounds[-1].end
    k0, k1 = int(begin / FRAME_S), int(end / FRAME_S) + 1
    centres = [(k + 0.5) * FRAME_S for k in range(k0, k1) if begin <= (k + 0.5) * FRAME_S < end]
    by_phone = [(first(t_spans, t_starts, t), first(l_spans, l_starts, t)) for t in centres]
    as_drawn = [(shown_truth(t), shown(t)) for t in centres]
    bilabials = []
    for p in truth:
        if p.cls == "pauses" or not p.symbol.startswith(BILABIALS):
            continue
        nearest = (round((p.start + p.end) / 2 / FRAME_S - 0.5) + 0.5) * FRAME_S  # a phone shorter than a frame
        inside = [c for c in centres if p.start <= c < p.end] or [nearest]
        bilabials.append(any(shown(c) == "PP" for c in inside))
    return by_phone, as_drawn, bilabials


# --- running --------------------------------------------------------------------------------

def live_look_ahead_ms(data_dir):
    with open(os.path.join(data_dir, "speech", "audio-input.json"), encoding="utf-8") as f:
        return json.load(f)["live"]["look_ahead_ms"]


def render(cli, data_dir, wav, transcript, voice, timeline, look_ahead_ms=None):
    """avspeech render --audio, its own CPU time (user + system) from wait4. Beside the timeline it
    writes the audio at the engine's rate (.wav) and the face's poses at 200 fps (.tsv), for the
    acoustic check's lips against the sound."""
    base = timeline[:-5]
    command = [cli, "render", "--audio", wav] + ([transcript] if transcript else []) + \
        ["--voice", voice, "--timeline", timeline, "--wav", base + ".wav", "--poses", base + ".tsv", "--fps", "200",
         "--data-dir", data_dir] + (["--look-ahead", str(look_ahead_ms)] if look_ahead_ms else [])
    err_path = timeline[:-5] + ".err"
    started = time.monotonic()
    with open(err_path, "w") as err:
        child = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=err)
        _, status, usage = os.wait4(child.pid, 0)
    child.returncode = os.waitstatus_to_exitcode(status)
    wall = time.monotonic() - started
    result = {"cpu_s": usage.ru_utime + usage.ru_stime, "wall_s": wall, "rc": child.returncode}
    if child.returncode != 0 or not os.path.exists(timeline):
        with open(err_path) as f:
            lines = [l.strip() for l in f if l.strip()]
        result["error"] = (lines[-1] if lines else "exited with %d" % child.returncode)[:300]
    return result


def _summary(errors_s):
    ms = [abs(e) * 1000 for e in errors_s]
    return {"n": len(ms), "abs_p50_ms": percentile(ms, 50), "abs_p90_ms": percentile(ms, 90),
            "signed_p50_ms": percentile([e * 1000 for e in errors_s], 50)}


def _fit(points):
    """Least squares cpu = a + b * audio: (a, b), or (None, None)."""
    if len(points) < 3:
        return None, None
    n = len(points)
    mx = sum(x for x, _ in points) / n
    my = sum(y for _, y in points) / n
    sxx = sum((x - mx) ** 2 for x, _ in points)
    if sxx <= 0:
        return None, None
    b = sum((x - mx) * (y - my) for x, y in points) / sxx
    return my - b * mx, b


class Tally:
    """What one group of utterances (a voice, or a set) gathers, per mode."""

    def __init__(self, class_names):
        self.class_names = class_names
        self.boundaries = []      # (class, error s or None, error against festival s or None)
        self.across = 0
        self.frames = {m: [] for m in MODES}
        self.drawn = {m: [] for m in MODES}
        self.festival_frames = {m: [] for m in MODES}  # against festival's own times
        self.bilabials = {m: [] for m in MODES}
        self.utterances = {m: 0 for m in MODES}

    def add(self, other):
        self.boundaries += other.boundaries
        self.across += other.across
        for m in MODES:
            self.frames[m] += other.frames[m]
            self.drawn[m] += other.drawn[m]
            self.festival_frames[m] += other.festival_frames[m]
            self.bilabials[m] += other.bilabials[m]
            self.utterances[m] += other.utterances[m]

    def figures(self, classes_of):
        out = {}
        if self.utterances["transcript"]:
            matched = [(c, e, r) for c, e, r in self.boundaries if e is not None]
            per_class = {}
            for name in PHONE_CLASSES:
                truth_n = sum(1 for c, _, _ in self.boundaries if c == name)
                s = _summary([e for c, e, _ in matched if c == name])
                s["truth_n"] = truth_n
                s["matched_share"] = s["n"] / truth_n if truth_n else None
                per_class[name] = s
            out["boundaries"] = dict(_summary([e for _, e, _ in matched]), truth_n=len(self.boundaries),
                                     matched_share=len(matched) / len(self.boundaries) if self.boundaries else None,
                                     across_classes=self.across, classes=per_class,
                                     against_festival=_summary([r for _, _, r in matched]))
        for m in MODES:
            if not self.utterances[m]:
                continue
            f, d, r = self.frames[m], self.drawn[m], self.festival_frames[m]
            right = [classes_of[a] == classes_of[b] for a, b in f]
            recall = {}
            for name in self.class_names:
                these = [classes_of[a] == classes_of[b] for a, b in f if classes_of[a] == name]
                recall[name] = {"frames": len(these), "right_share": sum(these) / len(these) if these else None}
            out[m] = {"utterances": self.utterances[m], "frames": len(f),
                      "class_right_share": sum(right) / len(right) if right else None,
                      "drawn_class_right_share": (sum(classes_of[a] == classes_of[b] for a, b in d) / len(d)
                                                  if d else None),
                      "viseme_right_share": sum(a == b for a, b in f) / len(f) if f else None,
                      "festival_times_class_right_share": (sum(classes_of[a] == classes_of[b] for a, b in r) / len(r)
                                                           if r else None),
                      "class_recall": recall, "bilabials": len(self.bilabials[m]),
                      "bilabials_pp_share": (sum(self.bilabials[m]) / len(self.bilabials[m])
                                             if self.bilabials[m] else None)}
        return out


def run(cli, data_dir, acoustic_check, source, directory, smoke=False, log=print, voice=LANGUAGE, jobs=2):
    """Speaks the sets, renders every utterance in both modes and measures. Returns the
    figures (JSON-able) and writes the per-boundary errors into directory."""
    os.makedirs(directory, exist_ok=True)
    mapping = VisemeMapping(os.path.join(data_dir, "visemes", "espeak-ipa.json"), LANGUAGE)
    arpabet = Arpabet(os.path.join(data_dir, "visemes", "arpabet-ipa.json"))
    classes_of, class_names = viseme_classes(os.path.join(HERE, "viseme-classes.json"))
    script = os.path.join(source, "tests", "scripts", "festival_say.sh")
    utterances = []  # dicts: set, voice, n, sentence, prefix
    for set_name, text_file, voices in SETS:
        with open(os.path.join(HERE, "texts", text_file), encoding="utf-8") as f:
            sentences = [l.strip() for l in f if l.strip()]
        if smoke:
            sentences = sentences[:2]
        for v in voices:
            started = time.monotonic()
            prefixes = synthesize(script, v, sentences, os.path.join(directory, v))
            log("  festival %s: %d sentences of %s in %.1f s" % (v, len(sentences), text_file,
                                                                 time.monotonic() - started))
            for n, (sentence, prefix) in enumerate(zip(sentences, prefixes)):
                utterances.append({"set": set_name, "voice": v, "n": n + 1, "sentence": sentence, "prefix": prefix})

    # The truth: festival's boundaries, moved onto the sound where the acoustic check finds it.
    command = [acoustic_check]
    for u in utterances:
        u["segs"] = read_segs(u["prefix"] + ".segs")
        u["rate"], frames_n = wav_info(u["prefix"] + ".wav")
        u["audio_s"] = frames_n / u["rate"]
        u["label"] = "%s-%02d" % (u["voice"], u["n"])
        write_truth_timeline(u["prefix"] + ".truth.json", u["segs"], arpabet, u["rate"])
        command += ["--case", u["label"], u["prefix"] + ".wav", u["prefix"] + ".truth.json"]
    offsets = os.path.join(directory, "festival-vs-sound.tsv")
    with open(os.path.join(directory, "acoustic-check.log"), "w") as out:
        subprocess.run(command + ["--offsets", offsets], check=True, stdout=out, stderr=subprocess.STDOUT)
    landmarks = read_landmarks(offsets)
    festival_vs_sound = {}
    for u in utterances:
        starts, report = correct_truth(u["segs"], landmarks.get(u["label"], []))
        ends = starts[1:] + [u["segs"][-1][2]]
        u["truth"] = _merge_pauses([Phone(arpabet.ipa(p), s, e, mapping, raw=raw) for (p, raw, _), s, e in
                                    zip(u["segs"], starts, ends)])
        u["festival"] = _merge_pauses([Phone(arpabet.ipa(p), s, e, mapping) for p, s, e in u["segs"]])
        stats = festival_vs_sound.setdefault(u["voice"], {})
        for measured, offset, applied in report:
            stats.setdefault(measured or "", []).append((offset, applied))

    # The renders, two at a time.
    tasks = []
    for u in utterances:
        for mode in MODES:
            timeline = "%s.%s.json" % (u["prefix"], mode)
            if os.path.exists(timeline):
                os.remove(timeline)
            tasks.append((u, mode, timeline))
    log("  rendering %d utterances (%.1f s of audio) in %d modes, %d at a time" % (
        len(utterances), sum(u["audio_s"] for u in utterances), len(MODES), jobs))
    started = time.monotonic()
    live_ms = live_look_ahead_ms(data_dir)
    with concurrent.futures.ThreadPoolExecutor(max_workers=jobs) as pool:
        results = list(pool.map(lambda t: render(cli, data_dir, t[0]["prefix"] + ".wav",
                                                 t[0]["sentence"] if t[1] == "transcript" else None, voice, t[2],
                                                 live_ms if t[1] == "live" else None),
                                tasks))
    log("  rendered in %.1f s" % (time.monotonic() - started))

    # The lips against the sound itself, as the acoustic step judges eSpeak NG's (frames with the
    # lips shut while a vowel sounds, bilabials never shut), on each mode's timelines.
    lips = {m: {"vowel_frames": 0, "shut_on_vowel": 0, "bilabials": 0, "never_shut": 0} for m in MODES}
    command = [acoustic_check]
    for (u, mode, timeline), result in zip(tasks, results):
        if "error" not in result:
            base, label = timeline[:-5], "%s.%s" % (u["label"], mode)
            command += ["--case", label, base + ".wav", timeline, "--poses", label, "coarticulation", base + ".tsv"]
    lips_json = os.path.join(directory, "lips.json")
    with open(os.path.join(directory, "lips-check.log"), "w") as out:
        subprocess.run(command + ["--json", lips_json], check=True, stdout=out, stderr=subprocess.STDOUT)
    with open(lips_json) as f:
        for case in json.load(f)["cases"]:
            mode = case["label"].split(".", 1)[1]
            for l in case["lips"]:
                for key in lips[mode]:
                    lips[mode][key] += l[key]

    tallies = {}
    costs = {m: [] for m in MODES}
    failures = {m: [] for m in MODES}
    errors_tsv = open(os.path.join(directory, "boundary-errors.tsv"), "w", encoding="utf-8")
    errors_tsv.write("# set\tvoice\tsentence\tclass\ttrue_start_s\terror_ms\terror_against_festival_ms\n")
    for (u, mode, timeline), result in zip(tasks, results):
        tally = tallies.setdefault((u["set"], u["voice"]), Tally(class_names))
        if "error" in result:
            failures[mode].append("%s: %s" % (u["label"], result["error"]))
            continue
        costs[mode].append((u["audio_s"], result["cpu_s"], result["wall_s"]))
        phones, track = read_timeline(timeline, mapping)
        phones = _merge_pauses(phones)
        tally.utterances[mode] += 1
        if mode == "transcript":
            errors, across = boundary_errors(u["truth"], phones)
            tally.boundaries += errors
            tally.across += across
            truth_at = [p.start for p in u["truth"][1:]]
            for (cls, e, r), at in zip(errors, truth_at):
                if e is not None:
                    errors_tsv.write("%s\t%s\t%d\t%s\t%.4f\t%.2f\t%.2f\n" % (u["set"], u["voice"], u["n"], cls, at,
                                                                               e * 1000, r * 1000))
        by_phone, drawn, bilabials = frames(u["truth"], phones, track, mapping)
        tally.frames[mode] += by_phone
        tally.drawn[mode] += drawn
        tally.bilabials[mode] += bilabials
        tally.festival_frames[mode] += frames(u["festival"], phones, track, mapping)[0]
    errors_tsv.close()

    figures = {"language": LANGUAGE, "voice_option": voice, "live_look_ahead_ms": live_ms, "frame_ms": FRAME_S * 1000, "classes": class_names,
               "phone_classes": PHONE_CLASSES, "sets": {}, "voices": {}, "modes": {}, "festival_vs_sound": {},
               "boundary_errors": os.path.join(directory, "boundary-errors.tsv")}
    for set_name, text_file, voices in SETS:
        pooled = Tally(class_names)
        for v in voices:
            one = tallies.get((set_name, v), Tally(class_names))
            pooled.add(one)
            these = [u for u in utterances if u["voice"] == v]
            figures["voices"][v] = dict(one.figures(classes_of), set=set_name, sentences=len(these),
                                        audio_s=sum(u["audio_s"] for u in these),
                                        rate=these[0]["rate"] if these else None)
        figures["sets"][set_name] = dict(pooled.figures(classes_of), voices=voices, texts=text_file,
                                         sentences=len([u for u in utterances if u["voice"] == voices[0]]))
    for m in MODES:
        c = costs[m]
        audio, cpu, wall = sum(x for x, _, _ in c), sum(y for _, y, _ in c), sum(z for _, _, z in c)
        intercept, slope = _fit([(x, y) for x, y, _ in c])
        figures["modes"][m] = {"renders": len(c), "failed": len(failures[m]), "failures": failures[m][:5],
                               "audio_s": audio, "cpu_s": cpu, "wall_s": wall,
                               "cpu_per_audio_s": cpu / audio if audio else None,
                               "rtf_audio_per_cpu": audio / cpu if cpu else None,
                               "wall_per_audio_s": wall / audio if audio else None,
                               "fit_start_cpu_s": intercept, "fit_cpu_per_audio_s": slope,
                               "lips": lips[m]}
    for v, stats in festival_vs_sound.items():
        out = {"boundaries": sum(len(x) for x in stats.values()),
               "moved": sum(applied for x in stats.values() for _, applied in x), "classes": {}}
        for measured, values in sorted(stats.items()):
            if not measured:
                out["not_measured"] = len(values)
                continue
            found = [o * 1000 for o, _ in values if o is not None]
            out["classes"][measured] = {"boundaries": len(values), "moved": sum(a for _, a in values),
                                        "signed_p50_ms": percentile(found, 50),
                                        "abs_p90_ms": percentile([abs(x) for x in found], 90)}
        figures["festival_vs_sound"][v] = out
    return figures
