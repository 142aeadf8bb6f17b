#!/usr/bin/python3
import json, signal, socket, sys
# Every timeline message of the server, as a display receives it in the protocol's JSON lines
# (run by tests/test_browser_page.sh): until SIGTERM.
connection = socket.create_connection(("127.0.0.1", int(sys.argv[1])))
hello = {"hello": {"protocolVersion": 1, "role": "ROLE_DISPLAY", "clientName": "caption recorder"}}
connection.sendall(json.dumps(hello).encode() + b"\n")
signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
with open(sys.argv[2], "w") as out:
    for line in connection.makefile("r", encoding="utf-8"):
        if line.startswith('{"timeline"'):
            out.write(line)
            out.flush()
