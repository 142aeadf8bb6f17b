"""Audio from elsewhere for a sync session, festival's speech (a synthesizer that is not the
server's): played into a PulseAudio null sink whose monitor avspeechd captures
(--input-device pulse), as a microphone would be (LiveSource), or sent as a WAV file with its
transcript (file_speaker). The displays follow the utterances the server makes of it, and the
session measures them as it measures speech (sync_analysis.py): the same truth record, the
same error per frame.

The PulseAudio server is the tests' private one (tests/scripts/start-pulseaudio.sh), so a
desktop's sound server is never touched."""
import os
import shlex
import subprocess
import time

SOURCE = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def start_private_pulseaudio():
    """Starts (or finds) the private PulseAudio server; returns the environment its clients need."""
    out = subprocess.run(["bash", os.path.join(SOURCE, "tests", "scripts", "start-pulseaudio.sh"), "--print-env"],
                         capture_output=True, text=True, check=True).stdout
    env = {}
    for line in out.splitlines():
        if line.startswith("export "):
            name, _, value = line[len("export "):].partition("=")
            env[name] = shlex.split(value)[0] if value else ""
    return env


def festival_wav(directory, text, voice="kal"):
    """festival's speech of `text` (tests/scripts/festival_say.sh): the WAV file's path."""
    os.makedirs(directory, exist_ok=True)
    text_file = os.path.join(directory, "voice-text.txt")
    with open(text_file, "w") as f:
        f.write(text + "\n")
    prefix = os.path.join(directory, "voice")
    subprocess.run(["bash", os.path.join(SOURCE, "tests", "scripts", "festival_say.sh"), text_file, voice, prefix],
                   check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return prefix + ".wav"


def file_speaker(wav, transcript):
    """A session's speaker: `avspeech say --audio WAV TRANSCRIPT`, which waits until it is heard."""
    def speak(binaries, address, text):
        say = subprocess.run([binaries.cli, "say", "--audio", wav, transcript, "--server", address],
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        if say.returncode != 0:
            raise RuntimeError("avspeech say --audio failed (%d): %s" % (say.returncode, say.stdout[-2000:]))
    return speak


class LiveSource:
    """A null sink of its own to play the voice into; avspeechd captures its monitor."""

    def __init__(self, directory, text, voice="kal"):
        self.env = dict(os.environ, **start_private_pulseaudio())
        self.sink = "avspeech_bench_live_%d" % os.getpid()
        loaded = subprocess.run(["pactl", "load-module", "module-null-sink", "sink_name=" + self.sink],
                                env=self.env, capture_output=True, text=True, check=True)
        self.module = loaded.stdout.strip()
        self.wav = festival_wav(directory, text, voice)

    def server_env(self):
        """avspeechd's environment: the private server, its default source this sink's monitor."""
        return dict(self.env, PULSE_SOURCE=self.sink + ".monitor")

    def speaker(self, tail_s):
        """A session's speaker: plays the voice into the sink in real time, then waits tail_s
        for the last live utterance to close (the hangover) and be heard."""
        def speak(binaries, address, text):
            subprocess.run(["paplay", "--device=" + self.sink, self.wav], env=self.env, check=True)
            time.sleep(tail_s)
        return speak

    def close(self):
        subprocess.run(["pactl", "unload-module", self.module], env=self.env, capture_output=True)
