"""Scenario GPS units that replay a bag's sensor_msgs/NavSatFix topic (ptz_bag.navsat, through the one
bag reader), with irregular stamps, gaps (messages without a fix) and the stated covariance; loader
errors name the file, the key and the problem."""

import math

import numpy as np
import pytest
import yaml

from ptz_bag import SplitBagWriter, TypeCatalog, ptz_typestore
from ptz_bag.navsat import NAVSATFIX, read_navsatfix_track
from ptz_core.gps import (
    COVARIANCE_TYPE_DIAGONAL_KNOWN,
    COVARIANCE_TYPE_KNOWN,
    read_track_csv,
    write_track_csv,
)
from ptz_core.scenario import ScenarioError, load_scenario

STORE = ptz_typestore()
T = STORE.types
SCENARIO = {
    "name": "bagged",
    "duration_s": 60.0,
    "extent_m": [0, 50, 0, 50],
    "datum": [47.0, 8.0, 400.0],
    "cameras": [{"id": "c1", "position_m": [0, 0, 5], "mount_yaw_toward_m": [10, 5]}],
    "targets": [{"id": "a", "height_m": 1.8, "waypoints": [[0, 0, 0], [60, 40, 20]]}],
}
# stamp (s), lat, lon, alt, status: a receiver with irregular fixes, a fix-less message and a NaN one
ROWS = [
    (1000.25, 47.0001, 8.0001, 402.0, 0),
    (1001.3, 47.0002, 8.0001, 395.5, 0),
    (1002.0, 0.0, 0.0, 0.0, -1),
    (1003.9, math.nan, math.nan, math.nan, 0),
    (1008.7, 47.0003, 8.0002, 377.0, 2),
    (1009.7, 47.0003, 8.0002, math.nan, 0),
]


def navsatfix(t_s, lat, lon, alt, status, cov_type=COVARIANCE_TYPE_KNOWN):
    sec = int(t_s)
    header = T["std_msgs/msg/Header"](
        stamp=T["builtin_interfaces/msg/Time"](sec=sec, nanosec=round((t_s - sec) * 1e9)), frame_id="rx"
    )
    cov = np.array([1.0, 0.1, 0.0, 0.1, 1.2, 0.0, 0.0, 0.0, 9.0])
    msg = T[NAVSATFIX](
        header=header,
        status=T["sensor_msgs/msg/NavSatStatus"](status=status, service=1),
        latitude=lat,
        longitude=lon,
        altitude=alt,
        position_covariance=cov,
        position_covariance_type=cov_type,
    )
    return STORE.serialize_cdr(msg, NAVSATFIX)


def write_bag(path, topics=("/gps/rx/fix",), extra_string_topic=True):
    w = SplitBagWriter(path)
    catalog = TypeCatalog()
    for topic in topics:
        w.add_topic(topic, NAVSATFIX, *catalog.definition(NAVSATFIX), [])
    if extra_string_topic:
        w.add_topic("/chatter", "std_msgs/msg/String", *catalog.definition("std_msgs/msg/String"), [])
        w.write(
            "/chatter", 5, STORE.serialize_cdr(T["std_msgs/msg/String"](data="hi"), "std_msgs/msg/String")
        )
    for k, row in enumerate(ROWS):
        for topic in topics:
            w.write(topic, 10 + k, navsatfix(*row))  # log times in order; the stamps are the fixes' times
    w.close()
    return path


def scenario_with(tmp_path, recorded):
    doc = {**SCENARIO, "gps_units": [{"id": "rx", "target_id": "a", "recorded": recorded}]}
    p = tmp_path / "s.yaml"
    p.write_text(yaml.safe_dump(doc))
    return p


def test_a_bag_topic_drives_a_gps_unit(tmp_path):
    write_bag(tmp_path / "walk")
    sc = load_scenario(scenario_with(tmp_path, {"bag": "walk", "topic": "/gps/rx/fix", "start_t_s": 2.0}))
    tr = sc.gps_units[0].recorded
    # the fix-less message and the NaN one are gaps; stamps shifted so the first fix is at 2 s
    assert tr.t_s == pytest.approx([2.0, 3.05, 10.45, 11.45])
    assert tr.lat_deg.tolist() == [47.0001, 47.0002, 47.0003, 47.0003] and math.isnan(tr.alt_m[3])
    assert tr.cov_enu_m2[0] == pytest.approx(np.array([[1.0, 0.1, 0], [0.1, 1.2, 0], [0, 0, 9.0]]))
    assert (tr.covariance_type == COVARIANCE_TYPE_KNOWN).all()
    assert sc.gps_units[0].noise_std_m == pytest.approx(math.sqrt(1.1))
    # the only NavSatFix topic needs no name; the same track as its CSV copy
    alone = read_navsatfix_track(tmp_path / "walk")
    csv = read_track_csv(write_track_csv(tmp_path / "walk.csv", alone))
    for f in ("t_s", "lat_deg", "lon_deg", "alt_m", "cov_enu_m2", "covariance_type"):
        assert np.array_equal(getattr(csv, f), getattr(alone, f), equal_nan=True), f


def test_bag_unit_errors_name_the_file_the_key_and_the_problem(tmp_path):
    write_bag(tmp_path / "walk")
    write_bag(tmp_path / "two", topics=("/gps/a/fix", "/gps/b/fix"))
    w = SplitBagWriter(tmp_path / "nofix")
    w.add_topic("/gps/rx/fix", NAVSATFIX, *TypeCatalog().definition(NAVSATFIX), [])
    w.write("/gps/rx/fix", 1, navsatfix(5.0, 0.0, 0.0, 0.0, -1))
    w.close()
    cases = [
        (
            {"bag": "walk", "topic": "/gps/other/fix"},
            r"has no topic /gps/other/fix \(\S+ topics: \['/gps/rx/fix'\]\)",
        ),
        (
            {"bag": "walk", "topic": "chatter"},
            r"topic /chatter holds std_msgs/msg/String, not sensor_msgs/msg/NavSatFix",
        ),
        ({"bag": "two"}, r"has 2 sensor_msgs/msg/NavSatFix topics \['/gps/a/fix', '/gps/b/fix'\]: name one"),
        ({"bag": "nofix"}, r"topic /gps/rx/fix holds no message with a fix"),
        ({"bag": "nothere"}, r"bag \S+nothere does not exist"),
        ({"bag": "walk"}, r"no fix lies within the scenario's 0..60 s"),  # stamps at 1000 s
    ]
    for recorded, problem in cases:
        key = r"gps_units\[0\]\.recorded" + (r"\.bag: \S+: " if "within" not in problem else r": \S+: ")
        with pytest.raises(ScenarioError, match=r"s\.yaml: " + key + problem):
            load_scenario(scenario_with(tmp_path, recorded))


def test_bag_covariance_types_pass_through(tmp_path):
    w = SplitBagWriter(tmp_path / "diag")
    w.add_topic("/fix", NAVSATFIX, *TypeCatalog().definition(NAVSATFIX), [])
    w.write("/fix", 1, navsatfix(3.0, 47.0, 8.0, 400.0, 0, cov_type=COVARIANCE_TYPE_DIAGONAL_KNOWN))
    w.write("/fix", 2, navsatfix(4.0, 47.0, 8.0, 400.0, 0, cov_type=7))  # not a NavSatFix type: unknown
    w.close()
    tr = read_navsatfix_track(tmp_path / "diag", "/fix")
    assert tr.covariance_type.tolist() == [COVARIANCE_TYPE_DIAGONAL_KNOWN, 0]
