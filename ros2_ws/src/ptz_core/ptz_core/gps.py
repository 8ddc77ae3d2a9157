"""GPS receivers as real ones behave (ROS-free): the error processes of a simulated unit and the
recorded tracks a unit replays.  The world (ptz_core.world), the in-process evaluation and the
scenario loader share them.

A simulated fix is the carrier's centre plus white noise (drawn by the caller: ``noise_std_m`` per
horizontal axis, ``vertical_noise_std_m``) and the errors of ``GpsErrorModel`` (all off by default, so
a unit that asks for none gives the iid fixes of before):

- a slowly wandering bias per axis, first-order Gauss-Markov (stationary sigma ``bias_sigma_m``
  horizontally, ``vertical_bias_sigma_m`` vertically; correlation times ``bias_tau_s``,
  ``vertical_bias_tau_s``), sampled exactly between fixes: a real receiver's altitude wanders tens of
  metres over minutes while its horizontal track stays within metres;
- multipath episodes: Poisson onsets (``multipath_rate_hz``) of a constant offset N(0,
  ``multipath_std_m``^2) per horizontal axis (``multipath_vertical_std_m`` vertically) lasting an
  exponential time (mean ``multipath_duration_s``);
- outages: Poisson onsets (``outage_rate_hz``) of fix-less bursts of exponential length (mean
  ``outage_duration_s``), beside the iid ``dropout_prob``;
- a reported covariance that is itself wrong: diag(``reported_noise_std_m``^2 twice,
  ``reported_vertical_noise_std_m``^2) (default: the white noise's), times a per-fix log-normal factor
  exp(2 ``reported_std_jitter`` N(0, 1)), blind to the bias and multipath, as a receiver's DOP-based
  estimate is.

A recorded track (``RecordedTrack``) is what a real receiver said: stamped lat/lon/alt with irregular
times and gaps, read from a CSV file (``read_track_csv``) or a bag topic of sensor_msgs/NavSatFix (through
ptz_bag's reader, found as the ``ptz.recorded_gps`` entry point ``bag``, since ptz_bag depends on
ptz_core and not the other way round).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, fields
from importlib.metadata import entry_points
from pathlib import Path

import numpy as np

from ptz_core import geodesy

# sensor_msgs/NavSatFix position_covariance_type values (here so the core needs no ROS import)
COVARIANCE_TYPE_UNKNOWN = 0
COVARIANCE_TYPE_APPROXIMATED = 1
COVARIANCE_TYPE_DIAGONAL_KNOWN = 2
COVARIANCE_TYPE_KNOWN = 3
COVARIANCE_TYPES = (COVARIANCE_TYPE_UNKNOWN, COVARIANCE_TYPE_APPROXIMATED, COVARIANCE_TYPE_DIAGONAL_KNOWN,
                    COVARIANCE_TYPE_KNOWN)


@dataclass(frozen=True)
class GpsErrorModel:
    """The error processes of a simulated receiver beyond its white noise (module docstring); m, s, Hz."""

    bias_sigma_m: float = 0.0  # Gauss-Markov bias per horizontal axis: stationary sigma
    bias_tau_s: float = 300.0  # ... and correlation time
    vertical_bias_sigma_m: float = 0.0  # the same vertically (real receivers: tens of metres)
    vertical_bias_tau_s: float = 300.0
    multipath_rate_hz: float = 0.0  # episodes begin at this Poisson rate
    multipath_std_m: float = 0.0  # an episode's constant offset per horizontal axis
    multipath_vertical_std_m: float = 0.0  # ... and vertically
    multipath_duration_s: float = 10.0  # mean length of an episode (exponential)
    outage_rate_hz: float = 0.0  # fix-less bursts begin at this Poisson rate
    outage_duration_s: float = 10.0  # mean length of a burst (exponential)
    reported_noise_std_m: float | None = None  # the horizontal sigma the receiver states (None: noise_std_m)
    reported_vertical_noise_std_m: float | None = None  # ... vertically (None: vertical_noise_std_m)
    reported_std_jitter: float = 0.0  # sigma of the log of a per-fix factor on the stated sigmas


#: the scenario keys of GpsErrorModel (a GPS unit's or gps_defaults' entries)
ERROR_KEYS = frozenset(f.name for f in fields(GpsErrorModel))


@dataclass
class ReceiverError:
    """A receiver's error at one fix: offset added to the truth, whether it has no fix, what it reports."""

    offset_m: np.ndarray  # (3,) ENU
    outage: bool
    reported_cov_m2: np.ndarray  # (3, 3) ENU


