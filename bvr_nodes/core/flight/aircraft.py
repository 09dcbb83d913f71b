"""One JSBSim aircraft: initial conditions, commands in, a state snapshot out.

The wrapper keeps per-frame Python work at zero: :meth:`Aircraft.advance` only calls
``FGFDMExec.run``; the state is read once per agent step through cached property nodes.

Command convention (the paper's, section 3.3.2) — converted to JSBSim's once, here:

| axis | range | +1 means | JSBSim property |
| --- | --- | --- | --- |
| aileron | [-1, 1] | roll right | ``fcs/aileron-cmd-norm`` |
| elevator | [-1, 1] | nose up (stick back) | ``fcs/elevator-cmd-norm`` (sign flipped: JSBSim +1 is nose down) |
| rudder | [-1, 1] | yaw right | ``fcs/rudder-cmd-norm`` (sign flipped: JSBSim +1 is yaw left) |
| throttle | [0, 1] | full power (F-16: afterburner above 0.5) | ``fcs/throttle-cmd-norm`` |

Fuel: JSBSim's F-16 loads 3,000 lb (1,361 kg) of its 6,972 lb internal capacity. That is 320 s
of a sustained afterburner turn, so the paper's 600 s Experiment 1 flamed out at step ~1,600
and every long engagement ran dry. :class:`InitialConditions` ``fuel_fraction`` (default 1:
full internal tanks; ``None``: the model's own load) sets it; the "internal" tanks are those the model loads with any
fuel (its drop tanks load empty and stay so). The fuel burns as JSBSim models it.
"""

from __future__ import annotations

import math
import operator
import os
import struct
from dataclasses import dataclass, fields

import jsbsim

from bvr_nodes.core.common import frames
from bvr_nodes.core.common.frames import FT_TO_M, M_TO_FT

#: JSBSim integration rate; one agent step is :data:`FRAMES_PER_STEP` frames.
SIM_RATE_HZ = 60.0
FRAMES_PER_STEP = 12
AGENT_DT_S = FRAMES_PER_STEP / SIM_RATE_HZ
LB_TO_KG = 0.45359237
#: ``reset_to_initial_conditions`` mode bit: re-initialise the models but leave ``run_ic`` to us.
_DONT_RUN_IC = 2
#: The IC state every reset starts from (the file says why).
_CANONICAL_IC = os.path.join(os.path.dirname(os.path.abspath(__file__)), "canonical_ic.xml")
#: JSBSim's ground reactions are a fifth of a frame's cost and, in the air, add exactly zero:
#: they run only when a contact point (within a few metres of the CG) could reach the ground
#: before the next check, descending at most 20 m per frame (Mach 3.5). The trajectories are
#: the same bit for bit (``test/test_aircraft_reset.py``).
_CONTACT_REACH_M = 50.0
_MAX_DESCENT_PER_FRAME_M = 20.0


@dataclass(frozen=True, slots=True)
class Command:
    """Normalised stick and throttle command in the paper's convention (see module table)."""

    aileron: float = 0.0
    elevator: float = 0.0
    rudder: float = 0.0
    throttle: float = 0.5

    LOW = (-1.0, -1.0, -1.0, 0.0)
    HIGH = (1.0, 1.0, 1.0, 1.0)

    def as_tuple(self) -> tuple[float, float, float, float]:
        return (self.aileron, self.elevator, self.rudder, self.throttle)

    @classmethod
    def from_axes(cls, axes) -> tuple[Command, bool]:
        """Validate raw axes ``[aileron, elevator, rudder, throttle]``.

        Returns the command and whether any axis was clamped into range. Raises ``ValueError``
        naming the problem for a wrong length or a non-finite value, so a caller can hold the
        previous command instead.
        """
        values = [float(a) for a in axes]
        if len(values) != 4:
            raise ValueError(f"expected 4 axes [aileron, elevator, rudder, throttle], got {len(values)}")
        names = ("aileron", "elevator", "rudder", "throttle")
        for name, v in zip(names, values):
            if not math.isfinite(v):
                raise ValueError(f"axis {name} is not finite ({v})")
        clamped = [min(max(v, lo), hi) for v, lo, hi in zip(values, cls.LOW, cls.HIGH)]
        return cls(*clamped), clamped != values

    def as_sent(self) -> Command:
        """This command as the simulator node flies it after ``<ac>/control``: every axis
        rounded to float32 (``sensor_msgs/Joy`` axes are float32), then clamped as
        :meth:`from_axes` does (non-finite axes raise ``ValueError``).

        The in-process runner flies this, not the controller's float64 command: the last bits of
        a throttle of ``(a + 1) / 2`` would otherwise make its engagement drift away from the
        graph's within a minute (``test/test_parity.py``).
        """
        return Command.from_axes(struct.unpack("<4f", struct.pack("<4f", *self.as_tuple())))[0]


