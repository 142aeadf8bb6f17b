"""The fleet benchmark: N avspeechd kiosks on the virtual sink, all on one Mosquitto broker
on loopback, commanded with one message on the fleet topic. It measures

  - how far apart the kiosks start: the spread of their STARTED times (each kiosk's own
    anchor time, on this machine's one steady clock, so they compare directly), for a
    command run on arrival and for one with a startAt time;
  - the broker's round trip: a QoS 1 publish until it comes back to its own subscriber;
  - memory per kiosk process (RSS and PSS: shared libraries and eSpeak NG's data counted
    once across the kiosks in PSS).

Uses Debian's python3-paho-mqtt as the script's MQTT client."""
import datetime
import json
import os
import shutil
import socket
import statistics
import subprocess
import tempfile
import threading
import time
import uuid

import paho.mqtt.client as paho

PREFIX = "avspeech"


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def percentile(values, p):
    ordered = sorted(values)
    if not ordered:
        return float("nan")
    k = (len(ordered) - 1) * p / 100.0
    low, high = int(k), min(int(k) + 1, len(ordered) - 1)
    return ordered[low] + (ordered[high] - ordered[low]) * (k - low)


def spread_figures(times_ns, reference_ns=None):
    """times_ns: kiosk -> STARTED server time. Offsets from the reference (the median when none)."""
    values = list(times_ns.values())
    reference = reference_ns if reference_ns is not None else statistics.median(values)
    offsets_ms = [(t - reference) / 1e6 for t in values]
    absolute = [abs(o) for o in offsets_ms]
    return {"kiosks": len(values), "spread_ms": (max(values) - min(values)) / 1e6,
            "abs_offset_ms": {"p50": percentile(absolute, 50), "p99": percentile(absolute, 99), "max": max(absolute)},
            "offsets_ms": offsets_ms}


class Fleet:
    """The script's side: one paho connection that sees every status and event."""

    def __init__(self, port):
        self.lock = threading.Condition()
        self.statuses, self.events, self.echoes = {}, [], {}
        self.client = paho.Client(client_id="bench-" + uuid.uuid4().hex[:8], clean_session=True)
        self.client.on_message = self._on_message
        self.client.connect("127.0.0.1", port, keepalive=30)
        self.client.subscribe([(PREFIX + "/kiosk/+/status", 1), (PREFIX + "/kiosk/+/events", 1), ("bench/echo", 1)])
        self.client.loop_start()

    def _on_message(self, client, userdata, message):
        now = time.monotonic_ns()
        with self.lock:
            if message.topic == "bench/echo":
                self.echoes[message.payload.decode()] = now
            elif message.topic.endswith("/status") and message.payload:
                status = json.loads(message.payload)
                self.statuses[status["kiosk"]] = status
            elif message.topic.endswith("/events"):
                self.events.append(json.loads(message.payload))
            self.lock.notify_all()

    def wait(self, predicate, seconds):
        deadline = time.monotonic() + seconds
        with self.lock:
            while not predicate():
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                self.lock.wait(left)
        return True

    def online(self):
        return sorted(k for k, s in self.statuses.items() if s.get("online"))

    def round_trip_ms(self):
        token = uuid.uuid4().hex
        sent = time.monotonic_ns()
        self.client.publish("bench/echo", token, qos=1)
        if not self.wait(lambda: token in self.echoes, 5):
            raise RuntimeError("the broker did not echo a message within 5 s")
        return (self.echoes[token] - sent) / 1e6

    def speak(self, text, start_at=None):
        command = {"id": "bench-" + uuid.uuid4().hex[:12], "request": {"speak": {"text": text}}}
        if start_at is not None:
            command["startAt"] = start_at.isoformat().replace("+00:00", "Z")
        self.client.publish(PREFIX + "/fleet/command", json.dumps(command), qos=1)
        return command["id"]

    def started_times(self, command_id, kiosks, seconds=60):
        def started():
            return {e["kiosk"]: int(e["utteranceEvent"]["serverTimeNs"]) for e in self.events
                    if e.get("commandId") == command_id and e.get("utteranceEvent", {}).get("kind") == "STARTED"}
        self.wait(lambda: len(started()) >= kiosks, seconds)
        with self.lock:
            return started()

    def finished(self, command_id, kiosks, seconds=60):
        def count():
            return sum(1 for e in self.events if e.get("commandId") == command_id and
                       e.get("utteranceEvent", {}).get("kind") in ("FINISHED", "CANCELLED", "FAILED"))
        return self.wait(lambda: count() >= kiosks, seconds)

    def close(self):
        self.client.loop_stop()
        self.client.disconnect()


def memory_kb(pid):
    figures = {}
    with open("/proc/%d/status" % pid) as f:
        for line in f:
            if line.startswith(("VmRSS:", "VmHWM:")):
                figures[line.split(":")[0]] = int(line.split()[1])
    try:
        with open("/proc/%d/smaps_rollup" % pid) as f:
            for line in f:
                if line.startswith("Pss:"):
                    figures["Pss"] = int(line.split()[1])
    except OSError:
        pass
    return figures


