"""The lines ``bvr-engage`` prints for its user: where to connect the live viewers, what to
start for an external seat."""

from __future__ import annotations


def live_help(pace: float) -> list[str]:
    """Where to connect to the live viewers (printed once the round runs)."""
    from bvr_nodes.paths import share_path

    try:
        layout = str(share_path("config", "foxglove_layout.json"))
    except FileNotFoundError:
        layout = "config/foxglove_layout.json"
    return [("live: Tacview (Advanced): Record > Real-Time Telemetry (older: File > Connect), "
            "127.0.0.1:42674, no password"),
            ("live: Foxglove: Open connection > Foxglove WebSocket, ws://localhost:8765; "
            f"Layouts > Import from file > {layout}"),
            f"live: lockstep paced at {pace:g}x real time" if pace else
            "live: lockstep unpaced (as fast as it goes; --pace N to follow it)"]


def external_seat_help(names: list[str], domain_id: int) -> str:
    """What a user must start for an external seat (printed while the orchestrator waits)."""
    topics = ", ".join(f"/{n}/setpoint" for n in names)
    return (f"external seat {', '.join(names)}: start your tactics node now with "
            f"ROS_DOMAIN_ID={domain_id} ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST; it reads "
            f"/<ac>/state and /<ac>/sensors (sensor_msgs/JointState) and publishes {topics} "
            "(sensor_msgs/JointState: heading_rad, altitude_m, speed_mps, row, fire), stamped "
            "like the state it answers (example: examples/external_tactics_node.py)")