class _Episodes:
    """Poisson onsets at rate_hz of episodes of exponential length (mean duration_s), from t = 0.

    Drawn in event order, so which episode covers a time does not depend on when it is asked."""

    def __init__(self, rate_hz: float, duration_s: float, rng: np.random.Generator) -> None:
        self.rate_hz, self.duration_s, self.rng = rate_hz, duration_s, rng
        self.next_onset_s = rng.exponential(1.0 / rate_hz) if rate_hz > 0 else math.inf
        self.end_s = -math.inf
        self.started = 0  # episodes begun so far

    def active(self, t_s: float) -> bool:
        """Whether an episode covers t_s (a new one draws its value with ``on_start``)."""
        while self.next_onset_s <= t_s:
            self.end_s = self.next_onset_s + self.rng.exponential(self.duration_s)
            self.started += 1
            self.on_start()
            self.next_onset_s = self.end_s + self.rng.exponential(1.0 / self.rate_hz)
        return t_s < self.end_s

    def on_start(self) -> None:
        """Hook: an episode began (multipath draws its offset)."""


class _Multipath(_Episodes):
    def __init__(self, model: GpsErrorModel, rng: np.random.Generator) -> None:
        h, v = model.multipath_std_m, model.multipath_vertical_std_m
        self.sigma_m = np.array([h, h, v])
        self.offset_m = np.zeros(3)
        super().__init__(model.multipath_rate_hz, model.multipath_duration_s, rng)

    def on_start(self) -> None:
        self.offset_m = self.rng.standard_normal(3) * self.sigma_m


class GpsErrorProcess:
    """One receiver's errors over time (``at`` in non-decreasing time; deterministic for its rng).

    rng is the unit's own stream (``error_rng``): switching a process on changes no other draw.  Each
    process draws from a child stream of it, so the multipath episodes and outages are the same whenever
    (and however often) they are asked; the bias is sampled at the times asked."""

    def __init__(self, model: GpsErrorModel, noise_std_m: float, vertical_noise_std_m: float,
                 rng: np.random.Generator) -> None:
        self.model = m = model
        bias_rng, multipath_rng, outage_rng, self.rng = (np.random.default_rng(s) for s in rng.integers(
            0, 2**63, size=4))
        rh = noise_std_m if m.reported_noise_std_m is None else m.reported_noise_std_m
        rv = m.reported_vertical_noise_std_m
        rv = vertical_noise_std_m if rv is None else rv
        self.reported_cov_m2 = np.diag([rh**2, rh**2, rv**2])
        self.bias_sigma_m = np.array([m.bias_sigma_m, m.bias_sigma_m, m.vertical_bias_sigma_m])
        self.bias_tau_s = np.array([m.bias_tau_s, m.bias_tau_s, m.vertical_bias_tau_s])
        self.has_bias = bool(np.any(self.bias_sigma_m > 0))
        self.bias_m = np.zeros(3)
        self._bias_t_s: float | None = None
        self._bias_rng = bias_rng
        self.multipath = _Multipath(m, multipath_rng)
        self.outages = _Episodes(m.outage_rate_hz, m.outage_duration_s, outage_rng)

    def bias_at(self, t_s: float) -> np.ndarray:
        """The Gauss-Markov bias at t_s (exact: b <- phi b + sigma sqrt(1 - phi^2) w, phi = e^(-dt/tau);
        stationary at the first call)."""
        if not self.has_bias:
            return self.bias_m
        w = self._bias_rng.standard_normal(3)
        if self._bias_t_s is None:
            self.bias_m = self.bias_sigma_m * w
        else:
            phi = np.exp(-max(t_s - self._bias_t_s, 0.0) / self.bias_tau_s)
            self.bias_m = phi * self.bias_m + self.bias_sigma_m * np.sqrt(1.0 - phi**2) * w
        self._bias_t_s = t_s
        return self.bias_m

    def at(self, t_s: float) -> ReceiverError:
        """The receiver's error at a fix time t_s, s."""
        offset = self.bias_at(t_s).copy()
        if self.multipath.active(t_s):
            offset += self.multipath.offset_m
        outage = self.outages.active(t_s)
        cov = self.reported_cov_m2.copy()
        if self.model.reported_std_jitter > 0:
            cov = cov * math.exp(2.0 * self.model.reported_std_jitter * self.rng.standard_normal())
        return ReceiverError(offset, outage, cov)