def run(daemon, out_dir, kiosks=100, rounds=5, lead_ms=1500, log=print):
    """Returns the figures; leaves the broker's and kiosks' logs in out_dir."""
    os.makedirs(out_dir, exist_ok=True)
    mosquitto = shutil.which("mosquitto") or "/usr/sbin/mosquitto"
    port = free_port()
    work = tempfile.mkdtemp(prefix="avspeech-fleet-bench-")
    os.chmod(work, 0o755)
    conf = os.path.join(work, "mosquitto.conf")
    with open(conf, "w") as f:
        f.write("listener %d 127.0.0.1\nallow_anonymous true\npersistence false\nmax_connections -1\n" % port)
    broker = subprocess.Popen([mosquitto, "-c", conf], stdout=subprocess.DEVNULL,
                              stderr=open(os.path.join(out_dir, "broker.log"), "w"))
    processes = []
    fleet = None
    try:
        time.sleep(0.3)
        fleet = Fleet(port)
        started = time.monotonic()
        for i in range(kiosks):
            name = "k%03d" % i
            processes.append(subprocess.Popen(
                [daemon, "--output", "virtual", "--listen", "127.0.0.1:0", "--web-listen", "none", "--log-level", "warning",
                 "--mqtt-broker", "mqtt://127.0.0.1:%d" % port, "--mqtt-kiosk", name, "--mqtt-group", "bench"],
                stdout=subprocess.DEVNULL, stderr=open(os.path.join(out_dir, "kiosk-%s.log" % name), "w")))
        if not fleet.wait(lambda: len(fleet.online()) >= kiosks, 120):
            raise RuntimeError("only %d of %d kiosks came online" % (len(fleet.online()), kiosks))
        online_s = time.monotonic() - started
        log("  fleet: %d kiosks online after %.1f s" % (kiosks, online_s))
        time.sleep(1.0)  # let start-up settle
        round_trips = [fleet.round_trip_ms() for _ in range(20)]
        immediate, scheduled = [], []
        for r in range(rounds):
            command = fleet.speak("Round %d." % (r + 1))
            times = fleet.started_times(command, kiosks)
            fleet.finished(command, kiosks)
            immediate.append(spread_figures(times))
            start_wall = datetime.datetime.now(datetime.timezone.utc) + datetime.timedelta(milliseconds=lead_ms)
            target_ns = time.monotonic_ns() + lead_ms * 1_000_000  # the same instant on the steady clock
            command = fleet.speak("Together %d." % (r + 1), start_wall)
            times = fleet.started_times(command, kiosks)
            fleet.finished(command, kiosks)
            scheduled.append(spread_figures(times, target_ns))
            log("  round %d: on arrival spread %.2f ms; startAt spread %.3f ms, |offset| max %.3f ms (%d kiosks)" % (
                r + 1, immediate[-1]["spread_ms"], scheduled[-1]["spread_ms"], scheduled[-1]["abs_offset_ms"]["max"],
                scheduled[-1]["kiosks"]))
        memory = [memory_kb(p.pid) for p in processes]
    finally:
        if fleet:
            fleet.close()
        for p in processes:
            p.terminate()
        for p in processes:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
        broker.terminate()
        broker.wait()
        shutil.rmtree(work, ignore_errors=True)

    def pooled(samples, key):
        values = [o for s in samples for o in s[key]] if key == "offsets_ms" else [s[key] for s in samples]
        return values

    scheduled_offsets = pooled(scheduled, "offsets_ms")
    with open(os.path.join(out_dir, "startat-offsets.dat"), "w") as f:
        for value in scheduled_offsets:
            f.write("%.6f\n" % value)
    absolute = [abs(v) for v in scheduled_offsets]
    arrival_spreads = pooled(immediate, "spread_ms")
    rss = [m.get("VmRSS", 0) / 1024 for m in memory]
    pss = [m.get("Pss", 0) / 1024 for m in memory]
    return {
        "kiosks": kiosks, "rounds": rounds, "lead_ms": lead_ms, "online_after_s": online_s,
        "broker_round_trip_ms": {"p50": percentile(round_trips, 50), "p99": percentile(round_trips, 99),
                                 "max": max(round_trips)},
        "on_arrival_spread_ms": {"p50": percentile(arrival_spreads, 50), "max": max(arrival_spreads)},
        "start_at": {"spread_ms": {"p50": percentile(pooled(scheduled, "spread_ms"), 50),
                                   "max": max(pooled(scheduled, "spread_ms"))},
                     "abs_offset_ms": {"p50": percentile(absolute, 50), "p99": percentile(absolute, 99),
                                       "max": max(absolute)},
                     "offsets_file": os.path.join(out_dir, "startat-offsets.dat")},
        "memory_per_kiosk_mb": {"rss_p50": percentile(rss, 50), "rss_max": max(rss), "pss_p50": percentile(pss, 50),
                                "pss_total": sum(pss)},
    }
