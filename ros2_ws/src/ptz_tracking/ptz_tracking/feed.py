"""ROS-free deterministic input order and output grid of the tracker, shared by the node and the runner.

The tracker core is fed in an order that does not depend on when messages arrive: every input is
buffered with its stamp and released, once the clock has passed ``stamp + input_delay``, sorted by
(stamp, kind, source rank, arrival sequence per source). Outputs are computed at the grid stamps
t_k = k * period (k integer, times in ns since the clock's epoch), each from the inputs stamped
<= t_k - input_delay. Two runs that receive the same messages (a live run and the replay of its bag)
therefore give the same outputs, as long as every input arrives within input_delay of its stamp.

TrackerFeed is that whole contract around one Tracker (OrderedFeed and PublishGrid are its parts):
the tracker node adapts messages to it, and the in-process runner (ptz_eval.runner) drives it on
simulated time, so both compute the same tracks from the same inputs.

Work and memory are bounded: an input the core would refuse by itself (Tracker.precheck: malformed,
oversized, implausible, stamped outside the clock's window) is refused at receipt, never buffered; the
buffer holds at most ``max_buffered_per_source`` inputs of one source and ``max_buffered_inputs`` in
all, refusing the newest beyond them; and every grid stamp moves the core's clock
(Tracker.advance_to), so tracks coast and are deleted on time when no input comes.
"""

from __future__ import annotations

import dataclasses
import hashlib
import heapq
from collections import Counter
from typing import Any, Protocol

from ptz_core.camera import PtzCamera
from ptz_tracking.measurements import CameraFrame, GpsFix
from ptz_tracking.tracker import Tracker, TrackerConfig, TrackEstimate

KIND_FRAME = 0  # camera frames first at equal stamps (as the in-process runner orders them)
KIND_GPS = 1


class OrderedFeed:
    """Bounded reorder buffer: push(stamp_ns, kind, source, item) -> None or why it was refused;
    pop_until(horizon_ns) -> items in order."""

    def __init__(self, source_rank: dict[str, int] | None = None, max_items: int = 2000,
                 max_per_source: int = 500) -> None:
        self.source_rank = dict(source_rank or {})
        self.max_items = int(max_items)
        self.max_per_source = int(max_per_source)
        self._heap: list[tuple[int, int, int, str, int, Any]] = []
        self._seq: dict[str, int] = {}
        self._held: Counter = Counter()  # buffered items per source
        self.overflows: Counter = Counter()  # refused items by reason

    def __len__(self) -> int:
        return len(self._heap)

    @property
    def overflowed(self) -> int:
        """Items refused because the buffer was full (every reason)."""
        return sum(self.overflows.values())

    def most_held(self) -> int:
        """The most items one source has in the buffer."""
        return max(self._held.values(), default=0)

    def _rank(self, source: str) -> int:
        return self.source_rank.get(source, len(self.source_rank))

    def push(self, stamp_ns: int, kind: int, source: str, item: Any) -> str | None:
        """Buffer one input, or refuse it when its source holds max_per_source ("source_queue_full") or
        the buffer max_items ("queue_full") and return that reason.

        The newest is refused, not the oldest dropped: the buffered inputs are the next to be applied
        (dropping them would cut a hole just before the horizon, in every source's data, while a refused
        newest input only shortens the flooding source's), and an overflow is a flood, a clock that
        stopped or stamps far ahead, whose newest inputs are the ones least worth keeping.
        """
        reason = None
        if self._held[source] >= self.max_per_source:
            reason = "source_queue_full"
        elif len(self._heap) >= self.max_items:
            reason = "queue_full"
        if reason is not None:
            self.overflows[reason] += 1
            return reason
        seq = self._seq.get(source, 0)
        self._seq[source] = seq + 1
        self._held[source] += 1
        heapq.heappush(self._heap, (int(stamp_ns), int(kind), self._rank(source), source, seq, item))
        return None

    def pop_until(self, horizon_ns: int) -> list[Any]:
        """Every buffered item stamped <= horizon_ns, in (stamp, kind, rank, source, sequence) order."""
        out = []
        while self._heap and self._heap[0][0] <= horizon_ns:
            entry = heapq.heappop(self._heap)
            self._held[entry[3]] -= 1
            out.append(entry[-1])
        return out


