"""A project bag as an MCAP of the view's Foxglove channels, without ROS (``ptz view --bag BAG --export
out.mcap``), so a recording opens in Foxglove with the live view's picture and layout.

The bag is streamed with ptz_bag's reader (the one bag-reading implementation) and each message of the
view's inputs deserialised with ptz_bag's typestore; they go through the same ptz_view.view.View as the
live node, whose context is bound to an MCAP writer instead of a WebSocket server. Times are the bag's
log times (the recorder's clock). With ``rate_hz`` 0 (the default) the view renders after every input,
so each recorded TrackArray, plan, detection array ... becomes one message of its channel; a rate
renders at most that often on the bag's time line, as the live view does.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass, field
from pathlib import Path

import foxglove

from ptz_bag import BagError, open_bag, ptz_typestore
from ptz_bag.player import recorded_namespace
from ptz_core.names import in_namespace, normalize_namespace
from ptz_core.scenario import ScenarioError
from ptz_view.network import network_view
from ptz_view.view import View, input_topics


@dataclass
class ExportSummary:
    """What an export read and wrote."""

    bag_messages: dict[str, int] = field(default_factory=dict)  # bag topic -> messages read
    logged: dict[str, int] = field(default_factory=dict)  # Foxglove topic -> messages written
    rejected: dict[str, int] = field(default_factory=dict)  # view input kind -> messages not converted
    problems: list[str] = field(default_factory=list)  # the bag reader's and the deserialiser's


def export_bag(
    bag_path: str | Path,
    out_path: str | Path,
    *,
    scenario: str | None = None,
    seed: int = 0,
    namespace: str | None = None,
    rate_hz: float = 0.0,
    sigma: float = 2.0,
    overwrite: bool = False,
) -> ExportSummary:
    """Write the view of the bag's network (``namespace``, default the recorded one) to ``out_path``.

    scenario: the network's scenario or live network file (default: the bag's custom_data 'scenario',
    else ``exercise``). Raises BagError / ScenarioError when the bag or the scenario cannot be read.
    """
    summary = ExportSummary()
    store = ptz_typestore()
    with open_bag(bag_path) as bag:
        ns = normalize_namespace(namespace) if namespace is not None else recorded_namespace(bag)
        builder, cameras, units = network_view(
            scenario or bag.custom_data.get("scenario") or "exercise", seed, sigma=sigma
        )
        routes = {
            in_namespace(ns, topic): (inp.kind, key, inp.msgtype)
            for inp, key, topic in input_topics(cameras, units)
        }
        wanted = {
            t.index: routes[t.name] for t in bag.topics if t.name in routes and t.type == routes[t.name][2]
        }
        names = {t.index: t.name for t in bag.topics}
        indices = [i for i, ti in enumerate(bag.topic_index) if int(ti) in wanted]
        ctx = foxglove.Context()
        writer = foxglove.open_mcap(str(out_path), allow_overwrite=overwrite, context=ctx)
        view = View(builder, ctx)
        period_ns = int(1e9 / rate_hz) if rate_hz > 0 else 0
        next_ns: int | None = None
        last_ns = bag.start_ns
        try:
            for ti, t_ns, raw in bag.messages(indices):
                kind, key, msgtype = wanted[ti]
                if period_ns and next_ns is not None and t_ns >= next_ns:
                    view.render(next_ns)
                    next_ns += period_ns
                    if next_ns <= t_ns:  # a gap in the bag: the next render one period after this input
                        next_ns = t_ns + period_ns
                try:
                    msg = store.deserialize_cdr(raw, msgtype)
                except Exception as exc:  # noqa: BLE001 - rosbags raises several kinds for a bad payload
                    summary.problems.append(f"{names[ti]} at {t_ns} ns: {exc!r}")
                    continue
                summary.bag_messages[names[ti]] = summary.bag_messages.get(names[ti], 0) + 1
                view.offer(kind, key, msg)
                last_ns = t_ns
                if not period_ns:
                    view.render(t_ns)
                elif next_ns is None:
                    next_ns = t_ns + period_ns
            view.render(last_ns)
        finally:
            writer.close()
        summary.problems += bag.problems
    summary.logged, summary.rejected = dict(view.logged), dict(view.rejected)
    return summary


def main(argv: list[str] | None = None) -> int:
    """`ptz view --bag BAG --export OUT` (also ``python -m ptz_view.export``)."""
    ap = argparse.ArgumentParser(prog="ptz view --bag", description=__doc__.split("\n\n")[0])
    ap.add_argument("--bag", required=True, help="bag directory or single .mcap / .db3")
    ap.add_argument("--export", required=True, metavar="OUT_MCAP", help="the MCAP file to write")
    ap.add_argument("--scenario", help="scenario / live network file (default: the bag's, else exercise)")
    ap.add_argument("--seed", type=int, default=0, help="seed of a generated scenario")
    ap.add_argument("--namespace", help="the network to show (default: the bag's recorded namespace)")
    ap.add_argument(
        "--rate",
        type=float,
        default=0.0,
        help="render at most this often (Hz of bag time); 0: after every input",
    )
    ap.add_argument("--overwrite", action="store_true", help="replace OUT_MCAP if it exists")
    args = ap.parse_args(argv)
    try:
        s = export_bag(
            args.bag,
            args.export,
            scenario=args.scenario,
            seed=args.seed,
            namespace=args.namespace,
            rate_hz=args.rate,
            overwrite=args.overwrite,
        )
    except (BagError, ScenarioError, OSError, RuntimeError) as exc:
        print(f"[ptz view] error: {exc}", file=sys.stderr)
        return 1
    total = sum(s.logged.values())
    print(
        f"[ptz view] {sum(s.bag_messages.values())} bag messages -> {total} messages on {len(s.logged)} "
        f"channels in {args.export}"
    )
    for topic, n in sorted(s.logged.items()):
        print(f"  {topic}: {n}")
    for kind, n in sorted(s.rejected.items()):
        print(f"  rejected {kind}: {n}")
    for p in s.problems[:20]:
        print(f"  problem: {p}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