def error_rng(seed: int, unit_index: int) -> np.random.Generator:
    """The error-process stream of the unit_index-th GPS unit of a run seeded seed."""
    return np.random.default_rng([int(seed), 8, int(unit_index)])


# ---------------------------------------------------------------------------------------- recorded tracks
class TrackFileError(ValueError):
    """A recorded track cannot be read; the message names the problem (and the line of a CSV)."""


@dataclass
class RecordedTrack:
    """A receiver's recorded fixes, time order: t_s (K,) s; lat_deg, lon_deg, alt_m (K,) (NaN altitude: a
    2D fix); cov_enu_m2 (K, 3, 3) and covariance_type (K,) as NavSatFix states them; source names the file
    (and topic)."""

    source: str
    t_s: np.ndarray
    lat_deg: np.ndarray
    lon_deg: np.ndarray
    alt_m: np.ndarray
    cov_enu_m2: np.ndarray
    covariance_type: np.ndarray

    def __len__(self) -> int:
        return int(self.t_s.size)

    def shifted(self, offset_s: float) -> RecordedTrack:
        """The track with offset_s added to every time."""
        return RecordedTrack(self.source, self.t_s + offset_s, self.lat_deg, self.lon_deg, self.alt_m,
                             self.cov_enu_m2, self.covariance_type)

    def window(self, t0_s: float, t1_s: float) -> RecordedTrack:
        """The fixes with t0_s <= t_s <= t1_s."""
        k = (self.t_s >= t0_s) & (self.t_s <= t1_s)
        return RecordedTrack(self.source, self.t_s[k], self.lat_deg[k], self.lon_deg[k], self.alt_m[k],
                             self.cov_enu_m2[k], self.covariance_type[k])

    def enu_m(self, datum: geodesy.Datum) -> np.ndarray:
        """(K, 3) fixes in the map frame about datum (a 2D fix at the datum's altitude)."""
        alt = np.where(np.isfinite(self.alt_m), self.alt_m, float(datum[2]))
        return geodesy.wgs84_to_enu(self.lat_deg, self.lon_deg, alt, datum).reshape(-1, 3)

    def mean_rate_hz(self) -> float:
        """Fixes per second over the track's span (1 Hz for a single fix)."""
        span = float(self.t_s[-1] - self.t_s[0]) if len(self) > 1 else 0.0
        return (len(self) - 1) / span if span > 0 else 1.0

    def stated_sigma_m(self, default_m: float) -> tuple[float, float]:
        """Median stated (horizontal per axis, vertical) sigma, m; default_m where no fix states one."""
        known = self.covariance_type != COVARIANCE_TYPE_UNKNOWN
        if not known.any():
            return default_m, default_m
        c = self.cov_enu_m2[known]
        return (float(np.median(np.sqrt((c[:, 0, 0] + c[:, 1, 1]) / 2.0))),
                float(np.median(np.sqrt(c[:, 2, 2]))))


def _track_from_rows(source: str, t: list[float], lat: list[float], lon: list[float], alt: list[float],
                     cov: list[np.ndarray], ctype: list[int]) -> RecordedTrack:
    """A RecordedTrack from parallel lists, checked: times finite and non-decreasing, lat/lon in range,
    stated covariances symmetric positive semi-definite."""
    if not t:
        raise TrackFileError("holds no fix")
    tt = np.array(t, dtype=float)
    back = np.flatnonzero(np.diff(tt) < 0)
    if back.size:
        i = int(back[0]) + 1
        raise TrackFileError(f"fix {i + 1}: time {tt[i]} goes back from {tt[i - 1]} (times must not "
                             "decrease)")
    C = np.array(cov, dtype=float).reshape(-1, 3, 3)
    types = np.array(ctype, dtype=int)
    for k in np.flatnonzero(types != COVARIANCE_TYPE_UNKNOWN):
        c = C[k]
        if not np.allclose(c, c.T, atol=1e-9) or np.linalg.eigvalsh(c).min() < -1e-9:
            raise TrackFileError(f"fix {k + 1}: covariance {c.ravel().tolist()} is not symmetric positive "
                                 "semi-definite")
    return RecordedTrack(source, tt, np.array(lat, dtype=float), np.array(lon, dtype=float),
                         np.array(alt, dtype=float), C, types)


