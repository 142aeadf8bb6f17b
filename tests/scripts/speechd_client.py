#!/usr/bin/python3
"""A speech-dispatcher client for the tests (Debian's python3-speechd), as an application
such as Orca uses it: it speaks through the speech-dispatcher at $SPEECHD_ADDRESS and prints
what speech-dispatcher reports, one JSON line per event, each with the time it arrived
(CLOCK_MONOTONIC, ns, the clock avspeechd's server times are on when both run on one machine).

  speechd_client.py marks TEXT_SSML      speak SSML with marks; BEGIN, INDEX_MARK..., END
  speechd_client.py stop TEXT SECONDS    speak, stop SECONDS after BEGIN; the stop's time
  speechd_client.py voices               the synthesis voices the output module lists
"""
import json
import sys
import threading
import time

import speechd


def now_ns():
    return time.clock_gettime_ns(time.CLOCK_MONOTONIC)


def say(line):
    print(json.dumps(line), flush=True)


def main():
    client = speechd.SSIPClient("avspeech-test", autospawn=False)
    client.set_output_module("avspeech")
    done = threading.Event()
    begun = threading.Event()

    def on_event(kind, index_mark=None):
        line = {"event": kind, "t_ns": now_ns()}
        if index_mark is not None:
            line["mark"] = index_mark
        say(line)
        if kind == speechd.CallbackType.BEGIN:
            begun.set()
        if kind in (speechd.CallbackType.END, speechd.CallbackType.CANCEL):
            done.set()

    events = (speechd.CallbackType.BEGIN, speechd.CallbackType.END, speechd.CallbackType.CANCEL,
              speechd.CallbackType.INDEX_MARK)
    mode = sys.argv[1]
    if mode == "voices":
        for name, language, variant in client.list_synthesis_voices():
            say({"voice": name, "language": language, "variant": variant})
    elif mode == "marks":
        client.set_data_mode(speechd.DataMode.SSML)
        said_at = now_ns()
        client.speak(sys.argv[2], callback=on_event, event_types=events)
        say({"event": "speak_called", "t_ns": said_at})
        if not done.wait(30):
            say({"event": "timeout"})
    elif mode == "stop":
        client.speak(sys.argv[2], callback=on_event, event_types=events)
        if begun.wait(30):
            time.sleep(float(sys.argv[3]))
            say({"event": "stop_called", "t_ns": now_ns()})
            client.stop()
        if not done.wait(30):
            say({"event": "timeout"})
    client.close()


if __name__ == "__main__":
    main()
