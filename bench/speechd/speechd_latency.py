#!/usr/bin/python3
"""From spd-say to the first sample at the DAC: speech-dispatcher through sd_avspeech (to
avspeechd) against speech-dispatcher's own eSpeak NG module, on this machine, in one run.

Both play into one PulseAudio null sink (tests/scripts/start-pulseaudio.sh): avspeechd through
PortAudio, speech-dispatcher's espeak-ng module through speech-dispatcher's own pulse output.
A recorder on the sink's monitor finds where each utterance's sound begins. The recorder's own
delay (and eSpeak NG's lead-in before its first loud sample) is measured on avspeech, whose
BEGIN comes when its audio clock says the first sample is at the DAC (within 0.3 ms,
tests/test_speech_dispatcher.cpp): first sample at the DAC = sound found - that delay, for both.

  bench/speechd/speechd_latency.py --build-dir build [--runs 10]

Prints one line per figure and, with --json FILE, writes them there.
"""
import argparse
import json
import os
import shutil
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time

RATE = 22050
BLOCK = 64          # frames per read: 2.9 ms
THRESHOLD = 500     # |sample| that counts as sound (eSpeak NG's speech peaks near 20000)
TEXT = "Hello from the desktop."
SOURCE_DIR = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(SOURCE_DIR, "bench", "sync"))
from live_source import start_private_pulseaudio  # noqa: E402


def now_ns():
    return time.clock_gettime_ns(time.CLOCK_MONOTONIC)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_pulseaudio():
    os.environ.update(start_private_pulseaudio())
    return os.environ.get("AVSPEECH_PULSE_SINK", "avspeech_null")


class Recorder:
    """The sink's monitor, read in small blocks, each stamped when it was read."""

    def __init__(self, sink):
        self.process = subprocess.Popen(
            ["parec", "--raw", "--format=s16le", "--rate=%d" % RATE, "--channels=1", "--latency-msec=2",
             "-d", sink + ".monitor"], stdout=subprocess.PIPE)
        self.lock = threading.Lock()
        self.blocks = []  # (read time ns, max |sample| in the block, the block's samples)
        self.thread = threading.Thread(target=self.run, daemon=True)
        self.thread.start()

    def run(self):
        size = BLOCK * 2
        while True:
            data = self.process.stdout.read(size)
            if not data:
                return
            t = now_ns()
            samples = memoryview(data).cast("h")
            with self.lock:
                self.blocks.append((t, samples.tolist()))
                if len(self.blocks) > 20000:
                    del self.blocks[:10000]

    def onset_after(self, t0_ns, limit_s=10):
        """The time of the first loud sample read after t0 (the block's read time less the
        samples after it in the block)."""
        deadline = time.time() + limit_s
        while time.time() < deadline:
            with self.lock:
                for t, samples in self.blocks:
                    if t < t0_ns:
                        continue
                    for i, x in enumerate(samples):
                        if abs(x) > THRESHOLD:
                            return t - (len(samples) - i) * 1_000_000_000 // RATE
            time.sleep(0.01)
        return None

    def quiet_since(self, seconds):
        with self.lock:
            recent = [b for b in self.blocks if b[0] > now_ns() - int(seconds * 1e9)]
        return recent and all(abs(x) <= THRESHOLD for _, s in recent for x in s)

    def stop(self):
        self.process.terminate()
        self.process.wait()


