"""Part 4 of the stream step: avspeechd with many streams queued behind each other.

`streams` control clients each open a stream (in turn, so that they queue in that order)
and feed it an answer as a chat model would, stalls included, all at once; the first is
spoken while the others wait with their text piling up in their buffers. For `window_s` the
server's CPU time and memory are sampled every 0.25 s; then everything is stopped. CPU is
given as a share of one core, for the time the feeders were sending and for the rest of the
window (one stream speaking, the others waiting)."""
import threading
import time

import stream_server
import token_feeder

SAMPLE_S = 0.25


class Sampler(threading.Thread):
    def __init__(self, server):
        super().__init__(daemon=True)
        self.server = server
        self.samples = []  # (monotonic s, cpu s, VmRSS kB)
        self._stopping = threading.Event()

    def run(self):
        while not self._stopping.is_set():
            self.samples.append((time.monotonic(), self.server.cpu_s(), self.server.memory_kb()["VmRSS"]))
            self._stopping.wait(SAMPLE_S)

    def finish(self):
        self._stopping.set()
        self.join()

    def cpu_percent(self, start, end):
        inside = [s for s in self.samples if start <= s[0] <= end]
        if len(inside) < 2 or inside[-1][0] <= inside[0][0]:
            return float("nan")
        return 100.0 * (inside[-1][1] - inside[0][1]) / (inside[-1][0] - inside[0][0])


def run(server, answers, streams, window_s, seed, series_path, log):
    time.sleep(0.5)
    idle_kb = server.memory_kb()["VmRSS"]
    connections = [server.connect("bench stream load %d" % i) for i in range(streams)]
    try:
        feeders = []
        for i, connection in enumerate(connections):
            fragments, _ = token_feeder.schedule(answers[i % len(answers)], token_feeder.rng_for(seed + 7, i),
                                                 token_feeder.Shape())
            feeders.append(token_feeder.StreamFeeder(connection, fragments))
        sampler = Sampler(server)
        sampler.start()
        started = time.monotonic()
        for f in feeders:  # one after the other: each is queued behind the one before
            f.start()
            token_feeder.run_feeders([f], lambda: f.utterance is not None or f.error is not None, 10)
        token_feeder.run_feeders(feeders, lambda: time.monotonic() - started >= window_s, window_s + 30)
        ended = time.monotonic()
        sampler.finish()
        sent_ns = [max(t for t in f.sent_ns if t) for f in feeders if any(f.sent_ns)]
        fed = max(sent_ns) / 1e9 if len(sent_ns) == len(feeders) and all(not f.sending() for f in feeders) else None
        stream_server.request(connections[0], 10_000_000, lambda r: r.stop.SetInParent())
        memory = server.memory_kb()
    finally:
        for c in connections:
            c.close()
    with open(series_path, "w") as f:
        for t, cpu, rss in sampler.samples:
            f.write("%.3f %.4f %.1f\n" % (t - started, cpu, rss / 1024))
    rss = sorted(s[2] for s in sampler.samples)
    feeding_end = fed if fed is not None else ended
    return {
        "streams": streams, "window_s": round(ended - started, 2),
        "feeding_s": round(feeding_end - started, 2) if fed is not None else None,
        "all_text_sent": fed is not None,
        "cpu_percent_feeding": sampler.cpu_percent(started, feeding_end),
        "cpu_percent_after_feeding": sampler.cpu_percent(feeding_end, ended) if fed is not None else None,
        "cpu_percent_window": sampler.cpu_percent(started, ended),
        "vm_rss_idle_kb": idle_kb, "vm_rss_p50_kb": rss[len(rss) // 2], "vm_rss_max_kb": rss[-1],
        "vm_hwm_kb": memory["VmHWM"],
        "refusals": sum(f.refusals for f in feeders),
        "errors": [f.error for f in feeders if f.error],
        "accepted": sum(1 for f in feeders if f.utterance is not None),
        "heard": sum(1 for f in feeders if "STARTED" in f.events),
        "finished": sum(1 for f in feeders if "FINISHED" in f.events),
        "fragments": sum(len(f.fragments) for f in feeders),
        "series": series_path,
    }
