"""Host groups (issue 19, multi-host): which of a run's nodes each host starts and supervises.

A hosts file names, per host, the nodes it runs, by the `--set` names of nodes: a node's label
(`cam1.driver`, `tracker`) or its name (`driver`: every driver)::

    hosts:
      cameras: [world, driver, camera_tf]
      compute: [tracker, planner, record]

`ptz sim --hosts hosts.yaml --host compute` on one machine and `--host cameras` on the other start one
group each; every node of the run belongs to exactly one host, so the two commands together start the
whole graph once. The same file serves `sim`, `live` and `replay`: a name that none of a run's nodes has
(`world` in `live`) is allowed, a name no run could have is an error. Each host reports the other hosts'
nodes as it sees them on the ROS graph (HostWatch); it supervises, restarts and counts only its own.
"""

from __future__ import annotations

import socket
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from orchestrator.supervision import NodeSpec

# names a node of some run has: the graph's node names (compose.py) and the cameras' drivers by label
NODE_NAMES = ("world", "driver", "camera_tf", "tracker", "planner", "record", "replay", "view")


class HostsError(ValueError):
    """A hosts file that cannot place a run's nodes: the file, the key and the problem."""


def load_hosts(path: str | Path) -> dict[str, list[str]]:
    """Host name -> the node names it runs, from a hosts file (HostsError when malformed)."""
    p = Path(path)
    try:
        doc: Any = yaml.safe_load(p.read_text())
    except OSError as exc:
        raise HostsError(f"{p}: cannot read: {exc.strerror or exc}") from None
    except yaml.YAMLError as exc:
        raise HostsError(f"{p}: not YAML: {exc}") from None
    if not isinstance(doc, dict) or set(doc) != {"hosts"} or not isinstance(doc["hosts"], dict):
        raise HostsError(f"{p}: expected one key `hosts`: a mapping of host name -> list of node names")
    out: dict[str, list[str]] = {}
    for host, names in doc["hosts"].items():
        if not isinstance(host, str) or not host:
            raise HostsError(f"{p}: hosts: a host name must be a non-empty string, not {host!r}")
        if not isinstance(names, list) or not all(isinstance(n, str) and n for n in names):
            raise HostsError(f"{p}: hosts.{host}: expected a list of node names (e.g. [tracker, planner])")
        for n in names:
            if n.split(".")[-1] not in NODE_NAMES:
                raise HostsError(f"{p}: hosts.{host}: unknown node {n!r} (names: {', '.join(NODE_NAMES)}, "
                                 "or a driver by its label, cam1.driver)")
        out[host] = list(names)
    if not out:
        raise HostsError(f"{p}: hosts: no host")
    return out


@dataclass(frozen=True)
class Placement:
    """This host's nodes and, for the report, every other host's node (fqn -> host)."""

    host: str
    mine: list[NodeSpec]
    others: dict[str, str]
    clock_source: str | None = None  # the other host's node owning the sim clock (world, replay)


def _owner(spec: NodeSpec, hosts: dict[str, list[str]]) -> list[str]:
    return [h for h, names in hosts.items() if spec.label in names or spec.name in names]


def place(
    specs: Sequence[NodeSpec], hosts: dict[str, list[str]], host: str, source: str = "hosts file"
) -> Placement:
    """Split a run's nodes by host (HostsError: an unknown host, a node on no host or on two)."""
    if host not in hosts:
        raise HostsError(f"{source}: no host {host!r} (hosts: {', '.join(hosts)})")
    mine: list[NodeSpec] = []
    others: dict[str, str] = {}
    clock_source = None
    for spec in specs:
        owners = _owner(spec, hosts)
        if not owners:
            raise HostsError(f"{source}: node {spec.label} is on no host (add `{spec.name}` or "
                             f"`{spec.label}` to one)")
        if len(owners) > 1:
            raise HostsError(f"{source}: node {spec.label} is on more than one host: {', '.join(owners)}")
        if owners[0] == host:
            mine.append(spec)
        else:
            others[spec.fqn] = owners[0]
            if spec.name in ("world", "replay"):
                clock_source = spec.fqn
    if not mine:
        raise HostsError(f"{source}: host {host!r} runs none of this run's nodes")
    return Placement(host, mine, others, clock_source)


class HostWatch:
    """The other hosts' nodes as this host sees them on the ROS graph, said as it changes: each node
    when first seen and when it leaves, and while any is missing, every `every_s` a line naming them."""

    def __init__(self, others: dict[str, str], every_s: float = 5.0, clock_source: str | None = None) -> None:
        self.others = dict(others)
        self.clock_source = clock_source  # the other host's node owning the sim clock, if any
        self.every_s = every_s
        self.seen: set[str] = set()
        self.ever: set[str] = set()
        self._next_s: float | None = None

    def report(self, on_graph: Iterable[str], now_s: float) -> list[str]:
        """Lines to log, given the fqns of the nodes on the graph now."""
        present = set(on_graph) & set(self.others)
        self.ever |= present
        lines = [f"{f} (host {self.others[f]}) is on the graph" for f in sorted(present - self.seen)]
        lines += [f"{f} (host {self.others[f]}) left the graph" for f in sorted(self.seen - present)]
        self.seen = present
        if self._next_s is None:
            self._next_s = now_s + self.every_s
        missing = sorted(set(self.others) - present)
        if missing and now_s >= self._next_s:
            self._next_s = now_s + self.every_s
            by_host: dict[str, list[str]] = {}
            for f in missing:
                by_host.setdefault(self.others[f], []).append(f)
            lines.append("waiting for " + "; ".join(f"host {h}: {', '.join(fs)}" for h, fs in by_host.items())
                         + " (is `ptz` running there, in this domain, with the same hosts file?)")
        return lines

    def all_seen(self) -> bool:
        return self.seen == set(self.others)

    def gone(self, fqn: str) -> bool:
        """True once `fqn`, seen on the graph before, has left it (the other host's run ended)."""
        return fqn in self.ever and fqn not in self.seen

    def clock_source_gone(self) -> bool:
        """The sim clock's source on another host has left the graph: that host's run is over."""
        return self.clock_source is not None and self.gone(self.clock_source)


def host_placement(specs: Sequence[NodeSpec], args: Any) -> Placement | None:
    """The placement `--hosts FILE --host NAME` asks for (NAME defaults to this machine's host name),
    or None for a run on one host."""
    path, host = getattr(args, "hosts", None), getattr(args, "host", None)
    if not path:
        if host:
            raise HostsError("--host names a host of a hosts file: give the file with --hosts FILE")
        return None
    hosts = load_hosts(path)
    if host is None:
        host = socket.gethostname()
        if host not in hosts:
            raise HostsError(f"{path}: this machine's host name {host!r} is not a host of the file "
                             f"(hosts: {', '.join(hosts)}); say which with --host NAME")
    return place(specs, hosts, host, source=str(path))
