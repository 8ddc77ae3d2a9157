"""The ``gps_units`` entries of a scenario file: simulated receivers (rate, white noise, dropouts and the
error processes of ptz_core.gps, completed from ``gps_defaults``) and receivers that replay a recorded
track (``recorded: {csv: FILE}`` or ``recorded: {bag: DIR, topic: NAME}``), bound to a target for ground
truth or standing alone.  Errors name the file, the key and the problem (and the track file's line)."""

from __future__ import annotations

from pathlib import Path

from ptz_core.gps import (
    ERROR_KEYS,
    GpsErrorModel,
    RecordedTrack,
    TrackFileError,
    read_track_bag,
    read_track_csv,
)
from ptz_core.scenario.model import GpsUnitSpec
from ptz_core.scenario.reader import YamlReader

#: a simulated unit's keys (besides id, target_id), also those of gps_defaults
SIM_KEYS = frozenset({"rate_hz", "noise_std_m", "vertical_noise_std_m", "dropout_prob"}) | ERROR_KEYS
RECORDED_KEYS = frozenset({"csv", "bag", "topic", "start_t_s", "time_offset_s"})
#: sigma (m) a recorded unit is assumed to have when its track states no covariance (the planner's guess)
UNSTATED_SIGMA_M = 3.0

# (lo, lo_open, hi) of each error key; the reported sigmas may also be absent (the white noise's)
_ERROR_BOUNDS: dict[str, tuple[float, bool, float | None]] = {
    "bias_sigma_m": (0.0, False, None), "vertical_bias_sigma_m": (0.0, False, None),
    "bias_tau_s": (0.0, True, None), "vertical_bias_tau_s": (0.0, True, None),
    "multipath_rate_hz": (0.0, False, 100.0), "multipath_std_m": (0.0, False, None),
    "multipath_vertical_std_m": (0.0, False, None), "multipath_duration_s": (0.0, True, None),
    "outage_rate_hz": (0.0, False, 100.0), "outage_duration_s": (0.0, True, None),
    "reported_noise_std_m": (0.0, True, None), "reported_vertical_noise_std_m": (0.0, True, None),
    "reported_std_jitter": (0.0, False, 3.0),
}  # fmt: skip


def parse_gps_units(r: YamlReader, d: dict, base_dir: Path, duration_s: float) -> list[GpsUnitSpec]:
    """gps_units; a simulated unit completed from gps_defaults, a recorded one read from its file."""
    gdef = r.mapping(d.get("gps_defaults", {}), "gps_defaults", set(SIM_KEYS))
    units = []
    for i, g in enumerate(r.seq(d.get("gps_units", []), "gps_units")):
        w = f"gps_units[{i}]"
        own = r.mapping(g, w, {"id", "target_id", "recorded"} | SIM_KEYS)
        if "recorded" in own:
            units.append(_recorded_unit(r, own, w, base_dir, duration_s))
        else:
            units.append(_simulated_unit(r, {**gdef, **own}, w))
    return units


def _simulated_unit(r: YamlReader, gd: dict, w: str) -> GpsUnitSpec:
    errors = GpsErrorModel(**{
        k: r.num(gd, k, w, getattr(GpsErrorModel, k), lo=lo, lo_open=lo_open, hi=hi)
        for k, (lo, lo_open, hi) in _ERROR_BOUNDS.items()
    })  # fmt: skip
    return GpsUnitSpec(
        id=r.string(gd, "id", w),
        target_id=r.string(gd, "target_id", w),
        rate_hz=r.num(gd, "rate_hz", w, 1.0, lo=0.0, hi=100.0, lo_open=True),
        noise_std_m=r.num(gd, "noise_std_m", w, 1.5, lo=0.0),
        vertical_noise_std_m=r.num(gd, "vertical_noise_std_m", w, 3.0, lo=0.0),
        dropout_prob=r.num(gd, "dropout_prob", w, 0.0, lo=0.0, hi=1.0),
        errors=errors,
    )


def _recorded_unit(r: YamlReader, own: dict, w: str, base_dir: Path, duration_s: float) -> GpsUnitSpec:
    """A unit replaying recorded fixes: the file's times shifted by time_offset_s (or so that the first
    fix is at start_t_s), those within [0, duration_s] kept."""
    sim = sorted(set(own) & SIM_KEYS)
    if sim:
        raise r.fail(w, f"a recorded unit replays its track: {sim} do not apply (it takes id, target_id, "
                        "recorded)")
    wr = f"{w}.recorded"
    rec = r.mapping(own["recorded"], wr, set(RECORDED_KEYS))
    kinds = [k for k in ("csv", "bag") if k in rec]
    if len(kinds) != 1:
        raise r.fail(wr, "give exactly one of csv: FILE or bag: DIR (with topic: NAME)")
    if "topic" in rec and kinds[0] != "bag":
        raise r.fail(f"{wr}.topic", "only a bag has topics")
    if "start_t_s" in rec and "time_offset_s" in rec:
        raise r.fail(wr, "give start_t_s or time_offset_s, not both")
    path = Path(r.string(rec, kinds[0], wr))
    path = path if path.is_absolute() else base_dir / path
    try:
        if kinds[0] == "csv":
            track = read_track_csv(path)
        else:
            track = read_track_bag(path, r.string(rec, "topic", wr) if "topic" in rec else None)
    except TrackFileError as exc:
        raise r.fail(f"{wr}.{kinds[0]}", f"{path}: {exc}") from None
    if "start_t_s" in rec:
        offset = r.num(rec, "start_t_s", wr, lo=0.0) - float(track.t_s[0])
    else:
        offset = r.num(rec, "time_offset_s", wr, 0.0)
    shifted = track.shifted(offset)
    kept = shifted.window(0.0, duration_s)
    if len(kept) == 0:
        raise r.fail(wr, f"{path}: no fix lies within the scenario's 0..{duration_s:g} s (its fixes span "
                         f"{shifted.t_s[0]:.3f}..{shifted.t_s[-1]:.3f} s); set start_t_s or time_offset_s")
    return _spec_of_track(r.string(own, "id", w), r.string(own, "target_id", w, ""), kept)


def _spec_of_track(uid: str, target_id: str, track: RecordedTrack) -> GpsUnitSpec:
    """The unit's nominal rate and noise are its track's (what the planner's metric expects of it)."""
    sigma_h, sigma_v = track.stated_sigma_m(UNSTATED_SIGMA_M)
    return GpsUnitSpec(uid, target_id, rate_hz=track.mean_rate_hz(), noise_std_m=sigma_h,
                       vertical_noise_std_m=sigma_v, recorded=track)

