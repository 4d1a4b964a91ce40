"""A human-readable summary of a bag: files, topics, counts, duration and the run's metadata."""

from __future__ import annotations

import json

from logs import topics
from logs.bagmeta import CLOCK_SYNTHETIC, BagError
from logs.reader import BagInfo, iter_messages


def _size_bytes(info: BagInfo) -> int:
    return sum(path.stat().st_size for segment in info.segments for path in segment.storage)


def describe_bag(info: BagInfo) -> str:
    """Returns the multi-line text ``emdb inspect`` prints for ``info``."""
    meta = info.metadata
    storages = sorted({path.suffix.lstrip(".") for segment in info.segments for path in segment.storage})
    clock = (f"synthetic, {meta.iteration_period_s:g} s per iteration" if meta.clock == CLOCK_SYNTHETIC
             else "simulated time of the physics twin")
    lines = [
        f"bag:       {info.path}",
        f"files:     {len(info.segments)} closed ({info.segments[0].path.name} .. {info.segments[-1].path.name})",
    ]
    if info.incomplete:
        lines.append(f"           {len(info.incomplete)} never closed (a killed process's open file), not read: "
                     + ", ".join(p.name for p in info.incomplete))
    lines += [
        f"storage:   {', '.join(storages)}, {_size_bytes(info) / 1e6:.3f} MB",
        f"run:       condition={meta.condition} seed={meta.seed} world={meta.world}",
        f"clock:     {clock}",
        f"duration:  {info.duration_s:.3f} s of bag time, {info.message_count} messages",
        "topics:",
    ]
    topics = info.topics
    width = max((len(name) for name in topics), default=0)
    type_width = max((len(t.msgtype) for t in topics.values()), default=0)
    for name in sorted(topics):
        topic = topics[name]
        lines.append(f"  {name:<{width}}  {topic.msgtype:<{type_width}}  {topic.count:>9}")
    lines.append(f"policies:  {', '.join(meta.policy_names)}")
    lines.append(f"percept:   {', '.join(meta.percept_fields)}")
    lines.append("config:")
    lines += ["  " + line for line in json.dumps(meta.config, indent=2, sort_keys=True).splitlines()]
    return "\n".join(lines)


def robot_description_of(info: BagInfo) -> str:
    """Returns the URDF of the bag's first ``/robot_description`` message.

    Raises:
        BagError: the bag has no ``/robot_description`` (a discrete-world run).
    """
    for message in iter_messages(info, [topics.ROBOT_DESCRIPTION]):
        return str(message.msg.data)
    raise BagError(f"{info.path}: no /robot_description topic (only twin runs record the robot)")
