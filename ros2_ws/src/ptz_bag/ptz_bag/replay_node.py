"""Replay node: plays a rosbag2 bag (MCAP or sqlite3, metadata v4-9, or a single .mcap/.db3).

Thin adapter over ptz_bag: messages are published as the bag's raw CDR bytes
(`publisher.publish(bytes)`, no deserialisation) with the recorded timing divided by `rate`, from a
dedicated playback thread (so timing does not depend on executor load). Payloads are read from the
bag's storage files as they are played (the next one is read ahead while waiting for its time), so
the node's memory does not grow with the bag. QoS per topic comes from the
recorded offered profiles (latched topics stay transient_local) with overrides. Services (node
private): ~/pause, ~/resume, ~/play_next (std_srvs/Trigger), ~/seek (ptz_msgs/Seek),
~/set_rate (ptz_msgs/SetRate). With publish_clock, /clock (rosgraph_msgs/Clock) carries the bag time
for nodes on use_sim_time (remap it with the network's: ``-r /clock:=/NS/clock``). Topics are published
on their recorded (absolute) names, remapped by ``remap``; with ``namespace`` those under the bag's
recorded namespace (``bag_namespace``, default its custom_data 'namespace', else the root) move into
that namespace (the bag of a network recorded in /a replayed for a network in /b). A bag with
problems (truncated, corrupt, unsupported serialization, impossible log times) plays what is
readable, then the node reports the problems and exits 1; an unfinished bag (a killed recorder's)
plays with a warning.

Rate 0 never drops silently: with `pace_topic` it holds messages back while that topic's latest
stamp (a consumer's output, the tracker's tracks) is more than `pace_lag_s` behind, since an
acknowledged sample can still be overwritten in a slow node's keep-last queue; without a consumer to
pace it, it waits for every subscriber's acknowledgement every `ack_window` messages of a reliable
topic. At the end it
logs what each topic delivered (published, acknowledged by all subscribers) and checks the consumers'
own counts (`check_counts`, from their /diagnostics): a shortfall is an error and exit code 3.
"""

from __future__ import annotations

import threading
import time
import traceback
from collections import deque
from collections.abc import Callable
from pathlib import Path
from typing import Any

import rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger

from ptz_bag.errors import BagError, QosError
from ptz_bag.player import (
    PlaybackOptions,
    Player,
    parse_remaps,
    plan_indices,
    published_name,
    recorded_namespace,
    select_topics,
    window_ns,
)
from ptz_bag.qos import QosSpec, parse_qos_overrides, playback_qos
from ptz_bag.reader import open_bag
from ptz_bag.replay_delivery_node import ReplayDelivery
from ptz_bag.typestore import load_msg_type
from ptz_common.diagnostics import NodeHealth
from ptz_common.node_main import run_node
from ptz_common.params import declare_params
from ptz_core.names import normalize_namespace
from ptz_core.parameters import load_schema
from ptz_msgs.srv import Seek, SetRate

NS = 1_000_000_000
PUBLISH_ATTEMPTS = 100  # tries of one message when the middleware refuses it (full reliable history)
EXIT_PROBLEMS = 1  # the bag had problems (played what was readable) or nothing could be played
EXIT_UNDELIVERED = 3  # played to the end, but a consumer's count says messages did not arrive


def qos_profile(spec: QosSpec) -> QoSProfile:
    """QosSpec (names) -> rclpy QoSProfile."""
    return QoSProfile(
        history=HistoryPolicy.KEEP_ALL if spec.history == "keep_all" else HistoryPolicy.KEEP_LAST,
        depth=max(1, spec.depth),
        reliability=(
            ReliabilityPolicy.BEST_EFFORT if spec.reliability == "best_effort" else ReliabilityPolicy.RELIABLE
        ),
        durability=(
            DurabilityPolicy.TRANSIENT_LOCAL
            if spec.durability == "transient_local"
            else DurabilityPolicy.VOLATILE
        ),
    )


