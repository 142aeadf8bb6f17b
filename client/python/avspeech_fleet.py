"""Commanding a fleet of avspeech kiosks through their MQTT broker (docs/fleet.md), from
Python: the same as `avspeech fleet`, for scripts.

    import avspeech_fleet
    answers = avspeech_fleet.fleet_command({"speak": {"text": "Closing soon."}},
                                           broker="mqtt://broker", group="lobby", wait=True)

It reads the kiosks' retained statuses first, so it knows which kiosks should answer,
publishes the command (a FleetCommand in protobuf's JSON mapping) with a fresh id on the
kiosk's, the group's or the fleet's command topic, and collects each kiosk's answer and,
with wait=True, its utterance events until it has finished speaking. Commands and events
are plain JSON, so it needs no generated protocol code: only Debian's python3-paho-mqtt.
"""

import datetime
import json
import queue
import ssl
import threading
import time
import urllib.parse
import uuid

try:
    import paho.mqtt.client as paho_mqtt
except ImportError as e:  # pragma: no cover - depends on the machine
    raise ImportError("avspeech_fleet needs paho-mqtt: on Debian, install python3-paho-mqtt (%s)" % e)

DEFAULT_BROKER = "mqtt://127.0.0.1:1883"
_ENDING_KINDS = ("FINISHED", "CANCELLED", "FAILED")
_FAILED_KINDS = ("CANCELLED", "FAILED")


class FleetError(Exception):
    """The broker could not be reached, no kiosk was there to answer, or one did not."""


def parse_broker_url(url):
    """mqtt://HOST[:PORT] or mqtts://HOST[:PORT] -> (host, port, tls)."""
    parsed = urllib.parse.urlsplit(url)
    if parsed.scheme not in ("mqtt", "mqtts") or not parsed.hostname:
        raise ValueError("broker %r: expected mqtt://HOST[:PORT] or mqtts://HOST[:PORT]" % url)
    tls = parsed.scheme == "mqtts"
    return parsed.hostname, parsed.port or (8883 if tls else 1883), tls


