"""The network namespace and remaps of a run (``--namespace NS``, ``--remap from:=to``).

Every node of a run goes into NS (a driver into NS/<camera_id>), and every node on the sim clock
follows NS/clock instead of /clock (``-r /clock:=/NS/clock``, the world's and the replay's publisher
included), so two networks share a ROS domain without seeing each other's topics or time. A user's
remap reaches every node; its relative names are taken in the network namespace, so one rule
(``cam1/detections:=cam1/raw_detections``) matches the driver in NS/cam1 and the tracker in NS alike.
"""

from __future__ import annotations

import argparse
import re
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from ptz_core.names import in_namespace, normalize_namespace

_REMAP = re.compile(r"^(?:(?P<node>[A-Za-z_][A-Za-z0-9_]*):)?(?P<src>[^:]+):=(?P<dst>[^:]+)$")


def network_namespace(args: argparse.Namespace) -> str:
    """The run's namespace ("/" = the root); SystemExit naming the problem when it is not one."""
    try:
        return normalize_namespace(getattr(args, "namespace", None) or "/")
    except ValueError as exc:
        raise SystemExit(f"[ptz] --namespace: {exc}") from None


def clock_topic(namespace: str) -> str:
    """The sim clock of a network: /clock at the root, /NS/clock in NS."""
    return in_namespace(namespace, "clock") if namespace != "/" else "/clock"


def _resolve(name: str, namespace: str) -> str:
    return name if name.startswith(("/", "~")) else in_namespace(namespace, name)


def remap_rule(item: str, namespace: str) -> str:
    """One ``--remap [node:]from:=to`` -> the ros-args rule, relative names resolved in the network
    namespace; SystemExit for a malformed rule or a special name (``__ns``: use --namespace)."""
    m = _REMAP.match(item.strip())
    if m is None:
        raise SystemExit(f"[ptz] --remap expects from:=to (or node:from:=to), got {item!r}")
    src, dst = m["src"].strip(), m["dst"].strip()
    if src.startswith("__"):
        raise SystemExit(f"[ptz] --remap {item!r}: {src} is not for --remap (use --namespace for the "
                         "namespace; node names are the orchestrator's)")
    node = f"{m['node']}:" if m["node"] else ""
    return f"{node}{_resolve(src, namespace)}:={_resolve(dst, namespace)}"


def ros_remaps(args: argparse.Namespace, namespace: str) -> list[str]:
    """The ``-r`` arguments every node of the run gets: the user's remaps, then the clock's."""
    out: list[str] = []
    for item in getattr(args, "remap", None) or []:
        out += ["-r", remap_rule(item, namespace)]
    if namespace != "/":
        out += ["-r", f"/clock:={clock_topic(namespace)}"]
    return out


def apply_network(specs: Iterable[Any], args: argparse.Namespace, namespace: str) -> None:
    """Put every NodeSpec of the run into the network namespace, with the remaps."""
    rules = ros_remaps(args, namespace)
    for spec in specs:
        spec.network = "" if namespace == "/" else namespace
        spec.ros_args = [*rules, *spec.ros_args]


class BagPathError(ValueError):
    """`ptz replay BAG`: BAG is no bag (said before any node starts)."""


def check_bag(bag: str) -> None:
    """BagPathError unless `bag` is a bag folder with a metadata.yaml or storage files, or a single
    .mcap / .db3 file."""
    from ptz_bag.errors import BagError  # the bag stack loads only for `ptz replay`
    from ptz_bag.metadata import find_layout

    path = Path(bag)
    if not path.exists():
        raise BagPathError(f"bag {bag}: no such file or directory")
    try:
        find_layout(path)
    except (BagError, OSError, ValueError) as exc:
        raise BagPathError(f"bag {bag}: {exc}") from None


def recorded_run(bag: str) -> dict[str, str]:
    """What the bag's custom_data says of the run that recorded it (scenario, seed, namespace...); {}
    when it says nothing or cannot be read."""
    from ptz_bag.errors import BagError  # the bag stack loads only for `ptz replay`
    from ptz_bag.metadata import declared_custom_data

    try:
        return dict(declared_custom_data(bag))
    except (BagError, OSError, ValueError):
        return {}


def bag_namespace(bag: str) -> str:
    """The namespace a bag was recorded in (custom_data 'namespace' of its metadata.yaml), "/" when
    it does not say or cannot be read (the replay node then reports the bag's problem)."""
    from ptz_bag.errors import BagError  # the bag stack loads only for `ptz replay`
    from ptz_bag.metadata import declared_custom_data

    try:
        return normalize_namespace(declared_custom_data(bag).get("namespace", "/"))
    except (BagError, ValueError):
        return "/"


def record_topics(topics: Sequence[str], namespace: str) -> tuple[list[str], list[str]]:
    """``--topics`` (names or regexes, relative to the network: "/tracks" and "tracks" both mean
    NS/tracks) -> (exact names, regexes) the recorder matches against absolute names."""
    names, patterns = [], []
    prefix = "" if namespace == "/" else namespace
    for t in topics:
        if re.fullmatch(r"[A-Za-z0-9_/~]+", t):
            names.append(in_namespace(namespace, t))
        else:
            body = t[1:] if t.startswith("^") else t
            body = body if body.startswith("/") else "/" + body
            patterns.append(f"^{re.escape(prefix)}(?:{body})" if prefix else t)
    return names, patterns


def namespace_regex(namespace: str) -> str:
    """A regex of every topic inside the namespace."""
    return "^" + re.escape(namespace.rstrip("/")) + "/"