def wait_quiet(recorder):
    for _ in range(200):
        if recorder.quiet_since(0.3):
            return
        time.sleep(0.05)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--build-dir", default="build")
    parser.add_argument("--runs", type=int, default=10)
    parser.add_argument("--device-latency-ms", type=int, default=0,
                        help="avspeechd's suggested PortAudio latency (0: the device's default low latency)")
    parser.add_argument("--json")
    args = parser.parse_args()
    build = os.path.abspath(args.build_dir)
    module = os.path.join(build, "client/speechd/sd_avspeech")
    daemon = os.path.join(build, "server/daemon/avspeechd")
    for program in (module, daemon, "/usr/bin/speech-dispatcher", "/usr/bin/spd-say",
                    "/usr/lib/speech-dispatcher-modules/sd_espeak-ng"):
        if not os.path.exists(program):
            sys.exit("speechd_latency: %s is missing (build the tree; deploy/install-deps.sh installs the rest)" % program)

    sink = start_pulseaudio()
    work = tempfile.mkdtemp(prefix="avspeech-speechd-latency-")
    processes = []
    try:
        port = free_port()
        processes.append(subprocess.Popen([daemon, "--listen", "127.0.0.1:%d" % port, "--web-listen", "none",
                                           "--output", "portaudio", "--device-latency-ms", str(args.device_latency_ms),
                                           "--log-level", "warning"],
                                          stderr=open(os.path.join(work, "avspeechd.log"), "w")))
        with open(os.path.join(work, "avspeech.conf"), "w") as f:
            f.write("server = 127.0.0.1:%d\n" % port)
        shutil.copy("/etc/speech-dispatcher/modules/espeak-ng.conf", os.path.join(work, "espeak-ng.conf"))
        with open(os.path.join(work, "speechd.conf"), "w") as f:
            f.write('AddModule "avspeech" "%s" "%s/avspeech.conf"\n' % (module, work))
            f.write('AddModule "espeak-ng" "sd_espeak-ng" "%s/espeak-ng.conf"\n' % work)
            f.write('DefaultModule avspeech\nAudioOutputMethod "pulse"\nLogLevel 3\n')
        os.mkdir(os.path.join(work, "log"))
        sock = os.path.join(work, "sock")
        processes.append(subprocess.Popen(
            ["/usr/bin/speech-dispatcher", "--run-single", "--timeout", "0", "--communication-method", "unix_socket",
             "--socket-path", sock, "--config-dir", work, "--log-dir", os.path.join(work, "log"),
             "--pid-file", os.path.join(work, "pid")], stderr=subprocess.DEVNULL))
        for _ in range(100):
            if os.path.exists(sock):
                break
            time.sleep(0.1)
        os.environ["SPEECHD_ADDRESS"] = "unix_socket:" + sock
        recorder = Recorder(sink)
        time.sleep(1)

        import speechd
        client = speechd.SSIPClient("avspeech-latency", autospawn=False)
        figures = {}
        results = {"avspeech": {"begin": [], "sound": [], "spd_say_sound": []},
                   "espeak-ng": {"begin": [], "sound": [], "spd_say_sound": []}}
        for run in range(args.runs + 1):  # the first run of each warms its module up, and is not counted
            for name in ("avspeech", "espeak-ng"):
                client.set_output_module(name)
                begun = threading.Event()
                begin_at = []

                def on_event(kind, _begun=begun, _at=begin_at):
                    if kind == speechd.CallbackType.BEGIN:
                        _at.append(now_ns())
                        _begun.set()
                wait_quiet(recorder)
                t0 = now_ns()
                client.speak(TEXT, callback=on_event, event_types=(speechd.CallbackType.BEGIN,))
                sound = recorder.onset_after(t0)
                begun.wait(10)
                wait_quiet(recorder)
                t1 = now_ns()
                subprocess.run(["spd-say", "-w", "-o", name, TEXT], check=True)
                spd_sound = recorder.onset_after(t1)
                if run == 0 or sound is None or spd_sound is None or not begin_at:
                    continue
                results[name]["begin"].append((begin_at[0] - t0) / 1e6)
                results[name]["sound"].append((sound - t0) / 1e6)
                results[name]["spd_say_sound"].append((spd_sound - t1) / 1e6)
        client.close()
        recorder.stop()

        # The recorder's delay and eSpeak NG's lead-in: avspeech's sound found after its BEGIN
        # (its first sample at the DAC).
        delay = statistics.median(s - b for s, b in zip(results["avspeech"]["sound"], results["avspeech"]["begin"]))
        figures["recorder_delay_and_lead_in_ms"] = delay
        for name, r in results.items():
            figures[name] = {
                "runs": len(r["sound"]),
                "speak_to_begin_ms_median": statistics.median(r["begin"]),
                "speak_to_dac_ms_median": statistics.median(r["sound"]) - delay,
                "spd_say_to_dac_ms_median": statistics.median(r["spd_say_sound"]) - delay,
                "spd_say_to_dac_ms_max": max(r["spd_say_sound"]) - delay,
            }
        print("speechd latency: recorder delay + eSpeak NG lead-in (avspeech sound after its BEGIN): %.1f ms" % delay)
        for name in ("avspeech", "espeak-ng"):
            f = figures[name]
            print("speechd latency: %-9s %2d runs: spd-say -> first sample at the DAC median %.1f ms (max %.1f); "
                  "speak() -> DAC %.1f ms; speak() -> BEGIN %.1f ms"
                  % (name, f["runs"], f["spd_say_to_dac_ms_median"], f["spd_say_to_dac_ms_max"],
                     f["speak_to_dac_ms_median"], f["speak_to_begin_ms_median"]))
        if args.json:
            with open(args.json, "w") as out:
                json.dump(figures, out, indent=1)
    finally:
        for p in processes:
            p.terminate()
        for p in processes:
            p.wait()
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
