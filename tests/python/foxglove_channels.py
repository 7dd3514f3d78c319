"""Checks the JSON channels of a gran-node recording as Foxglove would read them.

Usage: foxglove_channels.py RECORDING.mcap

Every channel with message encoding `json` must carry a `jsonschema` schema, and every
message on it must validate against that schema (jsonschema); a `foxglove.CompressedImage`
message must hold a base64 PNG. Prints the messages per schema; exit 1 on any problem or
when no field map was recorded.
"""

import base64
import collections
import json
import sys

import jsonschema
from mcap.reader import make_reader


def main() -> int:
    counts = collections.Counter()
    problems = []
    with open(sys.argv[1], "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages():
            if channel.message_encoding != "json":
                continue
            if schema is None or schema.encoding != "jsonschema":
                problems.append(f"{channel.topic}: JSON channel without a jsonschema schema")
                continue
            body = json.loads(message.data)
            try:
                jsonschema.validate(body, json.loads(schema.data))
            except jsonschema.ValidationError as e:
                problems.append(f"{channel.topic}: {e.message}")
            if schema.name == "foxglove.CompressedImage":
                png = base64.b64decode(body["data"], validate=True)
                if not png.startswith(b"\x89PNG\r\n\x1a\n") or body["format"] != "png":
                    problems.append(f"{channel.topic}: not a PNG")
                if not channel.topic.startswith("gran/analysis/") or "/map/" not in channel.topic:
                    problems.append(f"{channel.topic}: an image off the map keys")
            counts[schema.name] += 1
    print(dict(counts))
    if counts["foxglove.CompressedImage"] == 0:
        problems.append("no foxglove.CompressedImage message")
    for p in problems:
        print(p, file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
