"""ONVIF back-end (Profile S/T PTZ service) on onvif-zeep-async: implements ptz_drivers.core.device.PtzDevice.

connect: GetServices (GetCapabilities on older devices) for the service addresses, media GetProfiles
(the profile named by ``profile_token``, else the first with a PTZ configuration), PTZ
GetConfigurationOptions for the absolute pan/tilt and zoom position ranges.  move: AbsoluteMove with
Speed (generic speed spaces: a fraction of the axis's max).  status: GetStatus (position and
MoveStatus).  stop: Stop of both.  Every failure becomes a DeviceError whose text names no credential.
"""

from __future__ import annotations

import contextlib
from typing import Any

import aiohttp
from onvif import ONVIFCamera
from onvif.exceptions import ONVIFError
from zeep.exceptions import Error as ZeepError
from zeep.exceptions import Fault

from ptz_core.camera import FloatArray
from ptz_drivers.core.device import DeviceError, DeviceInfo, DeviceStatus


def _range(space: Any, axis: str, default: tuple[float, float]) -> tuple[float, float]:
    try:
        r = getattr(space, axis)
        return float(r.Min), float(r.Max)
    except (AttributeError, TypeError, ValueError):
        return default


def _first(spaces: Any, name: str) -> Any:
    try:
        seq = getattr(spaces, name)
        return seq[0] if seq else None
    except (AttributeError, TypeError, IndexError):
        return None


def device_error(exc: BaseException) -> DeviceError:
    """An exception of the client -> DeviceError of a kind the diagnostics count."""
    if isinstance(exc, DeviceError):
        return exc
    if isinstance(exc, Fault):
        msg = str(exc.message or "")
        code = str(getattr(exc, "subcodes", "") or exc.code or "")
        if "NotAuthorized" in msg + code or "authoriz" in msg.lower() or "password" in msg.lower():
            return DeviceError("auth", "the device refused the credentials (NotAuthorized)")
        return DeviceError("protocol", f"SOAP fault: {msg[:200]}")
    if isinstance(exc, aiohttp.ClientConnectorError | ConnectionError):
        return DeviceError("unreachable", f"cannot connect ({type(exc).__name__})")
    if isinstance(exc, TimeoutError):
        return DeviceError("timeout", "no answer")
    if isinstance(exc, aiohttp.ClientError | OSError):
        return DeviceError("unreachable", f"{type(exc).__name__}")
    if isinstance(exc, ONVIFError | ZeepError):
        return DeviceError("protocol", f"{type(exc).__name__}: {str(exc)[:200]}")
    return DeviceError("protocol", f"{type(exc).__name__}: {str(exc)[:200]}")


class OnvifDevice:
    """One ONVIF PTZ camera (module doc); credentials are held, never shown (``repr`` omits them)."""

    def __init__(self, host: str, port: int, user: str | None, password: str | None,
                 profile_token: str = "") -> None:
        self.host, self.port, self.profile_token = host, int(port), profile_token
        self._user, self._password = user, password
        self._cam: ONVIFCamera | None = None
        self._ptz: Any = None
        self._profile = ""

    def __repr__(self) -> str:
        return f"OnvifDevice({self.host}:{self.port})"

    async def connect(self) -> DeviceInfo:
        try:
            return await self._connect()
        except Exception as exc:  # noqa: BLE001  (any client failure is the device's; it is counted)
            await self.close()
            raise device_error(exc) from None

    async def _connect(self) -> DeviceInfo:
        self._cam = cam = ONVIFCamera(self.host, self.port, self._user, self._password, no_cache=True)
        await cam.update_xaddrs()
        media = await cam.create_media_service()
        profiles = await media.GetProfiles()
        chosen = None
        for prof in profiles or []:
            if getattr(prof, "PTZConfiguration", None) is None:
                continue
            if not self.profile_token or prof.token == self.profile_token:
                chosen = prof
                break
        if chosen is None:
            want = f" '{self.profile_token}'" if self.profile_token else ""
            raise DeviceError("protocol", f"no media profile{want} with a PTZ configuration")
        self._profile = str(chosen.token)
        self._ptz = await cam.create_ptz_service()
        opts = await self._ptz.GetConfigurationOptions({"ConfigurationToken": chosen.PTZConfiguration.token})
        spaces = getattr(opts, "Spaces", None)
        pt = _first(spaces, "AbsolutePanTiltPositionSpace")
        zs = _first(spaces, "AbsoluteZoomPositionSpace")
        if pt is None:
            raise DeviceError("protocol", "the PTZ node has no absolute pan/tilt position space")
        ranges = (_range(pt, "XRange", (-1.0, 1.0)), _range(pt, "YRange", (-1.0, 1.0)),
                  _range(zs, "XRange", (0.0, 1.0)))
        return DeviceInfo(self._profile, ranges, f"({self.host}:{self.port})")

    async def move(self, native_goal: FloatArray, native_speeds: FloatArray) -> None:
        g, v = [float(x) for x in native_goal], [float(x) for x in native_speeds]
        req = {"ProfileToken": self._profile,
               "Position": {"PanTilt": {"x": g[0], "y": g[1]}, "Zoom": {"x": g[2]}},
               "Speed": {"PanTilt": {"x": v[0], "y": v[1]}, "Zoom": {"x": v[2]}}}
        await self._request("AbsoluteMove", req)

    async def stop(self) -> None:
        await self._request("Stop", {"ProfileToken": self._profile, "PanTilt": True, "Zoom": True})

    async def status(self) -> DeviceStatus:
        st = await self._request("GetStatus", {"ProfileToken": self._profile})
        try:
            pos = st.Position
            native = (float(pos.PanTilt.x), float(pos.PanTilt.y), float(pos.Zoom.x))
        except (AttributeError, TypeError, ValueError) as exc:
            raise DeviceError("protocol", "GetStatus without a position") from exc
        moving: bool | None = None
        ms = getattr(st, "MoveStatus", None)
        if ms is not None:
            flags = [str(getattr(ms, a, "") or "").upper() for a in ("PanTilt", "Zoom")]
            if any(flags):
                moving = "MOVING" in flags
        return DeviceStatus(native, moving)

    async def _request(self, op: str, params: dict[str, Any]) -> Any:
        if self._ptz is None:
            raise DeviceError("protocol", "not connected")
        try:
            return await getattr(self._ptz, op)(params)
        except Exception as exc:  # noqa: BLE001
            raise device_error(exc) from None

    async def close(self) -> None:
        cam, self._cam, self._ptz = self._cam, None, None
        if cam is not None:
            with contextlib.suppress(Exception):  # closing a dead connection may fail any way
                await cam.close()
