"""Runs one sync session: a server on the virtual sink (keeping its truth record), a
timeline recorder, and headless displays of several kinds, each drawing as fast as it can
with random 28-117 ms stalls; a control client speaks a text; then everything is stopped
and the files are left in the session's directory for sync_analysis.py:

  truth.jsonl              the virtual DAC's record (avspeechd --truth-log)
  timelines.jsonl          the server's timelines, as a display received them
  frames-NAME.jsonl        each display's frame log
  session.json             what ran: displays, their clock offsets, the server's drift
"""
import json
import os
import shutil
import signal
import subprocess
import time

# Display kinds: how each one reaches the server, and how its local clock differs.
NAMESPACE_OFFSET_S = 1000


class Binaries:
    def __init__(self, build_dir, source_dir):
        self.daemon = os.path.join(build_dir, "server", "daemon", "avspeechd")
        self.cli = os.path.join(build_dir, "client", "cli", "avspeech")
        self.display = os.path.join(build_dir, "client", "display", "avspeech-display")
        self.proxy = os.path.join(build_dir, "bench", "sync", "avspeech_jitter_proxy")
        self.generated = os.path.join(build_dir, "client", "python", "generated")
        self.recorder = os.path.join(source_dir, "bench", "sync", "record_timelines.py")
        self.data_dir = os.path.join(source_dir, "data")
        self.browser_driver = os.path.join(source_dir, "bench", "web", "browser_display.mjs")

# Browser display kinds: the page's size in CSS pixels (one canvas pixel each).
BROWSER_SIZES = {"browser": (640, 480), "browser-1080": (1920, 1080), "browser-photo-1080": (1920, 1080)}
BROWSER_QUERIES = {"browser-photo-1080": "&face=photo"}  # beyond the display's name


def browser_local_minus_true_ns(info_path):
    """The page's clock (performance.now()) is chromium's CLOCK_MONOTONIC counted from the
    page's time origin, which the page gives as wall-clock time; so the page's time minus
    the server's (CLOCK_MONOTONIC) is (CLOCK_REALTIME - CLOCK_MONOTONIC) - time origin,
    exact to the origin's resolution (a few microseconds)."""
    with open(info_path) as f:
        origin_ns = round(json.load(f)["time_origin_ms"] * 1e6)
    wall_minus_monotonic = time.clock_gettime_ns(time.CLOCK_REALTIME) - time.clock_gettime_ns(time.CLOCK_MONOTONIC)
    return wall_minus_monotonic - origin_ns


