"""teleop_node: the human seat — a terminal keyboard flies one aircraft through ``control``.

``teleop_node --ros-args -r __ns:=/blue`` flies blue. The keys and the stick model (key repeat
moves the stick, released keys centre it, throttle stays put, space fires) and the instrument
panel are in :mod:`bvr_nodes.core.flight.teleop`; this node only reads the terminal, publishes
and draws.

Topics (relative)

| topic | type | dir | content |
| --- | --- | --- | --- |
| ``control`` | sensor_msgs/Joy | out | axes [aileron, elevator, rudder, throttle], buttons [fire]; at ``rate_hz`` wall-clock, stamped with the node clock (sim time with ``use_sim_time:=true``) |
| ``state`` | sensor_msgs/JointState | in | own AircraftState by field name: the panel's flight instruments |
| ``sensors`` | sensor_msgs/JointState | in | own SensorReport by field name: radar, missile warning, datalink, missiles left |

Parameters

| name | default | meaning |
| --- | --- | --- |
| ``rate_hz`` | 20.0 | publish rate on the wall clock (1 .. 200 Hz), also while sim time is paused |
| ``stick_step`` | 0.1 | stick deflection per key press (0 .. 1] |
| ``throttle_step`` | 0.05 | throttle change per key press (0 .. 1] |
| ``hold_s`` | 0.5 | an axis with no key press for this long starts to centre [0 .. 5] s |
| ``center_rate_per_s`` | 2.0 | centring speed (0 .. 100] per s |
| ``initial_throttle`` | 0.6 | throttle at start [0 .. 1] |
| ``invert_pitch`` | false | swap w/up and s/down |
| ``panel_rate_hz`` | 10.0 | instrument panel redraws per wall second on a terminal (1 .. 60 Hz) |

Input: with a terminal on stdin it is switched to cbreak mode (keys arrive one by one without
Enter, no echo, Ctrl-C still quits) and restored at exit. Without a terminal (a pipe, a file)
the bytes of stdin are read as they come — ``printf 'sss ' | teleop_node`` pulls up three steps
and fires — and at end of input the node keeps publishing (stick centred, throttle held).

Instrument panel (:class:`~bvr_nodes.core.flight.teleop.InstrumentPanel`: heading, altitude,
speed, Mach, g, missiles left, radar contact bearing / range / closure, missile warning and its
bearing, datalink, the opponent's last known position, the stick): with a terminal on stdout it
is redrawn in place (cursor home, each line cleared to its end, the rest of the screen cleared:
no scrolling); otherwise one status line is printed per wall second (a log, a pipe).

Play it against the simulator in ``realtime`` mode: in ``lockstep`` the simulator waits for a
command stamped with each step, which a human does not send. A joystick can take the seat
instead of the keyboard: any node publishing ``sensor_msgs/Joy`` with the contract's axes
(order [aileron, elevator, rudder, throttle], ranges [-1, 1] and throttle [0, 1], elevator +1 =
nose up, ``buttons[0]`` = fire) is remapped onto the seat, e.g.
``joy_node --ros-args -r joy:=/blue/control`` when its axes are configured in that order.
"""

from __future__ import annotations

import os
import select
import shutil
import sys
import termios
import textwrap
import time
import tty

import rclpy
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState, Joy

from bvr_nodes.core.flight.aircraft import AircraftState
from bvr_nodes.core.flight.teleop import (
    InstrumentPanel,
    KeyboardStick,
    KeyDecoder,
    TeleopConfig,
    help_text,
)
from bvr_nodes.core.sensing.sensors import SensorReport
from bvr_nodes.nodes import convert
from bvr_nodes.nodes.convert import command_to_joy
from bvr_nodes.nodes.qos import CONTROL_QOS, STATE_QOS

#: Terminal control: cursor home, clear to the end of the line, clear to the end of the screen.
HOME, CLEAR_LINE, CLEAR_BELOW = "\x1b[H", "\x1b[K", "\x1b[J"
#: Wall seconds between status lines when stdout is not a terminal.
STATUS_PERIOD_S = 1.0


class TerminalKeys:
    """Key names from a file descriptor: cbreak mode on a TTY, raw bytes from a pipe."""

    def __init__(self, fd: int) -> None:
        self.fd = fd
        self.eof = False
        self.decoder = KeyDecoder()
        self.is_tty = os.isatty(fd)
        self._saved = termios.tcgetattr(fd) if self.is_tty else None
        if self.is_tty:
            tty.setcbreak(fd)

    def read(self) -> list[str]:
        """Every key that has arrived since the last call (never blocks)."""
        keys: list[str] = []
        while not self.eof and select.select([self.fd], [], [], 0.0)[0]:
            data = os.read(self.fd, 4096)
            if not data:
                self.eof = True
                break
            keys += self.decoder.feed(data.decode("utf-8", errors="ignore"))
        return keys

    def restore(self) -> None:
        if self._saved is not None:
            termios.tcsetattr(self.fd, termios.TCSADRAIN, self._saved)
            self._saved = None
            print(file=sys.stdout, flush=True)  # leave the panel on the screen