class PublishGrid:
    """Grid stamps k * period_ns due at a clock reading: due(now_ns) -> new grid stamps (ns)."""

    def __init__(self, rate_hz: float, max_catch_up: int = 100) -> None:
        if not rate_hz > 0:
            raise ValueError(f"rate_hz must be > 0, got {rate_hz}")
        self.period_ns = round(1e9 / rate_hz)
        self.max_catch_up = int(max_catch_up)
        self.last_k: int | None = None
        self.skipped = 0
        self.jumps_back = 0

    def retime(self, rate_hz: float) -> None:
        """Go on at another rate: the next stamp is the new grid's first after the last one given."""
        if not rate_hz > 0:
            raise ValueError(f"rate_hz must be > 0, got {rate_hz}")
        last_ns = None if self.last_k is None else self.last_k * self.period_ns
        self.period_ns = round(1e9 / rate_hz)
        if last_ns is not None:
            self.last_k = last_ns // self.period_ns

    def due(self, now_ns: int) -> list[int]:
        """Grid stamps in (last published, now_ns]; the first call gives only the latest one.

        A clock that jumps back restarts the grid there; more than max_catch_up pending stamps
        (the clock jumped ahead) are skipped but the newest (counted in ``skipped``).
        """
        k_now = int(now_ns) // self.period_ns
        if self.last_k is not None and k_now < self.last_k:
            self.jumps_back += 1
            self.last_k = None
        if self.last_k is None:
            self.last_k = k_now - 1
        if k_now - self.last_k > self.max_catch_up:
            self.skipped += k_now - self.last_k - 1
            self.last_k = k_now - 1
        out = [k * self.period_ns for k in range(self.last_k + 1, k_now + 1)]
        self.last_k = max(self.last_k, k_now)
        return out


class SequenceGaps:
    """Messages a single publisher sent that a subscription never got, from its sequence numbers.

    Sequence numbers are per publisher and the middleware names no publisher, so only inputs with one
    publisher are checked (set_single); a number that goes back is a restarted publisher, not a gap.
    """

    def __init__(self) -> None:
        self._single: set[str] = set()
        self._last: dict[str, int] = {}

    def set_single(self, key: str, single: bool) -> None:
        """Whether key has exactly one publisher now (else its gaps mean nothing)."""
        if single:
            self._single.add(key)
        else:
            self._single.discard(key)
            self._last.pop(key, None)

    def missed(self, key: str, seq: int) -> int:
        """How many messages of key were skipped before this one, numbered seq (0: unknown)."""
        if key not in self._single or not 0 < seq < 2**63:
            return 0
        last = self._last.get(key)
        self._last[key] = seq
        return seq - last - 1 if last is not None and seq > last + 1 else 0


def seeded_id_seed(seed: int, first_stamp_s: float) -> int:
    """The track-id generator seed of a run: the run seed mixed with the stamp of its first input, so the
    same inputs give the same ids but a restart (a later first stamp) does not reuse them."""
    digest = hashlib.sha256(f"{seed}:{round(first_stamp_s * 1e9)}".encode()).digest()
    return int.from_bytes(digest[:8], "big")


class FeedHealth(Protocol):
    """Where TrackerFeed reports rejected inputs and events (the node's ptz_common.diagnostics.NodeHealth)."""

    def reject(self, kind: str, detail: str = "") -> None: ...

    def count(self, key: str, n: int = 1) -> None: ...