#: CSV column names (first matching alias of each): required t, lat, lon; optional alt and covariance
CSV_COLUMNS = {"t": ("t_s", "t", "time_s"), "lat": ("lat_deg", "lat", "latitude"),
               "lon": ("lon_deg", "lon", "longitude"), "alt": ("alt_m", "alt", "altitude")}
CSV_STD_COLUMNS = ("std_e_m", "std_n_m", "std_u_m")
CSV_COV_COLUMNS = tuple(f"cov_{i}" for i in range(9))


@dataclass
class _CsvLayout:
    """Where read_track_csv finds each value in a row."""

    header: list[str]
    col: dict[str, int]  # t, lat, lon (, alt)
    std: list[int]  # the std_*_m columns, or none
    cov: list[int]  # the cov_0..cov_8 columns, or none
    cov_type: int | None

    @classmethod
    def of(cls, header: list[str], line: int) -> _CsvLayout:
        col: dict[str, int] = {}
        for key, aliases in CSV_COLUMNS.items():
            found = [a for a in aliases if a in header]
            if found:
                col[key] = header.index(found[0])
        missing = [CSV_COLUMNS[k][0] for k in ("t", "lat", "lon") if k not in col]
        if missing:
            raise TrackFileError(f"line {line}: header {header} lacks column(s) {missing}")
        std = [header.index(c) for c in CSV_STD_COLUMNS if c in header]
        cov = [header.index(c) for c in CSV_COV_COLUMNS if c in header]
        if (std and cov) or len(std) not in (0, 3) or len(cov) not in (0, 9):
            raise TrackFileError(f"line {line}: a covariance needs all of {list(CSV_STD_COLUMNS)} or all of "
                                 "cov_0..cov_8 (not both)")
        return cls(header, col, std, cov, header.index("cov_type") if "cov_type" in header else None)


def _csv_number(row: list[str], i: int, name: str, line: int, nan_ok: bool = False) -> float:
    """Field i of a CSV row as a finite number (nan_ok: empty or nan is NaN)."""
    s = row[i].strip()
    if nan_ok and s.lower() in ("", "nan"):
        return math.nan
    try:
        v = float(s)
    except ValueError:
        raise TrackFileError(f"line {line}: {name} {s!r} is not a number") from None
    if not math.isfinite(v):
        raise TrackFileError(f"line {line}: {name} {s!r} is not finite")
    return v


_Fix = tuple[float, float, float, float, np.ndarray, int]  # t, lat, lon, alt, cov (3, 3), covariance type


def _csv_fix(lay: _CsvLayout, row: list[str], line: int) -> _Fix:
    """One data row's fix."""
    if len(row) != len(lay.header):
        raise TrackFileError(f"line {line}: {len(row)} fields, the header has {len(lay.header)}")
    t, lat, lon = (_csv_number(row, lay.col[k], CSV_COLUMNS[k][0], line) for k in ("t", "lat", "lon"))
    if abs(lat) > 90.0 or abs(lon) > 180.0:
        raise TrackFileError(f"line {line}: lat/lon ({lat}, {lon}) out of range")
    alt = _csv_number(row, lay.col["alt"], "alt_m", line, nan_ok=True) if "alt" in lay.col else math.nan
    if lay.std:
        s = np.array([_csv_number(row, i, lay.header[i], line) for i in lay.std])
        if np.any(s < 0):
            raise TrackFileError(f"line {line}: a standard deviation is negative: {s.tolist()}")
        return t, lat, lon, alt, np.diag(s**2), COVARIANCE_TYPE_DIAGONAL_KNOWN
    if lay.cov:
        c = np.array([_csv_number(row, i, lay.header[i], line) for i in lay.cov]).reshape(3, 3)
        ct = COVARIANCE_TYPE_KNOWN
        if lay.cov_type is not None:
            ct = int(_csv_number(row, lay.cov_type, "cov_type", line))
        if ct not in COVARIANCE_TYPES:
            raise TrackFileError(f"line {line}: cov_type {ct} is not one of {list(COVARIANCE_TYPES)}")
        return t, lat, lon, alt, c, ct
    return t, lat, lon, alt, np.zeros((3, 3)), COVARIANCE_TYPE_UNKNOWN