@dataclass(frozen=True, slots=True)
class InitialConditions:
    """Where and how an aircraft starts.

    | field | unit | meaning |
    | --- | --- | --- |
    | lat_deg, lon_deg | deg | geodetic position |
    | altitude_m | m | height above mean sea level |
    | heading_rad | rad | compass bearing of the nose (0 = north, clockwise) |
    | speed_mps | m/s | true airspeed |
    | fuel_fraction | - | fuel as a fraction of the internal tanks' capacity; ``None``: the model's load (module docstring) |
    """

    lat_deg: float
    lon_deg: float
    altitude_m: float
    heading_rad: float
    speed_mps: float
    fuel_fraction: float | None = 1.0


@dataclass(frozen=True, slots=True)
class AircraftState:
    """Snapshot of one aircraft after a step, SI units.

    | field | unit | frame / meaning |
    | --- | --- | --- |
    | time_s | s | simulation time |
    | lat_rad, lon_rad | rad | geodetic position |
    | east_m, north_m, up_m | m | ENU ``map`` position relative to the scenario origin |
    | altitude_m | m | height above mean sea level |
    | roll_rad, pitch_rad | rad | aerospace Euler angles (right wing down, nose up positive) |
    | heading_rad | rad | compass bearing of the nose, [0, 2 pi) |
    | u_mps, v_mps, w_mps | m/s | body FRD velocity |
    | v_east_mps, v_north_mps, v_up_mps | m/s | ENU velocity over ground |
    | p_radps, q_radps, r_radps | rad/s | body FRD angular rates |
    | airspeed_mps | m/s | true airspeed |
    | mach | - | Mach number |
    | load_factor_g | g | normal load factor (1 in level flight) |
    | alpha_rad | rad | angle of attack |
    | fuel_kg | kg | fuel on board (0 once the tanks run dry: no thrust) |
    """

    time_s: float
    lat_rad: float
    lon_rad: float
    east_m: float
    north_m: float
    up_m: float
    altitude_m: float
    roll_rad: float
    pitch_rad: float
    heading_rad: float
    u_mps: float
    v_mps: float
    w_mps: float
    v_east_mps: float
    v_north_mps: float
    v_up_mps: float
    p_radps: float
    q_radps: float
    r_radps: float
    airspeed_mps: float
    mach: float
    load_factor_g: float
    alpha_rad: float
    fuel_kg: float = 0.0

    def is_finite(self) -> bool:
        return all(map(math.isfinite, _state_values(self)))


#: Every AircraftState field value, in declaration order (one C call, no ``fields()`` walk).
_state_values = operator.attrgetter(*(f.name for f in fields(AircraftState)))

# (property, scale to SI) in the order the state needs them.
_READ = (
    ("simulation/sim-time-sec", 1.0),
    ("position/lat-geod-rad", 1.0),
    ("position/long-gc-rad", 1.0),
    ("position/h-sl-meters", 1.0),
    ("attitude/phi-rad", 1.0),
    ("attitude/theta-rad", 1.0),
    ("attitude/psi-rad", 1.0),
    ("velocities/u-fps", FT_TO_M),
    ("velocities/v-fps", FT_TO_M),
    ("velocities/w-fps", FT_TO_M),
    ("velocities/v-north-fps", FT_TO_M),
    ("velocities/v-east-fps", FT_TO_M),
    ("velocities/v-down-fps", FT_TO_M),
    ("velocities/p-rad_sec", 1.0),
    ("velocities/q-rad_sec", 1.0),
    ("velocities/r-rad_sec", 1.0),
    ("velocities/vt-fps", FT_TO_M),
    ("velocities/mach", 1.0),
    ("accelerations/Nz", 1.0),
    ("aero/alpha-rad", 1.0),
    ("propulsion/total-fuel-lbs", LB_TO_KG),
)


