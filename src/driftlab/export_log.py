"""A run folder as a log a car's logger writes: MCAP (issue 23 item 2; optional extra ``[ros]``, the ``mcap``
package). Not in the paper; docs/identification.md.

Topics (JSON message encoding, a JSON schema each; one message per controller step, log time t in ns):

- ``/driftlab/state``: ``t`` s, ``x``, ``y`` m, ``psi``, ``beta`` rad, ``omega`` rad/s, ``v`` m/s (the body's
  odometry and IMU);
- ``/driftlab/command``: ``t`` s, ``delta_f``, ``delta_r`` rad, ``torque_f``, ``torque_r`` N m (the steering
  angles and axle torques held from t to the next step).

The run's config.toml goes along as the metadata record ``driftlab.config`` (key ``config.toml``), so that a
reader takes the same body as the folder. JSON floats round-trip exactly: the file identifies to the folder's
belief.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from driftlab.errors import DriftlabInputError

TOPICS = {
    "/driftlab/state": ("driftlab.State", ("t", "x", "y", "psi", "beta", "omega", "v")),
    "/driftlab/command": ("driftlab.Command", ("t", "delta_f", "delta_r", "torque_f", "torque_r")),
}
"""topic: (schema name, fields), every field a float in SI units and radians (module doc)."""
CONFIG_RECORD = "driftlab.config"


def _mcap():
    try:
        import mcap.reader
        import mcap.writer
    except ImportError:
        raise DriftlabInputError("MCAP needs the optional extra [ros] (pip install 'driftlab[ros]': the mcap "
                                 "package)") from None
    return mcap


def write_mcap(columns: dict[str, np.ndarray], config_text: str | None, dest: Path) -> None:
    """Write a run's ``columns`` (and its config.toml text) to ``dest`` as MCAP (the topics of TOPICS)."""
    mcap = _mcap()
    missing = [f for _, fields in TOPICS.values() for f in fields if f not in columns]
    if missing:
        raise DriftlabInputError(f"the run has no column {missing[0]!r}: not a run's timeseries.csv")
    with open(dest, "wb") as stream:
        w = mcap.writer.Writer(stream)
        w.start(profile="", library="driftlab")
        channels = {}
        for topic, (name, fields) in TOPICS.items():
            schema = {"type": "object", "properties": {f: {"type": "number"} for f in fields}}
            sid = w.register_schema(name=name, encoding="jsonschema", data=json.dumps(schema).encode())
            channels[topic] = (w.register_channel(topic=topic, message_encoding="json", schema_id=sid), fields)
        t = np.asarray(columns["t"], dtype=float)
        for k in range(len(t)):
            ns = int(round(t[k] * 1e9))
            for cid, fields in channels.values():
                msg = {f: float(columns[f][k]) for f in fields}
                w.add_message(channel_id=cid, log_time=ns, publish_time=ns, sequence=k, data=json.dumps(msg).encode())
        if config_text is not None:
            w.add_metadata(CONFIG_RECORD, {"config.toml": config_text})
        w.finish()


def read_mcap(path: Path) -> tuple[dict[str, np.ndarray], str | None]:
    """The columns of an MCAP of TOPICS (the state's and the command's fields, in log-time order) and the
    config.toml text it carries (None if none). One-line errors."""
    mcap = _mcap()
    rows: dict[str, list[dict]] = {topic: [] for topic in TOPICS}
    config_text = None
    try:
        with open(path, "rb") as stream:
            reader = mcap.reader.make_reader(stream)
            for _, channel, message in reader.iter_messages(topics=list(TOPICS), log_time_order=True):
                rows[channel.topic].append(json.loads(message.data))
            for record in reader.iter_metadata():
                if record.name == CONFIG_RECORD:
                    config_text = record.metadata.get("config.toml")
    except (OSError, ValueError, KeyError, EOFError, mcap.exceptions.McapError) as exc:
        raise DriftlabInputError(f"log {path} is not a readable MCAP file ({exc})") from None
    out: dict[str, np.ndarray] = {}
    for topic, (_, fields) in TOPICS.items():
        if not rows[topic]:
            raise DriftlabInputError(f"log {path} has no messages on {topic} (fields {', '.join(fields)})")
        for f in fields:
            try:
                out[f] = np.array([float(m[f]) for m in rows[topic]])
            except (KeyError, TypeError, ValueError):
                raise DriftlabInputError(f"log {path}: a message on {topic} has no number {f!r}") from None
    if len(rows["/driftlab/state"]) != len(rows["/driftlab/command"]):
        raise DriftlabInputError(f"log {path}: {len(rows['/driftlab/state'])} state and "
                                 f"{len(rows['/driftlab/command'])} command messages; one of each per step")
    return out, config_text
