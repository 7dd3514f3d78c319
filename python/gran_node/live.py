"""The live bus: gran-node's wire messages as they are published, through Zenoh.

Uses the ``eclipse-zenoh`` package (pinned to the Rust side's 1.10) as a client of the
router, multicast scouting off; an optional Zenoh JSON5 config (for example an
analyzer-role TLS config of ``nodes/zenoh/make-certs.sh``) is read first and the endpoint
added to it.
"""

import json
import sys

from .recording import _key
from .wire import WireError, decode


def subscribe(endpoint="tcp/127.0.0.1:7447", config=None, key="gran/data/**", on_error=None):
    """Yields ``((scene, engine, run), Header, body)`` for every data message on `key`,
    decoded as :func:`gran_node.decode` does. A message that does not decode is passed to
    ``on_error(topic, error)`` (default: one line on stderr) and skipped; the stream goes
    on. Close the generator to leave the bus."""
    import zenoh

    conf = zenoh.Config.from_file(config) if config else zenoh.Config()
    conf.insert_json5("mode", '"client"')
    conf.insert_json5("connect/endpoints", json.dumps([endpoint]))
    conf.insert_json5("scouting/multicast/enabled", "false")
    report = on_error or (lambda t, e: print(f"gran_node: {t}: {e}", file=sys.stderr))
    session = zenoh.open(conf)
    try:
        sub = session.declare_subscriber(key)
        for sample in sub:
            topic = str(sample.key_expr)
            k = _key(topic)
            if k is None:
                continue
            try:
                header, body = decode(sample.payload.to_bytes())
            except WireError as e:
                report(topic, e)
                continue
            if header.kind != k[3] or header.run != k[2]:
                report(topic, WireError(f"a {header.kind} message of run {header.run}"))
                continue
            yield k[:3], header, body
    finally:
        session.close()
