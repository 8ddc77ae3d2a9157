"""`ptz live`'s real cameras: one driver (ptz_drivers device_driver_node) and one detection adapter per
device of the network file's ``devices:`` block (ptz_drivers.network), in the camera's namespace.
Credentials are never parameters: the drivers read them from the environment the orchestrator passes on,
or from the credentials file the network file names."""

from __future__ import annotations

import argparse

from orchestrator.compose import _finish
from orchestrator.supervision import NodeSpec


def device_specs(args: argparse.Namespace, cameras: list[str]) -> list[NodeSpec]:
    """The driver and adapter specs of the network file's devices (none without a devices block)."""
    # the scenario stack and the network file's reader load only for `live`, not for `ptz --help`
    from ptz_core.scenario import ScenarioError
    from ptz_drivers.network import NetworkError, load_devices  # (same: only for `live`)

    try:
        devices = load_devices(args.scenario, cameras)
    except NetworkError as exc:
        raise ScenarioError(str(exc)) from exc
    specs = []
    for d in devices:
        common = {"scenario": args.scenario, "camera_id": d.camera_id}
        driver = NodeSpec("driver", "ptz_drivers", "device_driver_node", namespace=f"/{d.camera_id}", stage=1,
                          params={**common, "protocol": d.protocol, "address": d.address,
                                  "profile_token": d.profile_token, "calibration": d.calibration,
                                  "credentials_file": d.credentials_file})
        adapter = NodeSpec("adapter", "ptz_drivers", "detection_adapter_node", namespace=f"/{d.camera_id}",
                           stage=1, params={**common, "input_topic": d.detector_topic})
        specs += [_finish(driver, "device_driver.yaml"), _finish(adapter, "detection_adapter.yaml")]
    return specs