def time_namespaces_work():
    """unshare -T needs a kernel with time namespaces and the right to create one."""
    if not shutil.which("unshare"):
        return False
    probe = subprocess.run(["unshare", "-T", "--monotonic", str(NAMESPACE_OFFSET_S), "--fork", "/bin/true"],
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return probe.returncode == 0


def wait_for_file(path, process, seconds=20):
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if os.path.exists(path):
            with open(path) as f:
                text = f.read().strip()
            if text:
                return text.splitlines()[0]
        if process.poll() is not None:
            raise RuntimeError("%s exited (status %s) before writing %s" % (process.args[0], process.returncode, path))
        time.sleep(0.05)
    raise RuntimeError("%s did not write %s within %d s" % (process.args[0], path, seconds))


def stop(process, seconds=10):
    if process.poll() is None:
        process.send_signal(signal.SIGTERM)
    try:
        process.wait(timeout=seconds)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()


def say_with_cli(binaries, address, text):
    """How a session speaks unless told otherwise: one `avspeech say --wait`."""
    say = subprocess.run([binaries.cli, "say", text, "--wait", "--server", address], stdout=subprocess.PIPE,
                         stderr=subprocess.STDOUT, text=True)
    if say.returncode != 0:
        raise RuntimeError("avspeech say failed (%d): %s" % (say.returncode, say.stdout[-2000:]))


def process_cpu_s(pid):
    """User + system CPU seconds of a running process, all its threads (/proc/PID/stat)."""
    with open("/proc/%d/stat" % pid) as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def run_session(binaries, directory, displays, text, drift_ppm=0.0, latency_ms=50, seed=1, settle_s=3.0,
                log=print, speaker=say_with_cli, server_args=(), server_env=None):
    """displays: list of (name, kind) with kind in "loopback", "namespace", "proxy".
    speaker(binaries, address, text) speaks the text and returns once it has been heard.
    server_args and server_env: more of avspeechd's options, and its environment (a live
    input: live_source.py)."""
    os.makedirs(directory, exist_ok=True)
    processes = []
    logs = open(os.path.join(directory, "processes.log"), "w")

    def start(command, name, env=None):
        logs.write("$ %s\n" % " ".join(command))
        logs.flush()
        p = subprocess.Popen(command, stdout=logs, stderr=logs, env=env)
        processes.append((name, p))
        return p

    port_file = os.path.join(directory, "server.port")
    for stale in [port_file] + [os.path.join(directory, f) for f in os.listdir(directory)]:
        if os.path.isfile(stale) and not stale.endswith("processes.log"):
            os.remove(stale)
    server = start([binaries.daemon, "--output", "virtual", "--listen", "127.0.0.1:0", "--port-file", port_file,
                    "--web-listen", "127.0.0.1:0",
                    "--virtual-latency-ms", str(latency_ms), "--virtual-drift-ppm", str(drift_ppm),
                    "--truth-log", os.path.join(directory, "truth.jsonl"), "--data-dir", binaries.data_dir,
                    "--log-level", "warning"] + list(server_args), "server", server_env)
    try:
        port = int(wait_for_file(port_file, server))
        address = "127.0.0.1:%d" % port
        with open(port_file) as f:
            web_port = next(int(line.split()[1]) for line in f if line.startswith("web "))
        recorder = start(["/usr/bin/python3", binaries.recorder, "--server", address, "--out",
                          os.path.join(directory, "timelines.jsonl"), "--generated", binaries.generated], "recorder")
        session = {"drift_ppm": drift_ppm, "latency_ms": latency_ms, "text_characters": len(text), "displays": []}
        browsers = []
        for index, (name, kind) in enumerate(displays):
            target = address
            prefix = []
            offset_ns = 0
            if kind == "proxy":
                proxy_port_file = os.path.join(directory, "proxy-%s.port" % name)
                proxy = start([binaries.proxy, "--to", address, "--port-file", proxy_port_file, "--max-delay-ms", "20",
                               "--seed", str(seed + 100 + index)], "proxy " + name)
                target = "127.0.0.1:%s" % wait_for_file(proxy_port_file, proxy)
            elif kind in BROWSER_SIZES:
                width, height = BROWSER_SIZES[kind]
                info = os.path.join(directory, "browser-%s.json" % name)
                query = "?name=bench+%s%s" % (name, BROWSER_QUERIES.get(kind, ""))
                start(["node", binaries.browser_driver, "--url", "http://127.0.0.1:%d/%s" % (web_port, query),
                       "--width", str(width), "--height", str(height),
                       "--frames", os.path.join(directory, "frames-%s.jsonl" % name), "--info", info], "display " + name)
                session["displays"].append({"name": name, "kind": kind, "browser_info": info})
                browsers.append((info + ".ready", processes[-1][1]))
                continue
            elif kind == "namespace":
                prefix = ["unshare", "-T", "--monotonic", str(NAMESPACE_OFFSET_S), "--fork", "--kill-child=SIGTERM"]
                offset_ns = NAMESPACE_OFFSET_S * 1_000_000_000
            start(prefix + [binaries.display, "--headless", "--simulate-stalls", "--seed", str(seed + index),
                            "--server", target, "--name", "bench " + name, "--data-dir", binaries.data_dir,
                            "--frame-log", os.path.join(directory, "frames-%s.jsonl" % name),
                            "--log-level", "warning"], "display " + name)
            session["displays"].append({"name": name, "kind": kind, "local_minus_true_ns": offset_ns})
        for ready, process in browsers:  # chromium started, the page connected and drawing
            wait_for_file(ready, process, 90)
        time.sleep(settle_s)  # connections made, clock estimates settled
        log("  speaking %d characters to %d display(s)%s" %
            (len(text), len(displays), " with the sink drifting %+g ppm" % drift_ppm if drift_ppm else ""))
        started, cpu_before = time.monotonic(), process_cpu_s(server.pid)
        speaker(binaries, address, text)
        session["speech_seconds"] = time.monotonic() - started
        # avspeechd's CPU while it spoke (or, with a live input, listened and played), in cores
        session["server_cpu_share"] = (process_cpu_s(server.pid) - cpu_before) / session["speech_seconds"]
        time.sleep(1.0)  # the last frames after the end
        for name, p in processes:
            if p is not server and p is not recorder:
                stop(p)
        stop(recorder)
        stop(server)
        for entry in session["displays"]:
            if "browser_info" in entry:
                entry["local_minus_true_ns"] = browser_local_minus_true_ns(entry["browser_info"])
        if server.returncode != 0:
            raise RuntimeError("avspeechd exited with status %d (see %s)" % (server.returncode, logs.name))
        with open(os.path.join(directory, "session.json"), "w") as f:
            json.dump(session, f, indent=1)
        return session
    finally:
        for _, p in processes:
            stop(p, 3)
        logs.close()
