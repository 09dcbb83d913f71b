"""Keyboard stick (pure) and teleop_node over real DDS fed keys through a pipe."""

from __future__ import annotations

import math
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import allocate_domain

from bvr_nodes.core.flight.aircraft import AircraftState, Command
from bvr_nodes.core.flight.teleop import (
    InstrumentPanel,
    KeyboardStick,
    KeyDecoder,
    TeleopConfig,
)
from bvr_nodes.core.sensing.sensors import SensorReport

pytestmark = pytest.mark.graph

DOMAIN_ID = str(allocate_domain())


# --- pure key mapping ------------------------------------------------------------------------

def test_defaults_are_centred_with_initial_throttle() -> None:
    command, fire = KeyboardStick().sample(0.0)
    assert command.as_tuple() == (0.0, 0.0, 0.0, 0.6) and not fire


@pytest.mark.parametrize(("key", "axis", "sign"), [
    ("w", "elevator", -1), ("up", "elevator", -1), ("s", "elevator", +1), ("down", "elevator", +1),
    ("a", "aileron", -1), ("left", "aileron", -1), ("d", "aileron", +1), ("right", "aileron", +1),
    ("q", "rudder", -1), ("e", "rudder", +1), ("S", "elevator", +1),
])
def test_stick_keys_follow_paper_signs(key: str, axis: str, sign: int) -> None:
    stick = KeyboardStick()
    assert stick.press(key, 0.0)
    command, _ = stick.sample(0.0)
    assert getattr(command, axis) == pytest.approx(0.1 * sign)
    others = {"aileron", "elevator", "rudder"} - {axis}
    assert all(getattr(command, o) == 0.0 for o in others)


def test_invert_pitch_swaps_w_and_s() -> None:
    stick = KeyboardStick(TeleopConfig(invert_pitch=True))
    stick.press("w", 0.0)
    assert stick.sample(0.0)[0].elevator == pytest.approx(0.1)


def test_key_repeat_saturates_and_release_centres() -> None:
    cfg = TeleopConfig(stick_step=0.1, hold_s=0.5, center_rate_per_s=2.0)
    stick = KeyboardStick(cfg)
    for i in range(15):  # held key: repeats every 1/30 s
        stick.press("d", i / 30)
    last = 14 / 30
    assert stick.sample(last)[0].aileron == 1.0  # clamped
    assert stick.sample(last + 0.5)[0].aileron == 1.0  # still held within hold_s
    assert stick.sample(last + 0.75)[0].aileron == pytest.approx(0.5)
    assert stick.sample(last + 1.0)[0].aileron == 0.0
    assert stick.sample(last + 5.0)[0].aileron == 0.0  # never overshoots


def test_centring_is_independent_of_the_sample_rate() -> None:
    a, b = KeyboardStick(), KeyboardStick()
    for s in (a, b):
        s.press("a", 0.0)
        s.press("a", 0.01)
        s.press("a", 0.02)
    for k in range(1, 60):
        a.sample(k * 0.01)
    # Centring starts hold_s = 0.5 s after the last press (0.52) at 2 per second.
    assert a.sample(0.6)[0].aileron == pytest.approx(-0.3 + 2.0 * 0.08)
    assert b.sample(0.6)[0].aileron == pytest.approx(-0.3 + 2.0 * 0.08)


def test_each_axis_centres_on_its_own() -> None:
    stick = KeyboardStick()
    stick.press("s", 0.0)
    for t in (0.3, 0.6, 0.9):  # keep rolling; pitch key released at t = 0
        stick.press("d", t)
    command, _ = stick.sample(1.0)
    assert command.elevator == 0.0  # 0.1 centred within 0.05 s after hold_s
    assert command.aileron == pytest.approx(0.3)


def test_throttle_is_a_lever_clamped_to_0_1() -> None:
    stick = KeyboardStick(TeleopConfig(initial_throttle=0.9, throttle_step=0.05))
    for key in ("r", "+", "=", "r"):
        stick.press(key, 0.0)
    assert stick.sample(0.0)[0].throttle == 1.0
    for _ in range(30):
        stick.press("f", 0.1)
    stick.press("-", 0.1)
    assert stick.sample(10.0)[0].throttle == 0.0  # no centring for throttle


