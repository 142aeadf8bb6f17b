"""The sync error of every frame a display drew, against the truth: what the virtual DAC
actually played at the instant the frame was seen (the server's --truth-log).

For a frame the display logged at local instant L (the instant it will be seen: its local
steady clock plus its display latency) with audio position P of utterance U:
    true instant  T = L - (the display's local clock - the server's clock), known exactly
                  here: 0 on this machine, +1000 s inside the time namespace;
    true position Q = the sample of U at the DAC at T, from the device's record;
    error         = P - Q, in ms (positive: the face is ahead of the sound).
Q is taken from the record's run of U nearest to T and extended linearly beyond it, so
that a display still showing U just after its last sample (or already before its first)
gets a true, signed error instead of being skipped.
"""
import bisect
import json
import math


def percentile(values, p):
    """Nearest-rank percentile of a list (p in 0..100)."""
    if not values:
        return float("nan")
    ordered = sorted(values)
    rank = max(1, math.ceil(p / 100.0 * len(ordered)))
    return ordered[min(rank, len(ordered)) - 1]


class Truth:
    """The virtual DAC's record: device frame f is heard at start + latency + f / rate."""

    def __init__(self, path):
        with open(path) as f:
            header = json.loads(f.readline())
            runs = [json.loads(line) for line in f if line.strip()]
        self.start_ns = header["start_ns"]
        self.latency_ns = header["latency_ns"]
        self.frames_per_second = header["frames_per_second"]
        self.sample_rate = header["sample_rate"]
        self.first_frames = [r["device_frame"] for r in runs]
        self.runs = runs
        self.runs_of = {}
        for index, r in enumerate(runs):
            if r["utterance"]:
                self.runs_of.setdefault(r["utterance"], []).append(index)

    def device_frame_at(self, t_ns):
        return math.floor((t_ns - self.start_ns - self.latency_ns) * self.frames_per_second / 1e9)

    def heard_at(self, t_ns):
        """(utterance, sample) at the DAC at t; utterance 0 = silence or nothing yet."""
        frame = self.device_frame_at(t_ns)
        i = bisect.bisect_right(self.first_frames, frame) - 1
        if i < 0 or frame >= self.runs[i]["device_frame"] + self.runs[i]["frames"]:
            return 0, None
        r = self.runs[i]
        if not r["utterance"]:
            return 0, None
        return r["utterance"], r["position"] + frame - r["device_frame"]

    def position_of(self, utterance, t_ns):
        """The sample of `utterance` at the DAC at t, extended from its nearest run."""
        indices = self.runs_of.get(utterance)
        if not indices:
            return None
        frame = self.device_frame_at(t_ns)
        starts = [self.runs[i]["device_frame"] for i in indices]
        k = bisect.bisect_right(starts, frame) - 1
        r = self.runs[indices[max(k, 0)]]
        return r["position"] + frame - r["device_frame"]

    def utterance_span_ns(self):
        """Server times of the first and the last utterance sample at the DAC."""
        played = [r for r in self.runs if r["utterance"]]
        if not played:
            return None
        to_ns = lambda f: self.start_ns + self.latency_ns + f * 1e9 / self.frames_per_second
        return to_ns(played[0]["device_frame"]), to_ns(played[-1]["device_frame"] + played[-1]["frames"])


class Timelines:
    """The viseme spans of every utterance, as the server published them."""

    def __init__(self, path):
        self.spans = {}
        with open(path) as f:
            for line in f:
                chunk = json.loads(line)
                self.spans.setdefault(chunk["utterance"], []).extend(
                    (start, start + duration, name) for name, start, duration in chunk["visemes"])
        for spans in self.spans.values():
            spans.sort()
        self.starts = {u: [s[0] for s in spans] for u, spans in self.spans.items()}

    def viseme_at(self, utterance, position):
        spans = self.spans.get(utterance, [])
        i = bisect.bisect_right(self.starts.get(utterance, []), position) - 1
        if i >= 0 and position < spans[i][1]:
            return spans[i][2]
        return "sil"


def analyse_display(frames_path, local_minus_true_ns, truth, timelines, target_ms, series_path=None):
    """Figures for one display; writes "seconds error_ms" lines to series_path for plots."""
    ms_per_sample = 1000.0 / truth.sample_rate
    span = truth.utterance_span_ns()
    origin_ns = span[0] if span else truth.start_ns
    errors, viseme_checked, viseme_equal = [], 0, 0
    frames = stopped_while_heard = unknown_utterance = 0
    series = open(series_path, "w") if series_path else None
    with open(frames_path) as f:
        for line in f:
            try:
                frame = json.loads(line)
            except ValueError:
                continue  # the last line of a display stopped mid-write
            frames += 1
            true_ns = frame["local_ns"] - local_minus_true_ns
            heard_utterance, heard_position = truth.heard_at(true_ns)
            if frame["state"] != "playing" or not frame["utterance"]:
                if heard_utterance:
                    stopped_while_heard += 1
                continue
            true_position = truth.position_of(frame["utterance"], true_ns)
            if true_position is None:
                unknown_utterance += 1
                continue
            error_ms = (frame["position"] - true_position) * ms_per_sample
            errors.append(error_ms)
            if series:
                series.write("%.4f %.4f\n" % ((true_ns - origin_ns) / 1e9, error_ms))
            if heard_utterance == frame["utterance"]:
                viseme_checked += 1
                if frame["viseme"] == timelines.viseme_at(heard_utterance, heard_position):
                    viseme_equal += 1
    if series:
        series.close()
    magnitudes = [abs(e) for e in errors]
    return {
        "frames": frames,
        "frames_playing": len(errors),
        "p50_ms": percentile(magnitudes, 50),
        "p99_ms": percentile(magnitudes, 99),
        "max_ms": max(magnitudes) if magnitudes else float("nan"),
        "mean_signed_ms": sum(errors) / len(errors) if errors else float("nan"),
        "target_ms": target_ms,
        # Every frame follows a stall (--simulate-stalls sleeps 28-117 ms between frames).
        "frames_over_target": sum(1 for m in magnitudes if m > target_ms),
        "frames_over_1ms": sum(1 for m in magnitudes if m > 1.0),
        "viseme_frames": viseme_checked,
        "viseme_equal_share": viseme_equal / viseme_checked if viseme_checked else float("nan"),
        "frames_still_while_heard": stopped_while_heard,
        "frames_of_unknown_utterance": unknown_utterance,
    }