def available_models(root_dir: str | None = None) -> list[str]:
    """Aircraft models JSBSim can load from ``root_dir`` (default: the installed package data)."""
    root = root_dir or jsbsim.get_default_root_dir()
    folder = os.path.join(root, "aircraft")
    return sorted(
        d for d in os.listdir(folder) if os.path.isfile(os.path.join(folder, d, f"{d}.xml"))
    )


class Aircraft:
    """A JSBSim ``FGFDMExec`` flown by normalised commands.

    The FDM is built once; :meth:`reset` re-initialises it in place, bit for bit as a new one
    would start (rebuilding costs 4 ms per episode).
    """

    def __init__(self, model: str = "f16", plane: frames.LocalTangentPlane | None = None,
                 root_dir: str | None = None) -> None:
        if model not in available_models(root_dir):
            raise ValueError(f"unknown JSBSim aircraft model {model!r}; available: "
                             f"{', '.join(available_models(root_dir))}")
        self.model = model
        self.plane = plane
        self.root_dir = root_dir
        self._build()
        self.command = Command()
        self.state: AircraftState | None = None

    def _build(self) -> None:
        self.fdm = jsbsim.FGFDMExec(self.root_dir)
        self.fdm.set_debug_level(0)
        if not self.fdm.load_model(self.model):
            raise ValueError(f"JSBSim failed to load aircraft model {self.model!r}")
        self.fdm.set_dt(1.0 / SIM_RATE_HZ)
        pm = self.fdm.get_property_manager()
        self._ground_node = pm.get_node("simulation/models/FGGroundReactions/enabled", True)
        self._ground_on = True
        self._frames_unread = 0  # frames advanced since self.state was read
        self._getters = [pm.get_node(name, True).get_double_value for name, _ in _READ]
        self._scales = [scale for _, scale in _READ]
        self._cmd_nodes = [pm.get_node(name, True) for name in (
            "fcs/aileron-cmd-norm", "fcs/elevator-cmd-norm", "fcs/rudder-cmd-norm",
            "fcs/throttle-cmd-norm")]
        # (contents node, capacity lb) of every tank the model loads with fuel: JSBSim exposes
        # no capacity property, but the load and its percentage give it.
        self._tanks = []
        i = 0
        while pm.hasNode(name := f"propulsion/tank[{i}]/contents-lbs"):
            i += 1
            lbs, pct = self.fdm[name], self.fdm[f"propulsion/tank[{i - 1}]/pct-full"]
            if lbs > 0.0 and pct > 0.0:
                self._tanks.append((pm.get_node(name, True), lbs * 100.0 / pct))

    def reset(self, ic: InitialConditions, trim: bool = True) -> AircraftState:
        """Put the aircraft at ``ic``, engines running, gear up, trimmed for level flight.

        The same ``ic`` gives the same trajectory bit for bit, whatever flew before
        (``test/test_aircraft_reset.py``). JSBSim's ``reset_to_initial_conditions`` re-initialises
        the models (FCS filters, engine, tanks) but not the IC object, whose setters start from
        its previous values: a reset with them alone drifted 358 m from a new FDM's within 60 s.
        Loading :data:`_CANONICAL_IC` first gives every reset a new FDM's IC state.
        """
        if self.plane is None:
            self.plane = frames.LocalTangentPlane(math.radians(ic.lat_deg), math.radians(ic.lon_deg))
        if ic.fuel_fraction is not None and not 0.0 <= ic.fuel_fraction <= 1.0:  # and NaN
            raise ValueError(f"fuel_fraction must be in [0, 1], got {ic.fuel_fraction}")
        f = self.fdm
        self._ground_reactions(True)  # run_ic as a new FDM's
        f.reset_to_initial_conditions(_DONT_RUN_IC)  # also refills the tanks to the model's load
        if not f.load_ic(_CANONICAL_IC, False):
            raise RuntimeError(f"JSBSim failed to load {_CANONICAL_IC}")
        if ic.fuel_fraction is not None:
            for node, capacity_lbs in self._tanks:
                node.set_double_value(ic.fuel_fraction * capacity_lbs)
        f["ic/lat-geod-deg"] = ic.lat_deg
        f["ic/long-gc-deg"] = ic.lon_deg
        f["ic/h-sl-ft"] = ic.altitude_m * M_TO_FT
        f["ic/psi-true-deg"] = math.degrees(ic.heading_rad)
        f["ic/vt-fps"] = ic.speed_mps * M_TO_FT
        f["ic/phi-deg"] = 0.0
        f["ic/gamma-deg"] = 0.0
        f["ic/alpha-deg"] = 3.0
        f["ic/beta-deg"] = 0.0
        f["ic/p-rad_sec"] = f["ic/q-rad_sec"] = f["ic/r-rad_sec"] = 0.0
        f.run_ic()
        f["propulsion/set-running"] = -1
        f["gear/gear-cmd-norm"] = 0.0
        f["gear/gear-pos-norm"] = 0.0
        self.apply(Command())
        if trim:
            self._ground_reactions(ic.altitude_m < _CONTACT_REACH_M)  # the trim does not move
            try:
                f["simulation/do_simple_trim"] = 1
            except RuntimeError:
                pass  # No trim at this condition: start untrimmed with the IC alpha.
            self._ground_reactions(True)
        self.command = Command(throttle=float(f["fcs/throttle-cmd-norm"]))
        self.apply(self.command)
        return self.read_state()

    @property
    def fuel_capacity_kg(self) -> float:
        """Internal tanks' capacity (what ``fuel_fraction`` = 1 loads)."""
        return sum(c for _, c in self._tanks) * LB_TO_KG

    def apply(self, command: Command) -> None:
        """Write a command to the FCS. The caller validates (see :meth:`Command.from_axes`)."""
        self.command = command
        a, e, r, t = self._cmd_nodes
        a.set_double_value(command.aileron)
        e.set_double_value(-command.elevator)
        r.set_double_value(-command.rudder)
        t.set_double_value(command.throttle)

    def _ground_reactions(self, on: bool) -> None:
        if on != self._ground_on:
            self._ground_node.set_double_value(float(on))
            self._ground_on = on

    def advance(self, frames_: int = FRAMES_PER_STEP) -> None:
        """Integrate ``frames_`` JSBSim frames with the current command (the ground reactions
        only near the ground: :data:`_CONTACT_REACH_M`)."""
        s = self.state
        self._frames_unread += frames_
        self._ground_reactions(s is None or s.altitude_m - self._frames_unread
                               * _MAX_DESCENT_PER_FRAME_M < _CONTACT_REACH_M)
        run = self.fdm.run
        for _ in range(frames_):
            run()

    def read_state(self) -> AircraftState:
        """Read the state once through cached property nodes, convert to SI/ENU."""
        self._frames_unread = 0
        v = [get() * s for get, s in zip(self._getters, self._scales)]
        (t, lat, lon, h, phi, theta, psi, u, vv, w, vn, ve, vd, p, q, r, vt, mach, nz, alpha,
         fuel) = v
        east, north, up = self.plane.geodetic_to_enu(lat, lon, h)
        # Positional, in field order: keywords cost 1.5 us of a ~200 us env step.
        self.state = AircraftState(
            t, lat, lon, east, north, up, h, phi, theta, frames.wrap_2pi(psi),
            u, vv, w, ve, vn, -vd, p, q, r, vt, mach, nz, alpha, fuel)
        return self.state

    def step(self, command: Command, frames_: int = FRAMES_PER_STEP) -> AircraftState:
        """Apply ``command``, integrate one agent step and return the new state."""
        self.apply(command)
        self.advance(frames_)
        return self.read_state()
