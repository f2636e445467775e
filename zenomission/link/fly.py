"""``zenomission fly``: the online planner of ``simulate`` driving a MAVLink vehicle.

The autopilot is recognised from its HEARTBEAT (``--autopilot`` overrides it): an
ArduPilot vehicle (ArduSub, ArduRover) is prepared (streams, a usable position, armed)
and flown in AUTO and GUIDED (:mod:`zenomission.link.ardupilot`); anything else is
taken for Zeno's mission manager served over MAVLink (``zenomission sitl``), driven by
pause -> delete -> upload -> start (:class:`~zenomission.planning.sequencer.Sequencer`).

Readings come from NAMED_VALUE_FLOAT "POLLUT", or, with a scenario, from a virtual
sensor sampled at the reported positions. Messages that arrive while a command is in
progress are queued and handled after it, so the planner never re-enters itself.

The run ends when the mission does (exit 0), or: at ``max_time_s`` of mission time
(wall time while the vehicle is silent), after sending the vehicle home; when the
vehicle has followed no command for a while; when a pilot takes over (the mode changed
under fly: it stops commanding at once); on Ctrl-C or SIGTERM (the vehicle is held).
Nothing of the log is lost in any of these (:class:`~zenomission.record.LogWriter`).
"""

from __future__ import annotations

import math
import time
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from zenomission.errors import ZenoError, interruption
from zenomission.link.ardupilot import (
    ArduPilot,
    ArduPilotCommander,
    accuracy_warning,
    flavour_of,
)
from zenomission.link.gcs import GroundLink, LinkError
from zenomission.link.mav import MISSION, STATE_OF_MODE, mavlink, mission_items
from zenomission.link.session import Session
from zenomission.mission import Mission, Waypoint
from zenomission.nav import NavStatus
from zenomission.params import Params
from zenomission.planning.planner import Tracker
from zenomission.planning.sequencer import Sequencer
from zenomission.record import LogWriter, RunResult
from zenomission.sim.scenario import Scenario

#: No message from the vehicle for this long (s of wall time) is a lost link.
LINK_LOSS_S = 3.0
AUTOPILOTS = ("auto", "ardupilot", "zeno")
#: Messages that bring news of where the vehicle is or what it reads.
_NEWS = ("GLOBAL_POSITION_INT", "NAMED_VALUE_FLOAT")


@dataclass(frozen=True)
class FlyOptions:
    """How ``fly`` treats the vehicle: which autopilot (``auto`` detects it), the time
    limit (s of mission time), how long to wait for the first heartbeat and for a usable
    position (s of wall time), whether to disarm at the end, and the uplink budget
    (bytes per second of the vehicle's time; None for none)."""

    autopilot: str = "auto"
    max_time_s: float = 7200.0
    connect_timeout_s: float = 30.0
    ready_timeout_s: float = 300.0
    disarm_at_end: bool = False
    uplink_budget_bps: float | None = 1000.0

    def __post_init__(self) -> None:
        if self.autopilot not in AUTOPILOTS:
            raise ValueError(f"autopilot {self.autopilot!r}: one of {', '.join(AUTOPILOTS)}")


class PlannerLink:
    """Zeno's mission manager over MAVLink (as ``zenomission sitl`` serves it): upload ->
    READY, MISSION_START -> RUNNING, DO_PAUSE_CONTINUE 0/1 -> PAUSED/RUNNING,
    MISSION_CLEAR_ALL -> IDLE. The state is the HEARTBEAT's custom mode, and the state an
    accepted command leads to as soon as it is acknowledged; a refusal is logged, never
    fatal (the sequencer acts on the state that follows)."""

    def __init__(
        self,
        ground: GroundLink,
        home: Callable[[], tuple[float, float]],
        log: Callable[[str], None],
    ) -> None:
        self.ground = ground
        self.home = home
        self.log = log

    @property
    def last_said(self) -> str | None:
        """The vehicle's last STATUSTEXT."""
        return self.ground.last_said

    def state(self) -> str:
        """The mission manager's state as last heard."""
        return self.ground.state_name

    def _do(self, what: str, fn: Callable[[], None], leads_to: str) -> None:
        try:
            fn()
        except LinkError as exc:
            self.log(f"refused: {what}: {exc}")
            return
        self.ground.state_name = leads_to

    def upload(self, waypoints: Sequence[Waypoint], steered: bool = False) -> None:
        """Upload a waypoint list as a MISSION (Zeno flies a steered stretch as any list:
        ``steered`` changes nothing)."""
        mission = Mission("fly", tuple(waypoints), self.home(), waypoints[-1].ll, ())
        self._do("upload", lambda: self.ground.upload_items(mission_items(mission)), "READY")

    def start(self) -> None:
        """MAV_CMD_MISSION_START, or continue from PAUSED."""
        if self.ground.state_name == "PAUSED":
            self._do(
                "start",
                lambda: self.ground.command(mavlink.MAV_CMD_DO_PAUSE_CONTINUE, 1),
                "RUNNING",
            )
        else:
            self._do(
                "start", lambda: self.ground.command(mavlink.MAV_CMD_MISSION_START, 0, 0), "RUNNING"
            )

    def pause(self) -> None:
        """MAV_CMD_DO_PAUSE_CONTINUE 0."""
        self._do(
            "pause", lambda: self.ground.command(mavlink.MAV_CMD_DO_PAUSE_CONTINUE, 0), "PAUSED"
        )

    def delete(self) -> None:
        """MISSION_CLEAR_ALL."""
        self._do("delete", lambda: self.ground.clear(MISSION), "IDLE")