def test_fire_is_true_for_one_sample() -> None:
    stick = KeyboardStick()
    stick.press("space", 0.0)
    assert stick.sample(0.0)[1] is True
    assert stick.sample(0.05)[1] is False


def test_centre_key_and_unknown_keys() -> None:
    stick = KeyboardStick()
    for key in ("s", "s", "d", "e", "r"):
        stick.press(key, 0.0)
    assert not stick.press("z", 0.0) and not stick.press("esc", 0.0)
    assert stick.press("x", 0.0)
    assert stick.sample(0.0)[0].as_tuple() == (0.0, 0.0, 0.0, pytest.approx(0.65))


def test_config_rejects_out_of_range_values() -> None:
    with pytest.raises(ValueError, match="stick_step"):
        TeleopConfig(stick_step=0.0)
    with pytest.raises(ValueError, match="initial_throttle"):
        TeleopConfig(initial_throttle=1.5)
    with pytest.raises(ValueError, match="hold_s"):
        TeleopConfig(hold_s=float("nan"))


def test_decoder_letters_space_arrows_and_split_sequences() -> None:
    d = KeyDecoder()
    assert d.feed("ws \n") == ["w", "s", "space"]
    assert d.feed("\x1b[A\x1b[B\x1bOC\x1b[D") == ["up", "down", "right", "left"]
    assert d.feed("a\x1b") == ["a"]  # incomplete sequence kept
    assert d.feed("[") == []
    assert d.feed("Cd") == ["right", "d"]
    assert d.feed("\x1bz") == ["esc", "z"]
    assert d.feed("\r\t\x03") == []


# --- instrument panel (pure) -----------------------------------------------------------------

def _own(t_s: float = 12.0) -> AircraftState:
    values = {f: 0.0 for f in AircraftState.__dataclass_fields__}
    values.update(time_s=t_s, east_m=-10_000.0, north_m=0.0, up_m=9000.0, altitude_m=9000.0,
                  heading_rad=math.radians(90.0), airspeed_mps=300.0, mach=0.98,
                  load_factor_g=1.2, v_east_mps=300.0)
    return AircraftState(**values)


def _report(**values) -> dict[str, float]:
    fields = SensorReport.field_names()
    return dict(zip(fields, SensorReport(**values).as_floats()))


def test_panel_shows_flight_radar_warning_datalink_and_the_last_contact() -> None:
    panel = InstrumentPanel("blue")
    stick = Command(0.1, -0.2, 0.0, 0.65)
    assert panel.lines(stick, False, 0.0)[0] == "blue: waiting for blue/state ..."
    panel.on_state(_own(), now_s=100.0)
    # Opponent 20 km east, flying west at 250 m/s, 1000 m higher: closure 300 + 250.
    panel.on_sensors(_report(time_s=12.0, radar_track=True, target_east_m=10_000.0,
                             target_north_m=0.0, target_up_m=10_000.0, target_v_east_mps=-250.0,
                             target_v_north_mps=0.0, target_v_up_mps=0.0,
                             target_range_m=20_025.0, target_bearing_rad=math.radians(90.0),
                             target_elevation_rad=math.radians(2.9), mwr_warning=True,
                             missile_bearing_rad=math.radians(95.0), datalink_active=True,
                             guided_missile_bearing_rad=math.radians(88.0), missiles_left=3,
                             launch_cue=True))
    text = "\n".join(panel.lines(stick, True, 100.5))
    for part in ("blue   t =    12.0 s", "HDG 090", "ALT   9000 m (29528 ft)",
                 "TAS  300 m/s ( 583 kt)", "MACH 0.98", "G +1.2", "missiles left 3",
                 "LAUNCH CUE", "RADAR CONTACT  brg 090  rng  20.0 km  closure  +549 m/s",
                 "el +2.9 deg", "MWS   MISSILE WARNING  brg 095", "DLINK guiding own missile  brg 088",
                 "LAST KNOWN  brg 090  rng  20.0 km  alt  10000 m    0.0 s ago",
                 "STICK ail +0.10  elv -0.20  rud +0.00  thr 0.65  FIRE"):
        assert part in text, (part, text)
    assert "STALE" not in text and "\x1b" not in text
    # The track is lost: the last known position stays, seen from where the aircraft is now.
    panel.on_state(_own(t_s=17.0), now_s=105.0)
    panel.on_sensors(_report(time_s=17.0, missiles_left=2))
    text = "\n".join(panel.lines(stick, False, 108.0))
    assert "RADAR no contact" in text and "MWS   clear" in text and "DLINK idle" in text
    assert "LAST KNOWN  brg 090  rng  20.0 km  alt  10000 m    5.0 s ago" in text
    assert "STALE: no state for 3 s" in text and "FIRE" not in text
    status = panel.status(stick, False, 108.0)
    assert "\n" not in status and status.startswith("blue t=17.0s hdg 090 alt 9000m")
    assert "radar no contact" in status and "msl 2" in status


