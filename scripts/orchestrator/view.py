"""The command line of the Foxglove view: ``--view`` / ``--view-port`` of sim, live, record and replay
(which add the view node, orchestrator.compose.view_spec), and ``ptz view`` (the node alone, against a
running network, or a bag's view exported to an MCAP)."""

from __future__ import annotations

import argparse


def view_opts(sp: argparse.ArgumentParser) -> None:
    """--view and --view-port of sim, live, record and replay."""
    sp.add_argument("--view", action="store_true",
                    help="also run the Foxglove view: a Foxglove WebSocket server on 127.0.0.1 "
                         "(docs/view.md; --set view.host=0.0.0.0 to serve other machines)")
    sp.add_argument("--view-port", type=int, default=None,
                    help="port of the view's server (default 8765, config/view.yaml; 0: any free port)")


def view_parser(sp: argparse.ArgumentParser) -> None:
    """The options of `ptz view`."""
    sp.add_argument("--scenario", default=None, help="the network's scenario or live network YAML (default: "
                                                      "exercise; with --bag: the bag's)")
    sp.add_argument("--seed", type=int, default=0)
    sp.add_argument("--namespace", metavar="NS",
                    help="the network's namespace (with --bag: default the bag's)")
    sp.add_argument("--remap", action="append", metavar="FROM:=TO", help="a topic remap (as for sim)")
    sp.add_argument("--params-file", action="append", help="extra ROS parameter YAML")
    sp.add_argument("--set", action="append", metavar="view.PARAM=VALUE", help="e.g. view.host=0.0.0.0")
    sp.add_argument("--view-port", type=int, default=None, help="port (default 8765; 0: any free port)")
    sp.add_argument("--sim-time", action="store_true", help="the network runs on a sim clock (sim, replay)")
    sp.add_argument("--duration", type=float, default=None, help="stop after this many seconds")
    sp.add_argument("--bag", help="a bag to export instead of a running network (with --export)")
    sp.add_argument("--export", metavar="OUT_MCAP", help="the MCAP file the bag's view is written to")
    sp.add_argument("--export-rate", type=float, default=0.0,
                    help="render at most this often (Hz of bag time); 0: after every input")
    sp.add_argument("--overwrite", action="store_true", help="replace OUT_MCAP if it exists")
    sp.add_argument("--max-restarts", type=int, default=3)
    sp.add_argument("--run-dir", help="where the node's log and parameter file go (default: a temp dir)")
    sp.add_argument("--quiet", action="store_true", help="do not echo the node's output")


def export_args(args: argparse.Namespace) -> list[str]:
    """`ptz view --bag BAG --export OUT ...` as the arguments of ptz_view.export.main."""
    if not (args.bag and args.export):
        raise SystemExit("[ptz] view: --bag and --export go together")
    out = ["--bag", args.bag, "--export", args.export, "--seed", str(args.seed),
           "--rate", str(args.export_rate)]
    out += ["--scenario", args.scenario] if args.scenario else []
    out += ["--namespace", args.namespace] if args.namespace else []
    return out + (["--overwrite"] if args.overwrite else [])