class FeedCounts:
    """A FeedHealth that only counts (the in-process runner, tests)."""

    def __init__(self) -> None:
        self.rejections: Counter = Counter()
        self.counters: Counter = Counter()

    def reject(self, kind: str, detail: str = "") -> None:
        self.rejections[kind] += 1

    def count(self, key: str, n: int = 1) -> None:
        self.counters[key] += n


class TrackerFeed:
    """One Tracker fed in deterministic order and read at the publish grid, as the tracker node does.

    receive() buffers an input (a late one, stamped at or before an already computed horizon, goes to
    the core at once through its out-of-order replay and is counted as ``late_input``; one the core
    refuses by itself, Tracker.precheck, is rejected at once with its reason: ``future_stamp`` more than
    ``max_future_s`` ahead of the clock, ``too_old`` ...; one the full buffer refuses is rejected as
    ``queue_full`` / ``source_queue_full``).  due(now_ns) computes every grid stamp the clock has
    reached: the inputs stamped <= t_k - input_delay applied in order, the core's clock moved to that
    horizon (coasting and deletion without input), then the tracks predicted to t_k (tentative ones
    only with include_tentative; updated_by over one publish period).  With a seed, the track ids
    come from seeded_id_seed(seed, first input's stamp).
    Core rejections are forwarded to health one by one with the input's description.
    """

    def __init__(self, cameras: list[PtzCamera], config: TrackerConfig,
                 datum: tuple[float, float, float] | None, rate_hz: float, input_delay_s: float,
                 seed: int | None = None,
                 source_rank: dict[str, int] | None = None, include_tentative: bool = False,
                 health: FeedHealth | None = None) -> None:
        self.config = config
        self.datum = datum
        self.seed = seed
        self.rate_hz = float(rate_hz)
        self.include_tentative = include_tentative
        self.health: FeedHealth = health if health is not None else FeedCounts()
        self._models = {c.camera_id: c for c in cameras}  # camera models incl. CameraInfo updates
        self.tracker = Tracker(cameras, config, datum=datum)
        self._seeded = False  # the core is rebuilt with the derived seed at the first input
        self.inputs = OrderedFeed(source_rank, config.max_buffered_inputs, config.max_buffered_per_source)
        self.grid = PublishGrid(rate_hz)
        self.delay_ns = round(input_delay_s * 1e9)
        self.horizon_ns: int | None = None  # inputs stamped <= this have been applied
        self.latest_tracks: list[TrackEstimate] = []  # of the latest grid stamp (what /tracks last held)

    def reconfigure(self, config: TrackerConfig, rate_hz: float, input_delay_s: float,
                    include_tentative: bool) -> None:
        """New tunables, output rate and input delay from the next grid stamp on (a parameter set at run
        time): the tracks and buffered inputs stay, the grid goes on at the new rate after its last stamp."""
        self.config = config
        self.tracker.reconfigure(dataclasses.replace(config, seed=self.tracker.config.seed))
        self.inputs.max_items = config.max_buffered_inputs
        self.inputs.max_per_source = config.max_buffered_per_source
        if rate_hz != self.rate_hz:
            self.grid.retime(rate_hz)
            self.rate_hz = float(rate_hz)
        self.delay_ns = round(input_delay_s * 1e9)
        self.include_tentative = include_tentative

    def camera(self, camera_id: str) -> PtzCamera | None:
        """The current model of a known camera, else None."""
        return self._models.get(camera_id)

    def add_camera(self, cam: PtzCamera) -> None:
        """Register or replace a camera model (e.g. from a new CameraInfo)."""
        self._models[cam.camera_id] = cam
        self.tracker.add_camera(cam)

    def refuses_frame_size(self, n_detections: int, what: str) -> bool:
        """Reject (too_many_detections) a frame of more than max_detections_per_frame detections, as
        receive would: the node asks before converting a message, whose cost the cap bounds too."""
        if n_detections <= self.config.max_detections_per_frame:
            return False
        self.health.reject("too_many_detections", f"{what}: {n_detections} detections")
        return True

    def receive(self, stamp_ns: int, kind: int, source: str, item: CameraFrame | GpsFix, now_s: float | None,
                what: str = "") -> None:
        """Take one input (KIND_FRAME / KIND_GPS from source, stamped stamp_ns); now_s is the clock, s
        (None before it runs); what describes the input in rejection reports."""
        reason = self.tracker.precheck(item, now_s)  # refused now: it would wait in the buffer for nothing
        if reason is not None:
            ahead = "" if now_s is None else f" (stamp {item.t_s - now_s:+.3f} s from the clock {now_s:.3f})"
            self.health.reject(reason, f"{what}{ahead}")
            return
        if self.horizon_ns is not None and stamp_ns <= self.horizon_ns:
            self.health.count("late_input")
            self._apply(item, now_s, what)
            return
        reason = self.inputs.push(stamp_ns, kind, source, (item, what))
        if reason is not None:
            self.health.reject(reason, f"{what}: {len(self.inputs)} inputs buffered")

    def stamps_due(self, now_ns: int) -> list[int]:
        """The grid stamps (ns) the clock reading now_ns has reached since the last call."""
        return self.grid.due(now_ns)

    def output_at(self, t_k_ns: int) -> list[TrackEstimate]:
        """Apply the inputs stamped <= t_k_ns - input_delay in order, then the tracks at t_k_ns."""
        horizon = t_k_ns - self.delay_ns
        t_k = t_k_ns / 1e9  # the correctly rounded seconds: the in-process runner's k / rate
        for item, what in self.inputs.pop_until(horizon):
            self._apply(item, t_k, what)
        self.horizon_ns = horizon if self.horizon_ns is None else max(self.horizon_ns, horizon)
        self.tracker.advance_to(self.horizon_ns / 1e9)  # coasting and deletion even without input
        tracks = self.tracker.tracks(t_k, include_tentative=self.include_tentative,
                                     updated_window_s=1.0 / self.rate_hz)
        self.latest_tracks = tracks
        return tracks

    def due(self, now_ns: int) -> list[tuple[int, list[TrackEstimate]]]:
        """(grid stamp ns, its tracks) for every grid stamp the clock reading now_ns has reached."""
        return [(t_k_ns, self.output_at(t_k_ns)) for t_k_ns in self.stamps_due(now_ns)]

    def _apply(self, item: CameraFrame | GpsFix, now_s: float | None, what: str) -> None:
        """One input into the core (seeding the track ids at the first one); rejections reported."""
        if not self._seeded:
            self._seeded = True
            if self.seed is not None:
                cfg = dataclasses.replace(self.config, seed=seeded_id_seed(self.seed, item.t_s))
                self.tracker = Tracker(list(self._models.values()), cfg, datum=self.datum)
        before = dict(self.tracker.rejections)
        try:
            if isinstance(item, CameraFrame):
                self.tracker.add_camera_frame(item, now_s=now_s)
            else:
                self.tracker.add_gps_fix(item, now_s=now_s)
        except (ValueError, TypeError) as exc:
            self.health.reject("malformed_detections" if isinstance(item, CameraFrame) else "malformed_fix",
                               f"{what}: {exc}")
            return
        for kind, n in self.tracker.rejections.items():
            for _ in range(n - before.get(kind, 0)):
                self.health.reject(kind, what)

    def diagnostics(self) -> dict[str, object]:
        """Core statistics and feed counters for /diagnostics."""
        tr = self.tracker
        vals: dict[str, object] = {f"core.{k}": v for k, v in sorted(tr.stats.items())}
        vals["n_tracks"] = tr.n_tracks
        vals["filter_time_s"] = f"{tr.filter_time_s:.3f}"
        vals["buffered_inputs"] = len(self.inputs)
        vals["buffer_overflows"] = self.inputs.overflowed
        vals["buffered_most_by_one_source"] = self.inputs.most_held()
        vals["grid_stamps_skipped"] = self.grid.skipped
        vals["clock_jumps_back"] = self.grid.jumps_back
        return vals