class ReplayNode(Node):
    """Publishes a bag's messages; see the module docstring."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("replay", **kwargs)
        self.health = h = NodeHealth(self, period_s=1.0)
        p = declare_params(self, load_schema("ptz_bag", "replay"), h)
        bag_path = p["bag_path"]
        self.opts = PlaybackOptions(
            topics=[t for t in p["topics"] if t], topics_regex=p["topics_regex"],
            exclude_topics=[t for t in p["exclude_topics"] if t], exclude_regex=p["exclude_regex"],
            start_offset_s=p["start_offset_s"], duration_s=p["duration_s"], until_ns=p["until_ns"],
            loop=p["loop"], rate=p["rate"], start_paused=p["start_paused"])
        self.publish_clock, self.exit_on_end = p["publish_clock"], p["exit_on_end"]
        try:
            self.opts.remap = parse_remaps(p["remap"])
        except ValueError as exc:
            h.reject("bad_parameter", str(exc))
        if not bag_path:
            raise BagError("parameter bag_path is empty: give the bag folder or .mcap/.db3 file")

        self.bag = open_bag(Path(bag_path).expanduser())
        self._report_bag(bag_path)
        self._set_namespaces(p["namespace"], p["bag_namespace"])
        log = self.get_logger()
        overrides, errors = parse_qos_overrides(p["qos_overrides_path"], p["qos_overrides_yaml"])
        for err in errors:
            h.reject("bad_parameter", err)

        topic_ids, notes = select_topics(self.bag, self.opts)
        for n in notes:
            log.warning(n)
        self.publishers_by_topic: dict[int, Any] = {}
        self.qos_used: dict[str, QosSpec] = {}  # bag topic name -> QoS published with
        self.skipped: dict[str, str] = {}
        for info in self.bag.topics:
            if info.unplayable is not None and info.index not in topic_ids:
                self.skipped[info.name] = info.unplayable
        for ti in topic_ids:
            self._add_publisher(ti, overrides)
        self.plan = plan_indices(self.bag, list(self.publishers_by_topic), self.opts)
        begin_ns, end_ns = window_ns(self.bag, self.opts)
        self.window = (begin_ns, end_ns)
        self.player = Player(
            self.bag.t_ns[self.plan],
            rate=self.opts.rate,
            loop=self.opts.loop,
            paused=self.opts.start_paused,
            begin_ns=begin_ns,
        )
        self.published = 0
        # (plan position, wall monotonic ns) of the latest publishes, for tests and the benchmark
        self.publish_log: deque[tuple[int, int]] = deque(maxlen=200_000)
        self.exit_code = 0
        self.done = threading.Event()
        self._cond = threading.Condition()
        self.delivery = ReplayDelivery(self, p, begin_ns, h, self.publishers_by_topic, self._cond)
        self._stop = False
        self._last_clock_ns = 0
        self._clock_pub = (
            self.create_publisher(Clock, "/clock", QoSProfile(depth=1)) if self.publish_clock else None
        )
        if self._clock_pub is not None:
            self.create_timer(1.0 / p["clock_hz"], self._on_clock_timer)
        if p["progress_period_s"] > 0:
            self.create_timer(p["progress_period_s"], self._log_progress)
        self.create_service(Trigger, "~/pause", self._srv_pause)
        self.create_service(Trigger, "~/resume", self._srv_resume)
        self.create_service(Trigger, "~/play_next", self._srv_play_next)
        self.create_service(Seek, "~/seek", self._srv_seek)
        self.create_service(SetRate, "~/set_rate", self._srv_set_rate)
        h.add_provider(self._stats)
        log.info(
            f"playing {bag_path}: {len(self.plan)} of {self.bag.message_count} messages on "
            f"{len(self.publishers_by_topic)} topics, storage {self.bag.storage_id}, metadata "
            f"version {self.bag.version}, rate {self.opts.rate:g}"
            f"{', looping' if self.opts.loop else ''}{', paused' if self.opts.start_paused else ''}"
        )
        self._delay_s = p["delay_s"]
        # in the initial delay (and the wait for the checked nodes): /clock stays at the bag's start
        self._waiting = self._delay_s > 0 or bool(self.delivery.checks)
        self._ahead: tuple[int, bytes] | None = None  # (bag index, payload) read ahead of its time
        self._thread = threading.Thread(target=self._run, name="replay", daemon=True)
        self._thread.start()

    def _stats(self) -> dict[str, object]:
        return {"published": self.published, "planned": len(self.plan), "skipped_topics": len(self.skipped),
                "skipped_records": self.bag.impossible_times, "bag_problems": len(self.bag.problems),
                "bag_unfinished": len(self.bag.unfinished), "paused": self.player.paused,
                "rate": self.player.rate, **self.delivery.stats()}

    # --- configuration ----------------------------------------------------------------------
    def _set_namespaces(self, namespace: str, bag_namespace: str) -> None:
        """The namespace to publish in and the bag's own (a bad value is rejected: names as recorded)."""
        try:
            self.opts.bag_namespace = normalize_namespace(bag_namespace) if bag_namespace else \
                recorded_namespace(self.bag)
            self.opts.namespace = normalize_namespace(namespace) if namespace else ""
        except ValueError as exc:
            self.health.reject("bad_parameter", str(exc))
            self.opts.namespace = ""

    def _report_bag(self, bag_path: str) -> None:
        log = self.get_logger()
        for w in self.bag.warnings:
            log.warning(f"bag: {w}")
        for prob in self.bag.problems:
            log.error(f"bag problem: {prob}")
        if self.bag.problems:
            log.error(
                f"bag {bag_path} has {len(self.bag.problems)} problem(s): playing what is "
                "readable, then exiting non-zero"
            )

    def _add_publisher(self, ti: int, overrides: dict[str, dict[str, Any]]) -> None:
        """The publisher of bag topic ti (remapped, recorded QoS with overrides), or why it is skipped."""
        info = self.bag.topics[ti]
        log = self.get_logger()
        try:
            msg_type = load_msg_type(info.type)
        except (ImportError, AttributeError, ValueError) as exc:
            self.skipped[info.name] = f"type {info.type} cannot be loaded ({exc})"
            log.warning(f"skipping topic {info.name}: type {info.type} cannot be loaded ({exc})")
            self.health.count("skipped_topics")
            return
        out_name = published_name(info.name, self.opts)
        try:
            spec, note = playback_qos(info.offered_qos, overrides.get(info.name) or overrides.get(out_name))
        except QosError as exc:
            self.health.reject("bad_qos_override", f"{info.name}: {exc}")
            spec, note = playback_qos(info.offered_qos)
        if note:
            log.warning(f"topic {info.name}: {note}")
        try:
            self.publishers_by_topic[ti] = self.create_publisher(msg_type, out_name, qos_profile(spec))
        except Exception as exc:  # noqa: BLE001 - e.g. an invalid topic name after remap
            self.skipped[info.name] = f"cannot publish on {out_name!r} ({exc})"
            log.error(f"skipping topic {info.name}: cannot publish on {out_name!r} ({exc})")
            return
        self.qos_used[info.name] = spec

    # --- playback thread --------------------------------------------------------------------
    def _run(self) -> None:
        """The playback thread: an error in it ends the replay with EXIT_PROBLEMS, never a node that
        runs on with nothing left to do (done set, the node shut down as at the bag's end)."""
        try:
            self._play()
        except Exception:  # noqa: BLE001 - whatever broke playback, the run must end and say why
            self.get_logger().error("playback failed:\n" + traceback.format_exc())
            self.exit_code = EXIT_PROBLEMS
            self._end()

    def _play(self) -> None:
        if self._waiting:
            with self._cond:
                self._cond.wait_for(lambda: self._stop, timeout=self._delay_s)
            self.delivery.wait_for_checked_subscribers(lambda: self._stop)
            with self._cond:
                if not self._stop:
                    self.player.seek(self.player.begin_ns)  # re-anchor after the delay
                self._waiting = False
        self._read_ahead()
        while True:
            with self._cond:
                if self._stop:
                    return
                wait = self.player.wait_s()
                if wait is None:
                    if self.player.finished:
                        break
                    self._cond.wait(0.5)  # paused: woken by a service call
                    continue
                if wait > 0:
                    self._cond.wait(min(wait, 0.5))
                    continue
                cursor = self.player.cursor  # rate 0: the next message waits while the consumer is behind
                if cursor < len(self.plan) and self.delivery.hold(int(self.bag.t_ns[self.plan[cursor]]),
                                                                  self.player.rate):
                    self._cond.wait(0.05)
                    continue
                pos = self.player.pop()
            self._publish(pos)
            self._read_ahead()
        self._finish()

    def _read(self, idx: int) -> bytes | None:
        """Payload of bag message idx (the one read ahead, if it is that one); None if unreadable."""
        ahead = self._ahead
        if ahead is not None and ahead[0] == idx:
            return ahead[1]
        try:
            return self.bag.payload(idx)
        except BagError as exc:  # the storage file changed or vanished since it was opened
            self.bag.problems.append(str(exc))
            self.health.reject("read_failed", str(exc))
            return None

    def _read_ahead(self) -> None:
        """Read the next planned payload now, so it goes out on time whatever the storage costs."""
        with self._cond:
            cursor = self.player.cursor
        if cursor < len(self.plan):
            idx = int(self.plan[cursor])
            data = self._read(idx)
            self._ahead = (idx, data) if data is not None else None

    def _publish(self, pos: int) -> None:
        idx = int(self.plan[pos])
        data = self._read(idx)
        if data is None:
            return
        if self._clock_pub is not None:
            self._send_clock(int(self.bag.t_ns[idx]))
        ti = int(self.bag.topic_index[idx])
        pub = self.publishers_by_topic[ti]
        for attempt in range(PUBLISH_ATTEMPTS):
            try:
                pub.publish(data)
                break
            except Exception as exc:  # noqa: BLE001 - a failed publish is retried, then counted
                # A reliable KEEP_ALL writer whose history is full refuses the sample after its
                # blocking time (rate 0 with a slow subscriber): wait for acks and try again.
                if self._stop or attempt == PUBLISH_ATTEMPTS - 1:
                    self.health.reject("publish_failed", repr(exc))
                    return
                self.health.count("publish_retries")
                time.sleep(0.002)
        self.publish_log.append((pos, time.monotonic_ns()))
        self.published += 1
        reliable = self.qos_used[self.bag.topics[ti].name].reliability != "best_effort"
        self.delivery.published(ti, pub, reliable, self.player.rate)

    def _send_clock(self, bag_ns: int) -> None:
        bag_ns = max(bag_ns, self._last_clock_ns)  # /clock never goes back (except on seek/loop)
        self._last_clock_ns = bag_ns
        msg = Clock()
        msg.clock.sec, msg.clock.nanosec = divmod(bag_ns, NS)
        assert self._clock_pub is not None  # called only with a /clock publisher
        try:
            self._clock_pub.publish(msg)
        except Exception as exc:  # noqa: BLE001
            self.health.reject("publish_failed", repr(exc))

    def _on_clock_timer(self) -> None:
        with self._cond:
            if self.player.paused and self._last_clock_ns:
                return
            # during delay_s the bag time stands at the start (the clock must not run ahead of the data)
            now = self.player.begin_ns if self._waiting else self.player.bag_now_ns()
        self._send_clock(now)

    def _finish(self) -> None:
        log = self.get_logger()
        log.info(f"playback finished: {self.published} messages published")
        self.delivery.report()
        delivered = self.delivery.check_counts(lambda: self._stop) if self.delivery.checks else True
        for name, why in self.skipped.items():
            log.warning(f"topic {name} was not played: {why}")
        if self.bag.unfinished:
            log.warning(f"the bag was unfinished ({', '.join(self.bag.unfinished)}: recovered by reading "
                        "the records in order; ./scripts/ptz bag reindex finishes it)")
        if self.bag.problems:
            log.error(
                f"bag {self.bag.path} had {len(self.bag.problems)} problem(s); played what was "
                "readable:\n  " + "\n  ".join(self.bag.problems)
            )
            self.exit_code = EXIT_PROBLEMS
        elif not self.publishers_by_topic and any(
                t.message_count for t in self.bag.topics if t.name in self.skipped):
            log.error("no topic of the bag could be played (see the warnings above)")
            self.exit_code = EXIT_PROBLEMS
        elif not delivered:
            self.exit_code = EXIT_UNDELIVERED
        self._end()

    def _end(self) -> None:
        """Playback is over (to the end, or failed): say so and, with exit_on_end, end the node."""
        self.done.set()
        if self.exit_on_end:
            rclpy.try_shutdown(context=self.context)

    def _log_progress(self) -> None:
        with self._cond:
            pl = self.player
            pos, now = pl.cursor, pl.bag_now_ns()
            paused, rate = pl.paused, pl.rate
        begin, _ = self.window
        end = int(self.bag.t_ns[self.plan[-1]]) if len(self.plan) else begin
        span = max(end - begin, 1)
        frac = min(max((now - begin) / span, 0.0), 1.0)
        waits = self.delivery.waits_text() if rate <= 0 else ""
        self.get_logger().info(
            f"[{'paused' if paused else 'playing'}] bag time {(now - begin) / NS:8.2f} / {span / NS:.2f} s "
            f"({100 * frac:5.1f} %), {pos}/{len(self.plan)} msgs, rate {rate:g}x{waits}"
        )

    # --- services ---------------------------------------------------------------------------
    def _control(self, fn: Callable[[], Any]) -> tuple[bool, str]:
        with self._cond:
            try:
                msg = fn()
            except ValueError as exc:
                return False, str(exc)
            self._cond.notify_all()
        return True, msg or "ok"

    def _srv_pause(self, _req, resp):
        resp.success, resp.message = self._control(lambda: self.player.pause())
        return resp

    def _srv_resume(self, _req, resp):
        resp.success, resp.message = self._control(lambda: self.player.resume())
        return resp

    def _srv_play_next(self, _req, resp):
        with self._cond:
            if not self.player.paused:
                resp.success, resp.message = False, "play_next works only while paused"
                return resp
            pos = self.player.play_next()
        if pos is None:
            resp.success, resp.message = False, "no message left to play"
            return resp
        self._publish(pos)
        resp.success, resp.message = True, f"published message {pos + 1}/{len(self.plan)}"
        if self.player.finished and self.player.cursor >= len(self.plan):
            with self._cond:
                self._cond.notify_all()
        return resp

    def _srv_seek(self, req, resp):
        t_ns = int(req.time.sec) * NS + int(req.time.nanosec)
        resp.success, resp.message = self._control(lambda: self.player.seek(t_ns))
        if resp.success:
            resp.message = f"now at message {self.player.cursor + 1}/{len(self.plan)}"
        return resp

    def _srv_set_rate(self, req, resp):
        resp.success, resp.message = self._control(lambda: self.player.set_rate(float(req.rate)))
        return resp

    def destroy_node(self) -> None:
        with self._cond:
            self._stop = True
            self._cond.notify_all()
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout=2.0)
        if not self._thread.is_alive():
            self.bag.close()
        super().destroy_node()


def run_bag_node(node_class: Callable[[], Node], args: list[str] | None, stop_on_signal: bool = False) -> int:
    """run_node for the bag nodes: when the run itself ended well, the node's exit_code (its problems)."""
    holder: dict[str, Any] = {}

    def factory() -> Node:
        holder["node"] = node_class()
        return holder["node"]

    code = run_node(factory, args, stop_on_signal=stop_on_signal)
    if code == 0 and "node" in holder:
        code = holder["node"].exit_code
    return code


def main(args: list[str] | None = None) -> int:
    """Entry point (console script replay_node); exit code 1 when the bag had problems."""
    return run_bag_node(ReplayNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
