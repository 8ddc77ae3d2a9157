"""A fake ONVIF PTZ camera: a SOAP 1.2 server (aiohttp) answering the device, media and PTZ calls the ONVIF
back-end uses (GetServices, GetCapabilities, GetProfiles, GetConfigurationOptions, AbsoluteMove with
Speed, Stop, GetStatus), with WS-Security UsernameToken digest checking, axes that slew at their speeds
(GetStatus moves over time) and a ``silent`` switch (requests hang unanswered: a device that stopped
answering).  For tests and for trying ``ptz live`` without hardware; ``GET /fake/state`` (JSON) tells
where the head is.

    fake_onvif --port 8080 --user admin   # password from PTZ_FAKE_PASSWORD (never on the command line)
"""

from __future__ import annotations

import argparse
import asyncio
import base64
import contextlib
import hashlib
import json
import os
import sys
import threading
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

from aiohttp import web

from ptz_core.camera import PtzCamera
from ptz_drivers.calibration import PtzCalibration

NS = {"s": "http://www.w3.org/2003/05/soap-envelope", "tt": "http://www.onvif.org/ver10/schema",
      "tds": "http://www.onvif.org/ver10/device/wsdl", "trt": "http://www.onvif.org/ver10/media/wsdl",
      "tptz": "http://www.onvif.org/ver20/ptz/wsdl", "ter": "http://www.onvif.org/ver10/error",
      "wsse": "http://docs.oasis-open.org/wss/2004/01/oasis-200401-wss-wssecurity-secext-1.0.xsd",
      "wsu": "http://docs.oasis-open.org/wss/2004/01/oasis-200401-wss-wssecurity-utility-1.0.xsd"}
PT_SPACE = "http://www.onvif.org/ver10/tptz/PanTiltSpaces/PositionGenericSpace"
Z_SPACE = "http://www.onvif.org/ver10/tptz/ZoomSpaces/PositionGenericSpace"
PT_SPEED = "http://www.onvif.org/ver10/tptz/PanTiltSpaces/GenericSpeedSpace"
Z_SPEED = "http://www.onvif.org/ver10/tptz/ZoomSpaces/ZoomGenericSpeedSpace"
RANGES = ((-1.0, 1.0), (-1.0, 1.0), (0.0, 1.0))


def _local(tag: str) -> str:
    return tag.rsplit("}", 1)[-1]


def _find(el: ET.Element, name: str) -> ET.Element | None:
    for e in el.iter():
        if _local(e.tag) == name:
            return e
    return None


@dataclass
class Axes:
    """Native pan, tilt, zoom moving linearly at their speeds from a start instant (monotonic s)."""

    max_speed: tuple[float, float, float]  # native units / s at speed 1
    start: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    goal: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    speed: list[float] = field(default_factory=lambda: [1.0, 1.0, 1.0])
    t0: float = 0.0

    def at(self, t: float) -> tuple[list[float], bool]:
        out, moving = [], False
        for k in range(3):
            d = self.goal[k] - self.start[k]
            v = max(self.speed[k] * self.max_speed[k], 1e-9)
            dur = abs(d) / v
            if t - self.t0 < dur:
                moving = True
                out.append(self.start[k] + (v if d > 0 else -v) * (t - self.t0))
            else:
                out.append(self.goal[k])
        return out, moving

    def move(self, t: float, goal: list[float], speed: list[float]) -> None:
        here, _ = self.at(t)
        self.start, self.goal, self.t0 = here, goal, t
        self.speed = [s if s > 0 else 1.0 for s in speed]