@dataclass
class _Telemetry:
    yaw: float = 0.0
    wp: int = 0
    here: tuple[float, float] | None = None
    #: Zeno's mission-manager state, from the HEARTBEATs as they are handled.
    state: str | None = None
    home: tuple[float, float] | None = None


def fly(
    params: Params,
    url: str,
    tracker: Tracker,
    scenario: Scenario | None = None,
    options: FlyOptions | None = None,
    say: Callable[[str], None] = print,
    stop: Callable[[], bool] = lambda: False,
    writer: LogWriter | None = None,
) -> RunResult:
    """Fly one mission on the vehicle at ``url``; returns the run (records as simulate's).

    Raises :class:`~zenomission.errors.ZenoError` before the mission if the vehicle is
    not heard, never has a usable position, or refuses to arm (quoting it).
    """
    opts = options or FlyOptions()
    queue: deque[Any] = deque()
    ground = GroundLink(url, on_message=queue.append, budget_bps=opts.uplink_budget_bps)
    ground.wait_heartbeat(opts.connect_timeout_s)
    hb = ground.heartbeat
    flavour = None if opts.autopilot == "zeno" else flavour_of(hb)
    if opts.autopilot == "ardupilot" and flavour is None:
        raise ZenoError(
            f"--autopilot ardupilot: the vehicle's HEARTBEAT (autopilot {hb.autopilot}, "
            f"type {hb.type}) is not ArduSub or ArduRover"
        )
    kind = flavour.name if flavour else "Zeno's mission manager"
    say(f"fly: vehicle {ground.target[0]} heard on {url}: {kind}")
    tel = _Telemetry()
    ap: ArduPilot | None = None
    if flavour is not None:
        ap = ArduPilot(ground, flavour, say)

        def preflight(msg: Any) -> None:
            assert ap is not None
            ap.on_message(msg)
            _position(msg, tel)

        ground.on_message = preflight
        ap.request_streams()
        ap.wait_ready(opts.ready_timeout_s, lambda s: _pump(ground, s))
        try:
            ap.arm()
        except LinkError as exc:
            raise ZenoError(f"{flavour.name} refused to arm: {exc}") from None
        say(f"fly: {flavour.name} armed, in {ap.mode_name}")
        claim = accuracy_warning(params, flavour.name, ap.h_acc_m)
        if claim is not None:
            say(f"fly: warning: {claim}")
        ground.on_message = queue.append
    queue.clear()  # what came before the mission is not part of it

    def home() -> tuple[float, float]:
        return tel.home or params.recovery_ll_deg

    def make_commander(log: Callable[[str], None]) -> Any:
        if ap is not None:
            return ArduPilotCommander(ap, session_fast, home, lambda: tel.here, log)
        return Sequencer(
            PlannerLink(ground, home, log),
            log,
            clock=lambda: ground.vehicle_now() - (session.t0_s or 0.0) if session else 0.0,
        )

    from zenomission.geo import FastFrame

    session_fast = FastFrame(params.area.frame)
    session: Session | None = None
    session = Session(params, tracker, make_commander, scenario, name="mavlink", writer=writer)
    planner = session.planner
    planner.set_budget(opts.max_time_s, f"--max-time {opts.max_time_s:g} s")
    commander = session.commander

    def handle(msg: Any) -> None:
        kind = msg.get_type()
        if ap is not None:
            ap.on_message(msg)
        if kind == "HEARTBEAT" and ap is None and msg.get_srcSystem() == ground.target[0]:
            # The state when this heartbeat was sent (records queued during an upload
            # carry the state the vehicle stood in, not the one the upload led to).
            tel.state = STATE_OF_MODE.get(msg.custom_mode, tel.state)
        elif kind == "ATTITUDE":
            tel.yaw = msg.yaw
        elif kind == "MISSION_CURRENT":
            tel.wp = max(0, msg.seq - 2)
        elif kind == "MISSION_ITEM_REACHED":
            session.log(planner.t_s, f"reached waypoint {msg.seq - 2}")
        elif kind == "STATUSTEXT":
            session.log(planner.t_s, f"vehicle says: {str(msg.text).rstrip(chr(0))}")
        elif kind == "SIMSTATE" and msg.get_srcSystem() == ground.target[0]:
            session.on_truth(msg.lat / 1e7, msg.lng / 1e7)
        elif kind == "GLOBAL_POSITION_INT" and msg.get_srcSystem() == ground.target[0]:
            _position(msg, tel)
            speed = math.hypot(msg.vx, msg.vy) / 100.0
            depth = max(0.0, -msg.relative_alt / 1000.0)
            assert tel.here is not None
            yaw = math.radians(msg.hdg / 100.0) if msg.hdg != 65535 else tel.yaw
            session.on_nav(
                NavStatus(
                    msg.time_boot_ms / 1000.0,
                    tel.here[0],
                    tel.here[1],
                    depth,
                    yaw,
                    speed,
                    tel.state or commander.state_name(),
                    tel.wp,
                    course_rad=math.atan2(msg.vy, msg.vx) if speed > 0 else None,
                )
            )
        elif (
            kind == "NAMED_VALUE_FLOAT"
            and session.sensor is None
            and str(msg.name).rstrip("\x00") == "POLLUT"
        ):
            session.on_reading(msg.time_boot_ms / 1000.0, float(msg.value))

    result = session.result
    try:
        _loop(ground, queue, handle, session, opts, stop, say)
        if planner.phase == "done" and isinstance(commander, ArduPilotCommander):
            _end(commander, commander.vehicle, opts, session, say)
    except KeyboardInterrupt as exc:
        # Ctrl-C or SIGTERM: hold the vehicle where it is, keep what was logged.
        result.interrupted = interruption(exc)
        session.log(planner.t_s, f"interrupted ({result.interrupted}): holding the vehicle")
        say("fly: interrupted: holding the vehicle")
        try:
            if isinstance(commander, ArduPilotCommander):
                if not commander.failure:
                    commander.hold()
            else:
                ground.command(mavlink.MAV_CMD_DO_PAUSE_CONTINUE, 0)
        except LinkError as exc:
            say(f"fly: could not hold the vehicle: {exc}")
    return session.finish(opts.max_time_s)


