"""What the figures were measured on: they mean little without it."""
import datetime
import os
import platform
import subprocess
import time


def _first(path, prefix):
    try:
        with open(path) as f:
            for line in f:
                if line.startswith(prefix):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "unknown"


def load_average():
    try:
        with open("/proc/loadavg") as f:
            return " ".join(f.read().split()[:3])
    except OSError:
        return "unknown"


def _cpu_times():
    """(idle, total) jiffies of all CPUs: idle includes iowait, total is user to steal."""
    with open("/proc/stat") as f:
        fields = [int(v) for v in f.readline().split()[1:9]]
    return fields[3] + fields[4], sum(fields)


def idle_share(seconds=0.5):
    """The share of all CPUs' time that was idle over the next `seconds`: what other work
    leaves to a step about to start. (The 1-minute load average says what ran over the last
    minutes: after the fleet step's 100 kiosks it stays high for minutes once they are gone.)"""
    try:
        idle0, total0 = _cpu_times()
        time.sleep(seconds)
        idle1, total1 = _cpu_times()
    except (OSError, ValueError, IndexError):
        return None
    return round((idle1 - idle0) / (total1 - total0), 3) if total1 > total0 else None


def now():
    return datetime.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z")


def describe():
    memory_kb = _first("/proc/meminfo", "MemTotal").split()[0]
    espeak = subprocess.run(["espeak-ng", "--version"], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    return {
        "date": now(),
        "nproc": os.cpu_count(),
        "cpu_model": _first("/proc/cpuinfo", "model name"),
        "memory_gib": round(int(memory_kb) / 1024 / 1024, 1) if memory_kb.isdigit() else "unknown",
        "kernel": "%s %s %s" % (platform.system(), platform.release(), platform.machine()),
        "os": _os_release(),
        "espeak_ng": _espeak_version(espeak.stdout) if espeak.returncode == 0 else "unknown",
        "load_average_start": load_average(),
    }


def _os_release():
    try:
        with open("/etc/os-release") as f:
            for line in f:
                if line.startswith("PRETTY_NAME="):
                    return line.split("=", 1)[1].strip().strip('"')
    except OSError:
        pass
    return "unknown"


def _espeak_version(text):
    """"eSpeak NG text-to-speech: 1.51  Data at: ..." -> "1.51"."""
    after = text.split("text-to-speech:", 1)[-1].split()
    return after[0] if after else "unknown"