class FakeOnvifCamera:
    """The server (module doc); ``start()`` runs it in a thread on 127.0.0.1:port (0 = a free port)."""

    def __init__(self, user: str = "", password: str = "", port: int = 0,
                 max_speed: tuple[float, float, float] = (0.5, 0.5, 0.5),
                 initial: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> None:
        self.user, self._password, self.port = user, password, port
        self.axes = Axes(max_speed, list(initial), list(initial))
        self.silent = False
        self.moves: list[tuple[float, list[float], list[float]]] = []  # (monotonic s, goal, speed)
        self.requests: dict[str, int] = {}
        self.auth_failures = 0
        self._lock = threading.Lock()
        self._loop: asyncio.AbstractEventLoop | None = None
        self._runner: web.AppRunner | None = None
        self._ready = threading.Event()
        self._thread: threading.Thread | None = None

    @classmethod
    def like(cls, cam: PtzCamera, user: str = "", password: str = "", port: int = 0) -> FakeOnvifCamera:
        """A fake slewing at ``cam``'s speeds under the linear calibration (the driver's default)."""
        speeds = PtzCalibration.linear(cam).native_speed_per_s()
        return cls(user, password, port, (float(speeds[0]), float(speeds[1]), float(speeds[2])))

    # ------------------------------------------------------------------ state
    def state(self) -> tuple[list[float], bool]:
        with self._lock:
            return self.axes.at(time.monotonic())

    # ------------------------------------------------------------------ SOAP
    def _auth_ok(self, root: ET.Element) -> bool:
        if not self.user:
            return True
        tok = _find(root, "UsernameToken")
        if tok is None:
            return False
        name, pw = _find(tok, "Username"), _find(tok, "Password")
        nonce, created = _find(tok, "Nonce"), _find(tok, "Created")
        if name is None or pw is None or (name.text or "") != self.user:
            return False
        if "PasswordDigest" in (pw.get("Type") or ""):
            if nonce is None or created is None:
                return False
            raw = base64.b64decode(nonce.text or "") + (created.text or "").encode() + self._password.encode()
            return base64.b64encode(hashlib.sha1(raw).digest()).decode() == (pw.text or "")
        return (pw.text or "") == self._password

    def _xaddr(self, request: web.Request, path: str) -> str:
        return f"http://{request.host}/onvif/{path}"

    def _body(self, op: str, req: ET.Element, request: web.Request) -> str:
        if op == "GetServices":
            svc = "".join(
                f"<tds:Service><tds:Namespace>{NS[p]}</tds:Namespace><tds:XAddr>{self._xaddr(request, path)}"
                f"</tds:XAddr><tds:Version><tt:Major>2</tt:Major><tt:Minor>0</tt:Minor></tds:Version></tds:Service>"
                for p, path in (("tds", "device_service"), ("trt", "media_service"), ("tptz", "ptz_service")))
            return f"<tds:GetServicesResponse>{svc}</tds:GetServicesResponse>"
        if op == "GetCapabilities":
            return ("<tds:GetCapabilitiesResponse><tds:Capabilities>"
                    f"<tt:Device><tt:XAddr>{self._xaddr(request, 'device_service')}</tt:XAddr></tt:Device>"
                    f"<tt:Media><tt:XAddr>{self._xaddr(request, 'media_service')}</tt:XAddr></tt:Media>"
                    f"<tt:PTZ><tt:XAddr>{self._xaddr(request, 'ptz_service')}</tt:XAddr></tt:PTZ>"
                    "</tds:Capabilities></tds:GetCapabilitiesResponse>")
        if op == "GetProfiles":
            return ("<trt:GetProfilesResponse><trt:Profiles token=\"main\" fixed=\"true\">"
                    "<tt:Name>main</tt:Name>"
                    "<tt:PTZConfiguration token=\"ptz0\"><tt:Name>ptz</tt:Name><tt:UseCount>1</tt:UseCount>"
                    "<tt:NodeToken>node0</tt:NodeToken></tt:PTZConfiguration>"
                    "</trt:Profiles></trt:GetProfilesResponse>")
        if op == "GetConfigurationOptions":
            (x0, x1), (y0, y1), (z0, z1) = RANGES
            return ("<tptz:GetConfigurationOptionsResponse><tptz:PTZConfigurationOptions><tt:Spaces>"
                    f"<tt:AbsolutePanTiltPositionSpace><tt:URI>{PT_SPACE}</tt:URI>"
                    f"<tt:XRange><tt:Min>{x0}</tt:Min><tt:Max>{x1}</tt:Max></tt:XRange>"
                    f"<tt:YRange><tt:Min>{y0}</tt:Min><tt:Max>{y1}</tt:Max></tt:YRange>"
                    "</tt:AbsolutePanTiltPositionSpace>"
                    f"<tt:AbsoluteZoomPositionSpace><tt:URI>{Z_SPACE}</tt:URI>"
                    f"<tt:XRange><tt:Min>{z0}</tt:Min><tt:Max>{z1}</tt:Max></tt:XRange>"
                    "</tt:AbsoluteZoomPositionSpace>"
                    f"<tt:PanTiltSpeedSpace><tt:URI>{PT_SPEED}</tt:URI>"
                    "<tt:XRange><tt:Min>0</tt:Min><tt:Max>1</tt:Max></tt:XRange></tt:PanTiltSpeedSpace>"
                    f"<tt:ZoomSpeedSpace><tt:URI>{Z_SPEED}</tt:URI>"
                    "<tt:XRange><tt:Min>0</tt:Min><tt:Max>1</tt:Max></tt:XRange></tt:ZoomSpeedSpace>"
                    "</tt:Spaces><tt:PTZTimeout><tt:Min>PT1S</tt:Min><tt:Max>PT60S</tt:Max></tt:PTZTimeout>"
                    "</tptz:PTZConfigurationOptions></tptz:GetConfigurationOptionsResponse>")
        if op == "AbsoluteMove":
            self._absolute_move(req)
            return "<tptz:AbsoluteMoveResponse/>"
        if op == "Stop":
            with self._lock:
                here, _ = self.axes.at(time.monotonic())
                self.axes.move(time.monotonic(), here, [1.0, 1.0, 1.0])
            return "<tptz:StopResponse/>"
        if op == "GetStatus":
            (p, t, z), moving = self.state()
            ms = "MOVING" if moving else "IDLE"
            utc = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
            return ("<tptz:GetStatusResponse><tptz:PTZStatus><tt:Position>"
                    f"<tt:PanTilt x=\"{p:.6f}\" y=\"{t:.6f}\" space=\"{PT_SPACE}\"/>"
                    f"<tt:Zoom x=\"{z:.6f}\" space=\"{Z_SPACE}\"/></tt:Position>"
                    f"<tt:MoveStatus><tt:PanTilt>{ms}</tt:PanTilt><tt:Zoom>{ms}</tt:Zoom></tt:MoveStatus>"
                    f"<tt:UtcTime>{utc}</tt:UtcTime></tptz:PTZStatus></tptz:GetStatusResponse>")
        raise KeyError(op)

    def _absolute_move(self, req: ET.Element) -> None:
        pos, spd = _find(req, "Position"), _find(req, "Speed")
        with self._lock:
            goal = list(self.axes.goal)
            if pos is not None:
                pt, zm = _find(pos, "PanTilt"), _find(pos, "Zoom")
                if pt is not None:
                    goal[0], goal[1] = float(pt.get("x", goal[0])), float(pt.get("y", goal[1]))
                if zm is not None:
                    goal[2] = float(zm.get("x", goal[2]))
            goal = [min(max(g, lo), hi) for g, (lo, hi) in zip(goal, RANGES, strict=True)]
            speed = [1.0, 1.0, 1.0]
            if spd is not None:
                pt, zm = _find(spd, "PanTilt"), _find(spd, "Zoom")
                if pt is not None:
                    speed[0], speed[1] = float(pt.get("x", 1.0)), float(pt.get("y", 1.0))
                if zm is not None:
                    speed[2] = float(zm.get("x", 1.0))
            now = time.monotonic()
            self.axes.move(now, goal, speed)
            self.moves.append((now, goal, speed))

    @staticmethod
    def _envelope(body: str) -> str:
        used = ("s", "tt", "tds", "trt", "tptz", "ter")
        ns = " ".join(f'xmlns:{k}="{v}"' for k, v in NS.items() if k in used)
        return f'<?xml version="1.0" encoding="UTF-8"?><s:Envelope {ns}><s:Body>{body}</s:Body></s:Envelope>'

    @classmethod
    def _fault(cls, code: str, subcode: str, text: str) -> str:
        return cls._envelope(f"<s:Fault><s:Code><s:Value>s:{code}</s:Value><s:Subcode><s:Value>{subcode}"
                             f"</s:Value></s:Subcode></s:Code><s:Reason>"
                             f"<s:Text xml:lang=\"en\">{text}</s:Text>"
                             "</s:Reason></s:Fault>")

    async def _handle(self, request: web.Request) -> web.Response:
        while self.silent:  # a device that stopped answering: the request hangs
            await asyncio.sleep(0.05)
        data = await request.read()
        ctype = "application/soap+xml; charset=utf-8"
        try:
            root = ET.fromstring(data)
            body = _find(root, "Body")
            req = next(iter(body)) if body is not None and len(body) else None
        except ET.ParseError:
            req = None
        if req is None:
            return web.Response(status=400, text=self._fault("Sender", "ter:InvalidArgs", "bad request"),
                                content_type="application/soap+xml")
        op = _local(req.tag)
        self.requests[op] = self.requests.get(op, 0) + 1
        if not self._auth_ok(root):
            self.auth_failures += 1
            return web.Response(status=400, body=self._fault("Sender", "ter:NotAuthorized",
                                                             "Sender not Authorized").encode(),
                                headers={"Content-Type": ctype})
        try:
            text = self._envelope(self._body(op, req, request))
        except KeyError:
            return web.Response(status=400, body=self._fault("Receiver", "ter:ActionNotSupported",
                                                             f"{op} not supported").encode(),
                                headers={"Content-Type": ctype})
        return web.Response(body=text.encode(), headers={"Content-Type": ctype})

    async def _state(self, request: web.Request) -> web.Response:
        native, moving = self.state()
        return web.json_response({"native": native, "moving": moving, "moves": len(self.moves)})

    async def _set_silent(self, request: web.Request) -> web.Response:
        self.silent = request.query.get("on", "1") == "1"
        return web.json_response({"silent": self.silent})

    def app(self) -> web.Application:
        app = web.Application()
        app.router.add_post("/onvif/{service}", self._handle)
        app.router.add_get("/fake/state", self._state)
        app.router.add_post("/fake/silent", self._set_silent)
        return app

    async def serve(self, host: str = "127.0.0.1") -> None:
        self._runner = web.AppRunner(self.app(), access_log=None)
        await self._runner.setup()
        site = web.TCPSite(self._runner, host, self.port)
        await site.start()
        server = getattr(site, "_server", None)
        if self.port == 0 and server is not None and server.sockets:
            self.port = server.sockets[0].getsockname()[1]
        self._ready.set()

    # ------------------------------------------------------------------ in a thread (tests)
    def start(self, timeout_s: float = 10.0) -> FakeOnvifCamera:
        def main() -> None:
            self._loop = loop = asyncio.new_event_loop()
            loop.run_until_complete(self.serve())
            loop.run_forever()
            if self._runner is not None:
                loop.run_until_complete(self._runner.cleanup())
            loop.close()

        self._thread = threading.Thread(target=main, name="fake-onvif", daemon=True)
        self._thread.start()
        if not self._ready.wait(timeout_s):
            raise RuntimeError("fake ONVIF camera did not start")
        return self

    def stop(self) -> None:
        self.silent = False
        if self._loop is not None:
            self._loop.call_soon_threadsafe(self._loop.stop)
        if self._thread is not None:
            self._thread.join(5.0)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--port", type=int, default=8080)
    ap.add_argument("--host", default="127.0.0.1")
    ap.add_argument("--user", default="", help="require this user (password: $PTZ_FAKE_PASSWORD)")
    ap.add_argument("--max-speed", type=float, nargs=3, default=(0.5, 0.5, 0.5),
                    metavar=("PAN", "TILT", "ZOOM"),
                    help="native units per s at speed 1")
    ap.add_argument("--initial", type=float, nargs=3, default=(0.0, 0.0, 0.0))
    args = ap.parse_args(argv)
    cam = FakeOnvifCamera(args.user, os.environ.get("PTZ_FAKE_PASSWORD", ""), args.port,
                          tuple(args.max_speed), tuple(args.initial))

    async def run() -> None:
        await cam.serve(args.host)
        print(json.dumps({"fake_onvif": f"{args.host}:{cam.port}"}), flush=True)
        await asyncio.Event().wait()

    with contextlib.suppress(KeyboardInterrupt):
        asyncio.run(run())
    return 0


if __name__ == "__main__":
    sys.exit(main())