class TeleopNode(Node):
    """See module docstring."""

    def __init__(self, keys: TerminalKeys) -> None:
        super().__init__("teleop_node")

        def param(name: str, default: float, lo: float, hi: float, text: str) -> float:
            return self.declare_parameter(name, default, ParameterDescriptor(
                description=text, floating_point_range=[
                    FloatingPointRange(from_value=lo, to_value=hi)])).value

        rate_hz = param("rate_hz", 20.0, 1.0, 200.0, "publish rate, wall clock (Hz)")
        config = TeleopConfig(
            stick_step=param("stick_step", 0.1, 0.0, 1.0, "stick deflection per key press"),
            throttle_step=param("throttle_step", 0.05, 0.0, 1.0, "throttle per key press"),
            hold_s=param("hold_s", 0.5, 0.0, 5.0, "seconds before an idle axis centres"),
            center_rate_per_s=param("center_rate_per_s", 2.0, 0.0, 100.0, "centring speed (1/s)"),
            initial_throttle=param("initial_throttle", 0.6, 0.0, 1.0, "throttle at start"),
            invert_pitch=self.declare_parameter("invert_pitch", False, ParameterDescriptor(
                description="swap w/up and s/down")).value,
        )
        panel_hz = param("panel_rate_hz", 10.0, 1.0, 60.0, "panel redraws per second")
        self.keys = keys
        self.stick = KeyboardStick(config)
        self.command, self.fire = self.stick.sample(time.monotonic())
        self.pub = self.create_publisher(Joy, "control", CONTROL_QOS)
        self.panel = InstrumentPanel(self.get_namespace().strip("/") or "aircraft")
        self.out = sys.stdout
        self.panel_tty = self.out.isatty()
        self._state_dec = convert.JointStateDecoder(convert.STATE_FIELDS)
        self._sensors_dec = convert.JointStateDecoder(SensorReport.field_names())
        self.create_subscription(JointState, "state", self.on_state, STATE_QOS, raw=True)
        self.create_subscription(JointState, "sensors", self.on_sensors, STATE_QOS, raw=True)
        wall = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(1.0 / rate_hz, self.on_timer, clock=wall)
        self.create_timer(1.0 / panel_hz if self.panel_tty else STATUS_PERIOD_S, self.on_panel,
                          clock=wall)
        if self.panel_tty:
            self.out.write("\x1b[2J")  # a clean screen once; then redrawn in place
        self.get_logger().info(
            f"flying {self.get_namespace()} from the keyboard "
            f"({'terminal' if keys.is_tty else 'stdin stream'}) at {rate_hz:g} Hz; {help_text()}")

    def on_timer(self) -> None:
        now_s = time.monotonic()
        was_eof = self.keys.eof
        for key in self.keys.read():
            self.stick.press(key, now_s)
        if self.keys.eof and not was_eof:
            self.get_logger().info("end of input: stick centres, throttle held")
        command, fire = self.stick.sample(now_s)
        self.command = command
        self.fire = self.fire or fire  # shown until the next redraw
        self.pub.publish(command_to_joy(command, self.get_clock().now().nanoseconds, fire))

    def on_state(self, data: bytes) -> None:
        fast = self._state_dec.decode(data)
        try:
            state = (AircraftState(*fast[1]) if fast is not None
                     else convert.joint_state_to_state(deserialize_message(data, JointState)))
        except ValueError as exc:
            self.get_logger().warn(f"state rejected: {exc}", throttle_duration_sec=1.0)
            return
        self.panel.on_state(state, time.monotonic())

    def on_sensors(self, data: bytes) -> None:
        fast = self._sensors_dec.decode(data)
        try:
            report = (dict(zip(self._sensors_dec.fields, fast[1])) if fast is not None
                      else convert.joint_state_to_dict(deserialize_message(data, JointState)))
        except ValueError as exc:
            self.get_logger().warn(f"sensors rejected: {exc}", throttle_duration_sec=1.0)
            return
        self.panel.on_sensors(report)

    def on_panel(self) -> None:
        """Redraw the panel in place on a terminal; else print one status line."""
        now_s = time.monotonic()
        if self.panel_tty:  # within the terminal's width: a wrapped line would scroll it
            width = max(shutil.get_terminal_size((100, 30)).columns - 1, 20)
            lines = [line[:width] for line in self.panel.lines(self.command, self.fire, now_s)]
            lines += textwrap.wrap(help_text(), width)
            self.out.write(HOME + "".join(f"{line}{CLEAR_LINE}\n" for line in lines)
                           + CLEAR_BELOW)
        else:
            self.out.write(self.panel.status(self.command, self.fire, now_s) + "\n")
        self.out.flush()
        self.fire = False


def main(args: list[str] | None = None) -> int:
    """Console script ``teleop_node``: 0 on Ctrl-C / SIGTERM, 2 on a bad parameter."""
    rclpy.init(args=args)
    try:
        keys = TerminalKeys(sys.stdin.fileno())
    except (AttributeError, ValueError, OSError):  # no stdin at all: nothing to read
        keys = TerminalKeys(os.open(os.devnull, os.O_RDONLY))
    node = None
    try:
        node = TeleopNode(keys)
        # Slices, not rclpy.spin(): a SIGTERM between spin's wait sets can go unseen by it
        # (the external-seat example hung so once in CI); a slice ends within 0.5 s of shutdown.
        while rclpy.ok(context=node.context):
            rclpy.spin_once(node, timeout_sec=0.5)
    except (ValueError, ParameterException) as exc:
        print(f"teleop_node: bad parameter: {exc}", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        keys.restore()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