def _position(msg: Any, tel: _Telemetry) -> None:
    if msg.get_type() == "GLOBAL_POSITION_INT":
        tel.here = (msg.lat / 1e7, msg.lon / 1e7)
        if tel.home is None:
            tel.home = tel.here


def _pump(ground: GroundLink, seconds: float) -> None:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        ground.recv(0.05)


def _loop(
    ground: GroundLink,
    queue: deque[Any],
    handle: Callable[[Any], None],
    session: Session,
    opts: FlyOptions,
    stop: Callable[[], bool],
    say: Callable[[str], None],
) -> None:
    planner = session.planner
    commander = session.commander
    result = session.result
    minutes_logged = 0
    while planner.phase != "done" and not stop():
        ground.recv(0.05)
        while queue:
            msg = queue.popleft()
            # Decide on the newest position only: older ones queued meanwhile are recorded.
            planner.deciding = not any(m.get_type() in _NEWS for m in queue)
            handle(msg)
        planner.deciding = True
        quiet_s = time.monotonic() - ground.last_heard
        session.watch_link(quiet_s, LINK_LOSS_S, "message", lambda text: say(f"fly: {text}"))
        session.flush()
        minutes = ground.uplink.minute
        while minutes_logged < len(minutes):
            sent = minutes[minutes_logged]
            minutes_logged += 1
            budget = ground.uplink.budget_bps
            session.log(
                planner.t_s,
                f"uplink: {sent} bytes in minute {minutes_logged} ({sent / 60:.0f} B/s"
                + (f", budget {budget:g} B/s)" if budget else ")"),
            )
        if commander.failure is not None:
            result.stopped = commander.failure
            say(f"fly: {commander.failure}")
            return
        if session.elapsed_s() >= opts.max_time_s:
            silent = " (the vehicle is silent)" if session.link_lost else ""
            session.send_home(
                f"--max-time {opts.max_time_s:g} s reached{silent}", lambda t: say(f"fly: {t}")
            )
            return


def _end(
    commander: ArduPilotCommander,
    ap: ArduPilot,
    opts: FlyOptions,
    session: Session,
    say: Callable[[str], None],
) -> None:
    """The mission is over: hold where the vehicle is (at the recovery point), and disarm
    if asked."""
    try:
        commander.hold()
        say(f"fly: holding in {ap.mode_name}")
        if opts.disarm_at_end:
            ap.disarm()
            session.log(session.planner.t_s, "disarmed")
            say("fly: disarmed")
    except LinkError as exc:
        session.log(session.planner.t_s, f"at the end: {exc}")
        say(f"fly: at the end: {exc}")
