"""Reads the rosbag2 files of `quadplan-cli export ros2` with `rosbags`
(PyPI, pure Python; its own MCAP reader and CDR code, independent of
quadplan's writer) and prints what it read as one JSON document, which
crates/cli/tests/export.rs compares with its own re-simulation.

Every message is deserialised by its channel's embedded schema: the
`ros2msg` text is parsed into an empty type store, nothing of rosbags' own
definitions is used for reading. Then, for each bag:

* each type the schema defines that ROS 2 itself defines has the same
  definition (RIHS01 type hash) as rosbags' ROS 2 Jazzy and Humble stores;
* every message, serialised again by rosbags from what it read, gives the
  bytes of the bag back.

Usage: python3 read_rosbag2.py BAG.mcap... (one JSON document on stdout:
a list with, per bag, its connections and messages). Exit 1 with the
reason on anything that does not hold.
"""
import json
import math
import sys

import numpy
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

ROS = [(name, get_typestore(store)) for name, store in
       (("jazzy", Stores.ROS2_JAZZY), ("humble", Stores.ROS2_HUMBLE))]


def plain(value):
    """A message as JSON: objects as dicts of their fields, arrays as lists,
    NaN and infinities as strings."""
    if isinstance(value, numpy.ndarray):
        return [plain(v) for v in value.tolist()]
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, float):
        return value if math.isfinite(value) else str(value)
    if hasattr(value, "__dataclass_fields__"):
        return {k: plain(getattr(value, k)) for k in value.__dataclass_fields__
                if not k.startswith("__") and not k.isupper()}
    return value


def fail(path, why):
    sys.exit(f"{path}: {why}")


def read(path):
    connections, stores = [], {}
    with Reader(path) as reader:
        for c in reader.connections:
            if c.msgdef.format.name != "MSG":
                fail(path, f"{c.topic}: schema is {c.msgdef.format}, not ros2msg")
            types = get_types_from_msg(c.msgdef.data, c.msgtype)
            own = get_typestore(Stores.EMPTY)
            own.register(types)
            same_as_ros = []
            for name in sorted(types):
                for distro, store in ROS:
                    if name in store.fielddefs:
                        if own.hash_rihs01(name) != store.hash_rihs01(name):
                            fail(path, f"{c.topic}: {name} is not ROS 2 {distro}'s")
                        same_as_ros.append(f"{distro}:{name}")
            stores[c.id] = own
            connections.append({
                "topic": c.topic,
                "type": c.msgtype,
                "serialization": c.ext.serialization_format,
                "types": sorted(types),
                "same_as_ros": same_as_ros,
                "qos": [{"history": q.history.name, "depth": q.depth,
                         "reliability": q.reliability.name,
                         "durability": q.durability.name,
                         "liveliness": q.liveliness.name}
                        for q in c.ext.offered_qos_profiles],
                "count": c.msgcount,
            })
        messages = []
        for c, time, raw in reader.messages():
            store = stores[c.id]
            message = store.deserialize_cdr(raw, c.msgtype)
            again = bytes(store.serialize_cdr(message, c.msgtype))
            if again != bytes(raw):
                fail(path, f"{c.topic} at {time}: rosbags writes other bytes for what it read")
            messages.append({"topic": c.topic, "time": time, "data": plain(message)})
        return {"path": str(path), "message_count": reader.message_count,
                "start_time": reader.start_time, "connections": connections,
                "messages": messages}


if __name__ == "__main__":
    json.dump([read(p) for p in sys.argv[1:]], sys.stdout)