def rfc3339(moment):
    """A datetime (naive ones are UTC) or seconds since the epoch, as RFC 3339 UTC."""
    if not isinstance(moment, datetime.datetime):
        moment = datetime.datetime.fromtimestamp(moment, datetime.timezone.utc)
    elif moment.tzinfo is None:
        moment = moment.replace(tzinfo=datetime.timezone.utc)
    return moment.astimezone(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%S.%fZ")


class Fleet:
    """One connection to the fleet's broker. Use as a context manager, or close()."""

    def __init__(self, broker=DEFAULT_BROKER, prefix="avspeech", username="", password="", ca_file=None,
                 cert_file=None, key_file=None, timeout=5.0):
        self.prefix = prefix
        self.timeout = timeout
        self._inbox = queue.Queue()
        self._connected = threading.Event()
        self._refused = None
        host, port, tls = parse_broker_url(broker)
        self._client = paho_mqtt.Client(client_id="avspeech-fleet-py-" + uuid.uuid4().hex[:12], clean_session=True)
        if username:
            self._client.username_pw_set(username, password or None)
        if tls:
            self._client.tls_set(ca_certs=ca_file, certfile=cert_file, keyfile=key_file,
                                 cert_reqs=ssl.CERT_REQUIRED, tls_version=ssl.PROTOCOL_TLS_CLIENT)
        self._client.on_connect = self._on_connect
        self._client.on_message = lambda client, userdata, message: self._inbox.put(message)
        try:
            self._client.connect(host, port, keepalive=30)
        except OSError as e:
            raise FleetError("cannot reach the broker %s: %s" % (broker, e))
        self._client.loop_start()
        if not self._connected.wait(timeout) or self._refused:
            self.close()
            raise FleetError("the broker %s %s" % (broker, self._refused or "did not answer"))

    def _on_connect(self, client, userdata, flags, rc):
        if rc != 0:
            self._refused = "refused the connection: " + paho_mqtt.connack_string(rc)
        self._connected.set()

    def close(self):
        self._client.loop_stop()
        self._client.disconnect()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _subscribe_and_mark(self, topic):
        """Subscribes to `topic`, then returns a marker topic whose message, published after
        the subscription, arrives after everything retained there."""
        self._client.subscribe(topic, qos=1)
        marker = "%s/cli/%s" % (self.prefix, uuid.uuid4().hex)
        self._client.subscribe(marker, qos=1)
        self._client.publish(marker, b"", qos=1)
        return marker

    def statuses(self):
        """Every kiosk's retained status, by kiosk name (offline ones included)."""
        marker = self._subscribe_and_mark(self.prefix + "/kiosk/+/status")
        found = {}
        deadline = time.monotonic() + self.timeout
        while True:
            message = self._next(deadline)
            if message is None or message.topic == marker:
                return found
            try:
                status = json.loads(message.payload)
            except ValueError:
                continue
            if isinstance(status, dict) and status.get("kiosk"):
                found[status["kiosk"]] = status

    def _next(self, deadline):
        try:
            return self._inbox.get(timeout=max(0.0, deadline - time.monotonic()))
        except queue.Empty:
            return None

    def command(self, request, kiosk=None, group=None, start_at=None, start_in=None, not_after=None, words=False,
                wait=False, on_event=None):
        """Publishes `request` (a Request in protobuf's JSON mapping, e.g. {"speak": {"text":
        "Hi"}}) to one kiosk, a group or (neither) every kiosk, and returns {kiosk: [events]}
        of every kiosk that should answer (each online kiosk of the target, by its status).
        start_at / not_after: a datetime or seconds since the epoch; start_in: seconds from
        now. wait: until each kiosk's utterance has been heard (or failed). on_event(event)
        is called for each event as it arrives. Raises FleetError when no kiosk is there or
        one does not answer in time; an answer that is an error is returned, not raised."""
        if kiosk and group:
            raise ValueError("a kiosk or a group, not both")
        statuses = self.statuses()
        expected = {name for name, s in statuses.items() if s.get("online") and (
            (kiosk and name == kiosk) or (group and group in s.get("groups", [])) or (not kiosk and not group))}
        command = {"id": "py-" + uuid.uuid4().hex[:16], "request": request}
        if start_in is not None:
            start_at = time.time() + start_in
        if start_at is not None:
            command["startAt"] = rfc3339(start_at)
        if not_after is not None:
            command["notAfter"] = rfc3339(not_after)
        if words:
            command["words"] = True
        self._client.subscribe(self.prefix + "/kiosk/+/events", qos=1)
        topic = ("%s/kiosk/%s/command" % (self.prefix, kiosk) if kiosk else
                 "%s/group/%s/command" % (self.prefix, group) if group else "%s/fleet/command" % self.prefix)
        published = self._client.publish(topic, json.dumps(command), qos=1)
        published.wait_for_publish()
        if not expected:
            raise FleetError("published on %s, but no kiosk there is online" % topic)
        answers = {name: [] for name in expected}
        pending = set(expected)
        deadline = time.monotonic() + (24 * 3600 if wait else self.timeout)
        while pending:
            message = self._next(deadline)
            if message is None:
                raise FleetError("no answer from " + ", ".join(sorted(pending)))
            try:
                event = json.loads(message.payload)
            except ValueError:
                continue
            if not isinstance(event, dict) or event.get("commandId") != command["id"] or event.get("kiosk") not in answers:
                continue
            answers[event["kiosk"]].append(event)
            if on_event:
                on_event(event)
            kind = event.get("utteranceEvent", {}).get("kind")
            if "error" in event or kind in _ENDING_KINDS or ("result" in event and not wait):
                pending.discard(event["kiosk"])
        return answers


def fleet_command(request, broker=DEFAULT_BROKER, **options):
    """One command to the fleet in one call: Fleet(broker, ...).command(request, ...).
    Connection options (prefix, username, password, ca_file, cert_file, key_file, timeout)
    go to Fleet, the rest to Fleet.command."""
    connection_keys = ("prefix", "username", "password", "ca_file", "cert_file", "key_file", "timeout")
    connection = {k: options.pop(k) for k in connection_keys if k in options}
    with Fleet(broker, **connection) as fleet:
        return fleet.command(request, **options)


def succeeded(answers):
    """True when no kiosk answered with an error or a cancelled or failed utterance."""
    return all("error" not in e and e.get("utteranceEvent", {}).get("kind") not in _FAILED_KINDS
               for events in answers.values() for e in events)
