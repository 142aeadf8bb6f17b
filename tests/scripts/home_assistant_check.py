#!/usr/bin/python3
"""Checks Home Assistant discovery configs as Home Assistant would read them, for
tests/test_home_assistant.cpp. Run with Debian's /usr/bin/python3 (python3-jsonschema,
python3-jinja2; deploy/install-deps.sh installs both).

  home_assistant_check.py validate SCHEMA PREFIX < configs.json
      configs.json: {"<discovery topic>": "<payload>", ...}. Each payload is checked
      against the schema of its component (the topic's level after PREFIX:
      PREFIX/<component>/<node_id>/<object_id>/config). Prints "valid TOPIC" or
      "invalid TOPIC: why" for each; exit status 1 when any is invalid.

  home_assistant_check.py render < renders.json
      renders.json: [{"template": "...", "payload": "..."}, ...]. Renders each template as
      HA renders an MQTT value or availability template: Jinja2 in a sandbox, with `value`
      the payload and `value_json` the payload parsed as JSON (left undefined when it is
      not JSON). Prints a JSON list of the results, each a string or {"error": "..."}.
"""
import json
import re
import sys

import jsonschema
from jinja2 import StrictUndefined
from jinja2.sandbox import ImmutableSandboxedEnvironment

# HA's node_id and object_id: "must only consist of characters from the character class
# [a-zA-Z0-9_-]" (https://www.home-assistant.io/integrations/mqtt/#discovery-topic).
ID = r"[a-zA-Z0-9_-]+"


def validate(schema_path, prefix):
    with open(schema_path, encoding="utf-8") as f:
        schema = json.load(f)
    jsonschema.Draft202012Validator.check_schema(schema)
    configs = json.load(sys.stdin)
    topic_form = re.compile(re.escape(prefix) + r"/(" + ID + r")/(" + ID + r")/(" + ID + r")/config")
    invalid = 0
    for topic, payload in sorted(configs.items()):
        why = None
        match = topic_form.fullmatch(topic)
        if not match:
            why = "not a discovery topic PREFIX/<component>/<node_id>/<object_id>/config with ids of [a-zA-Z0-9_-]"
        elif match.group(1) not in schema["$defs"] or match.group(1) in ("entity", "device", "origin"):
            why = "no schema for the component " + match.group(1)
        else:
            try:
                config = json.loads(payload)
                component = dict(schema, **{"$ref": "#/$defs/" + match.group(1)})
                errors = sorted(jsonschema.Draft202012Validator(component).iter_errors(config), key=str)
                if errors:
                    why = "; ".join("/".join(map(str, e.absolute_path)) + ": " + e.message for e in errors)
            except ValueError as e:
                why = "not JSON: " + str(e)
        if why:
            invalid += 1
            print("invalid", topic + ":", why)
        else:
            print("valid", topic)
    return 1 if invalid else 0


def render():
    # HA renders templates in an immutable sandbox; StrictUndefined makes a template that
    # reaches for a missing field fail here, where HA would log an error and keep the old state.
    environment = ImmutableSandboxedEnvironment(undefined=StrictUndefined)
    results = []
    for item in json.load(sys.stdin):
        variables = {"value": item["payload"]}
        try:
            variables["value_json"] = json.loads(item["payload"])
        except ValueError:
            pass
        try:
            results.append(environment.from_string(item["template"]).render(**variables).strip())
        except Exception as e:  # noqa: BLE001 - every failure is a result to report
            results.append({"error": type(e).__name__ + ": " + str(e)})
    print(json.dumps(results))
    return 0


def main():
    if len(sys.argv) == 4 and sys.argv[1] == "validate":
        return validate(sys.argv[2], sys.argv[3])
    if len(sys.argv) == 2 and sys.argv[1] == "render":
        return render()
    print(__doc__, file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main())