def read_track_csv(path: str | Path) -> RecordedTrack:
    """A recorded track from a CSV file with a header row (``#`` lines are comments).

    Columns: t_s, lat_deg, lon_deg (required), alt_m (empty or nan: a 2D fix; absent: every fix 2D), and
    optionally a covariance, either std_e_m, std_n_m, std_u_m (diagonal, m) or cov_0..cov_8 (NavSatFix
    position_covariance, ENU row-major, m^2) with an optional cov_type (0-3, default 3 = known).  Without
    either the covariance is unknown (the tracker uses its gps_default_sigma_m).  Aliases: t / time_s,
    lat / latitude, lon / longitude, alt / altitude.  Times are seconds; irregular and with gaps is fine,
    decreasing is not.  Errors (TrackFileError) name the line.
    """
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as exc:
        raise TrackFileError(f"cannot read ({exc.strerror})") from None
    lines = [(n, ln) for n, ln in enumerate(text.splitlines(), start=1)
             if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise TrackFileError("is empty (a header row t_s,lat_deg,lon_deg[,alt_m,...] and fixes expected)")
    rows = list(csv.reader([ln for _, ln in lines]))
    lay = _CsvLayout.of([h.strip() for h in rows[0]], lines[0][0])
    fixes = [_csv_fix(lay, row, n) for (n, _), row in zip(lines[1:], rows[1:], strict=True)]
    t, lat, lon, alt, cov, ctype = (list(c) for c in zip(*fixes, strict=True)) if fixes else ([],) * 6
    try:
        return _track_from_rows(str(p), t, lat, lon, alt, cov, ctype)
    except TrackFileError as exc:  # name the CSV line of a fix
        raise TrackFileError(_fix_to_line(str(exc), [n for n, _ in lines[1:]])) from None


def _fix_to_line(msg: str, line_of_fix: list[int]) -> str:
    """'fix K: ...' -> 'line N: ...' (the K-th data row's line)."""
    if msg.startswith("fix "):
        head, _, rest = msg.partition(":")
        k = int(head.split()[1]) - 1
        if 0 <= k < len(line_of_fix):
            return f"line {line_of_fix[k]}:{rest}"
    return msg


def write_track_csv(path: str | Path, track: RecordedTrack) -> Path:
    """Write a track in read_track_csv's format (cov_0..cov_8 and cov_type; full float precision)."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    with p.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["t_s", "lat_deg", "lon_deg", "alt_m", *CSV_COV_COLUMNS, "cov_type"])
        for i in range(len(track)):
            alt = "" if not np.isfinite(track.alt_m[i]) else repr(float(track.alt_m[i]))
            head = (repr(float(v[i])) for v in (track.t_s, track.lat_deg, track.lon_deg))
            cov = (repr(float(v)) for v in track.cov_enu_m2[i].ravel())
            w.writerow([*head, alt, *cov, int(track.covariance_type[i])])
    return p


def track_from_navsatfix(source: str, t_s: list[float], lat: list[float], lon: list[float], alt: list[float],
                         cov9: list[list[float]], ctype: list[int]) -> RecordedTrack:
    """A RecordedTrack from NavSatFix fields (stamp s, latitude, longitude, altitude, position_covariance,
    position_covariance_type) of messages that hold a fix (the caller leaves out STATUS_NO_FIX and NaN
    lat/lon: gaps), sorted by time (stable)."""
    order = np.argsort(np.asarray(t_s, dtype=float), kind="stable")
    return _track_from_rows(source, [t_s[i] for i in order], [lat[i] for i in order], [lon[i] for i in order],
                            [alt[i] for i in order], [np.asarray(cov9[i], dtype=float) for i in order],
                            [int(ctype[i]) if int(ctype[i]) in COVARIANCE_TYPES else COVARIANCE_TYPE_UNKNOWN
                             for i in order])


#: entry point group of the readers of recorded tracks from other containers (ptz_bag registers "bag")
READER_GROUP = "ptz.recorded_gps"


def read_track_bag(path: str | Path, topic: str | None) -> RecordedTrack:
    """A recorded track from a bag's sensor_msgs/NavSatFix topic (None: its only one), read by ptz_bag
    (entry point ``bag`` of READER_GROUP); TrackFileError when none is installed or the bag cannot be read."""
    found = [e for e in entry_points(group=READER_GROUP) if e.name == "bag"]
    if not found:
        raise TrackFileError("reading a bag needs ptz_bag (its 'bag' reader of entry point group "
                             f"{READER_GROUP} is not installed)")
    reader = found[0].load()
    try:
        track: RecordedTrack = reader(Path(path), topic)
    except TrackFileError:
        raise
    except (OSError, ValueError) as exc:  # the reader's own errors are TrackFileErrors
        raise TrackFileError(str(exc)) from None
    return track