# --- teleop_node over DDS --------------------------------------------------------------------

def test_teleop_node_publishes_keys_on_blue_control(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("ROS_DOMAIN_ID", DOMAIN_ID)  # an isolated graph
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import Joy

    from bvr_nodes.nodes.qos import CLOCK_QOS, CONTROL_QOS

    exe = str(Path(sys.executable).with_name("teleop_node"))
    proc = subprocess.Popen(
        [exe, "--ros-args", "-r", "__ns:=/blue", "-p", "rate_hz:=50.0",
         "-p", "use_sim_time:=true"],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
        env={**os.environ, "PYTHONUNBUFFERED": "1"})
    rclpy.init()
    node = Node("teleop_test")
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    got: list[Joy] = []
    node.create_subscription(Joy, "/blue/control", got.append, CONTROL_QOS)
    clock_pub = node.create_publisher(Clock, "/clock", CLOCK_QOS)
    paused = Clock()
    paused.clock.sec = 123  # sim time stands still: the node must still publish (wall timer)

    def wait_for(pred, timeout_s: float = 10.0) -> Joy:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            clock_pub.publish(paused)
            executor.spin_once(timeout_sec=0.02)
            for msg in got:
                if pred(msg):
                    got.clear()
                    return msg
            got.clear()
        raise AssertionError("no matching Joy on /blue/control")

    def send(keys: bytes) -> None:
        proc.stdin.write(keys)
        proc.stdin.flush()

    try:
        first = wait_for(lambda m: m.header.stamp.sec == 123, 20.0)
        assert list(first.axes) == pytest.approx([0.0, 0.0, 0.0, 0.6])
        assert list(first.buttons) == [0]
        send(b"sss")
        pulled = wait_for(lambda m: m.axes[1] > 0.25)
        assert list(pulled.axes) == pytest.approx([0.0, 0.3, 0.0, 0.6])
        send(b" ")
        fired = wait_for(lambda m: m.buttons[0] == 1)
        assert fired.header.stamp.sec == 123
        assert wait_for(lambda m: True).buttons[0] == 0  # one message only
        send(b"rr\x1b[C\n")
        moved = wait_for(lambda m: m.axes[0] > 0.05)
        assert moved.axes[0] == pytest.approx(0.1) and moved.axes[3] == pytest.approx(0.7)
        # Keys released: the stick centres, the throttle stays.
        centred = wait_for(lambda m: m.axes[0] == 0.0 and m.axes[1] == 0.0)
        assert centred.axes[3] == pytest.approx(0.7)
        proc.stdin.close()  # end of input: the node keeps publishing
        wait_for(lambda m: True)
        assert proc.poll() is None
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        if not proc.stdin.closed:
            proc.stdin.close()
        out = proc.stdout.read()
        proc.stdout.close()
    assert proc.returncode == 0, out.decode()
    assert b"flying /blue" in out
