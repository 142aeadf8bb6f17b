"""avspeechd on the virtual sink for one part of the stream step, and what the step reads
of it: control connections, its CPU time and memory from /proc."""
import os
import subprocess
import time

import avspeech_client as av
import sync_run

CLOCK_TICKS = os.sysconf("SC_CLK_TCK")


class Server:
    def __init__(self, binaries, directory, name, latency_ms=20):
        self.binaries = binaries
        self.directory = directory
        self.name = name
        self.latency_ms = latency_ms
        self.process = None
        self.address = None

    def __enter__(self):
        os.makedirs(self.directory, exist_ok=True)
        port_file = os.path.join(self.directory, "%s.port" % self.name)
        if os.path.exists(port_file):
            os.remove(port_file)
        self._log = open(os.path.join(self.directory, "%s.log" % self.name), "w")
        self.process = subprocess.Popen(
            [self.binaries.daemon, "--output", "virtual", "--listen", "127.0.0.1:0", "--port-file", port_file,
             "--virtual-latency-ms", str(self.latency_ms), "--data-dir", self.binaries.data_dir,
             "--log-level", "warning"], stdout=self._log, stderr=self._log)
        try:
            self.port = int(sync_run.wait_for_file(port_file, self.process))
        except Exception:
            self.__exit__(None, None, None)
            raise
        self.address = "127.0.0.1:%d" % self.port
        return self

    def __exit__(self, *exc):
        sync_run.stop(self.process)
        self._log.close()
        if exc[0] is None and self.process.returncode != 0:
            raise RuntimeError("avspeechd exited with status %d (see %s)" % (self.process.returncode, self._log.name))

    def connect(self, client_name):
        connection = av.Connection("127.0.0.1", self.port, name=client_name)
        connection.hello(av.pb.ROLE_CONTROL, client_name)
        return connection

    def cpu_s(self):
        """User + system CPU time the server has used so far."""
        with open("/proc/%d/stat" % self.process.pid) as f:
            fields = f.read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / CLOCK_TICKS

    def memory_kb(self):
        """VmRSS and VmHWM."""
        figures = {}
        with open("/proc/%d/status" % self.process.pid) as f:
            for line in f:
                if line.startswith(("VmRSS:", "VmHWM:")):
                    figures[line.split(":")[0]] = int(line.split()[1])
        return figures


def request(connection, request_id, fill):
    """Sends one Request, filled in by fill(request); returns the time it was written
    (time.monotonic_ns(), CLOCK_MONOTONIC like the server's clock)."""
    e = av.pb.Envelope()
    e.request.id = request_id
    fill(e.request)
    sent = time.monotonic_ns()
    connection.send(e)
    return sent


def wait_event(connection, utterance, kinds, timeout_s=30.0):
    """(kind name, server time) of the first event of `utterance` whose kind is in `kinds`;
    everything else that arrives meanwhile is dropped."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        for _, envelope in connection.receive(0.1):
            if envelope.WhichOneof("message") == "utterance_event" and envelope.utterance_event.utterance == utterance:
                name = av.pb.UtteranceEvent.Kind.Name(envelope.utterance_event.kind)
                if name in kinds:
                    return name, envelope.utterance_event.server_time_ns
    raise RuntimeError("no %s event of utterance %d within %.0f s" % ("/".join(kinds), utterance, timeout_s))


def wait_result(connection, request_id, timeout_s=10.0):
    """The Result answering request_id (raises on its Error); everything else is dropped."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        for _, envelope in connection.receive(0.1):
            kind = envelope.WhichOneof("message")
            if kind == "result" and envelope.result.request_id == request_id:
                return envelope.result
            if kind == "error" and envelope.error.request_id == request_id:
                raise av.ServerError(envelope.error)
    raise RuntimeError("no answer to request %d within %.0f s" % (request_id, timeout_s))
