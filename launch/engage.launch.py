"""The graph ``bvr-engage`` starts, as a ROS 2 launch file (for a full ROS 2 Jazzy install).

    ros2 launch bvr_nodes engage.launch.py blue:=expert seed:=3
    ros2 launch bvr_nodes engage.launch.py blue:=scripted scenario:=/path/scenario.yaml

| argument | default | meaning |
| --- | --- | --- |
| ``blue`` | ``expert`` | blue seat: ``expert``, ``bayes``, ``aggressive``, ``disciplined``, ``defensive``, a doctrine family member (``league-0`` ... ``league-23``, ``validation-0`` ... ``-11``, ``test-0`` ... ``-5``), ``scripted`` or ``external`` (``human`` needs a terminal: use ``bvr-engage --blue human``) |
| ``scenario`` | ``""`` | scenario YAML; empty = the package's ``config/scenario_default.yaml`` |
| ``bag`` | ``""`` | record to this bag folder (must not exist); empty = no recorder |
| ``seed`` | ``-1`` | the engagement's seed (``simulator_node`` ``seed``); -1 = the scenario's |

The launch ends with the engagement: when ``simulator_node`` exits (its ``end`` event sent),
every other node is shut down (the recorder closes its bag) and ``ros2 launch`` returns.

Red flies the AI (``bayes``). Every node runs in lockstep under the simulator, which waits for
exactly the nodes listed here (``wait_for_nodes``) before step 0, so the launch order does not
matter and the same seed gives the same engagement. Discovery is limited to this host, as
``bvr-engage`` does; choose a free ``ROS_DOMAIN_ID`` yourself. ``bvr-engage`` adds what a
launch file cannot: per-round seeds, summaries, Table 5 and supervision; prefer it for
experiments. ``SEAT_NODES`` is the seat registry's graph
(``bvr_nodes.core.tactics.seats.launch_seat_nodes()``), written out so that ``ros2 launch``
needs none of the package's dependencies; ``test/test_launch_file.py`` checks it equals it.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction, SetEnvironmentVariable, Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

RED_SEAT = "bayes"
SEAT_NODES = {
    "expert": ("situation_node", "tactics_node", "actor_node"),
    "bayes": ("situation_node", "tactics_node", "actor_node"),
    "aggressive": ("situation_node", "tactics_node", "actor_node"),
    "disciplined": ("situation_node", "tactics_node", "actor_node"),
    "defensive": ("situation_node", "tactics_node", "actor_node"),
    # The parametric doctrine family's league, validation and test members.
    "league-0": ("situation_node", "tactics_node", "actor_node"),
    "league-1": ("situation_node", "tactics_node", "actor_node"),
    "league-2": ("situation_node", "tactics_node", "actor_node"),
    "league-3": ("situation_node", "tactics_node", "actor_node"),
    "league-4": ("situation_node", "tactics_node", "actor_node"),
    "league-5": ("situation_node", "tactics_node", "actor_node"),
    "league-6": ("situation_node", "tactics_node", "actor_node"),
    "league-7": ("situation_node", "tactics_node", "actor_node"),
    "league-8": ("situation_node", "tactics_node", "actor_node"),
    "league-9": ("situation_node", "tactics_node", "actor_node"),
    "league-10": ("situation_node", "tactics_node", "actor_node"),
    "league-11": ("situation_node", "tactics_node", "actor_node"),
    "league-12": ("situation_node", "tactics_node", "actor_node"),
    "league-13": ("situation_node", "tactics_node", "actor_node"),
    "league-14": ("situation_node", "tactics_node", "actor_node"),
    "league-15": ("situation_node", "tactics_node", "actor_node"),
    "league-16": ("situation_node", "tactics_node", "actor_node"),
    "league-17": ("situation_node", "tactics_node", "actor_node"),
    "league-18": ("situation_node", "tactics_node", "actor_node"),
    "league-19": ("situation_node", "tactics_node", "actor_node"),
    "league-20": ("situation_node", "tactics_node", "actor_node"),
    "league-21": ("situation_node", "tactics_node", "actor_node"),
    "league-22": ("situation_node", "tactics_node", "actor_node"),
    "league-23": ("situation_node", "tactics_node", "actor_node"),
    "validation-0": ("situation_node", "tactics_node", "actor_node"),
    "validation-1": ("situation_node", "tactics_node", "actor_node"),
    "validation-2": ("situation_node", "tactics_node", "actor_node"),
    "validation-3": ("situation_node", "tactics_node", "actor_node"),
    "validation-4": ("situation_node", "tactics_node", "actor_node"),
    "validation-5": ("situation_node", "tactics_node", "actor_node"),
    "validation-6": ("situation_node", "tactics_node", "actor_node"),
    "validation-7": ("situation_node", "tactics_node", "actor_node"),
    "validation-8": ("situation_node", "tactics_node", "actor_node"),
    "validation-9": ("situation_node", "tactics_node", "actor_node"),
    "validation-10": ("situation_node", "tactics_node", "actor_node"),
    "validation-11": ("situation_node", "tactics_node", "actor_node"),
    "test-0": ("situation_node", "tactics_node", "actor_node"),
    "test-1": ("situation_node", "tactics_node", "actor_node"),
    "test-2": ("situation_node", "tactics_node", "actor_node"),
    "test-3": ("situation_node", "tactics_node", "actor_node"),
    "test-4": ("situation_node", "tactics_node", "actor_node"),
    "test-5": ("situation_node", "tactics_node", "actor_node"),
    "scripted": ("actor_node",),
    "external": ("actor_node",),
}


def _node_parameters(exe: str, seat: str) -> dict:
    if exe == "tactics_node":
        return {"policy": seat}
    if exe == "actor_node" and seat == "scripted":
        return {"model_path": "pid"}
    return {}


def _graph(context, *_args, **_kwargs) -> list:
    blue = LaunchConfiguration("blue").perform(context)
    if blue not in SEAT_NODES:
        raise RuntimeError(f"blue:={blue!r} is not one of {sorted(SEAT_NODES)}")
    scenario = LaunchConfiguration("scenario").perform(context)
    seed_text = LaunchConfiguration("seed").perform(context)
    try:
        seed = int(seed_text)
    except ValueError:
        raise RuntimeError(f"seed:={seed_text!r} is not an integer (-1: the scenario's)") from None
    bag = LaunchConfiguration("bag").perform(context)
    actions, waited = [], []
    if bag:
        actions.append(Node(package="bvr_nodes", executable="recorder_node", output="screen",
                            parameters=[{"bag_path": bag, "log_time": "clock_topic"}]))
    for aircraft, seat in (("red", RED_SEAT), ("blue", blue)):
        for exe in SEAT_NODES[seat]:
            waited.append(f"/{aircraft}/{exe}")
            actions.append(Node(package="bvr_nodes", executable=exe, namespace=aircraft,
                                output="screen", parameters=[_node_parameters(exe, seat)]))
    # The simulator exits when the engagement ends: so does the launch, and every node in it.
    actions.append(Node(package="bvr_nodes", executable="simulator_node", output="screen",
                        parameters=[{"scenario": scenario, "wait_for_nodes": ",".join(waited),
                                     "startup_timeout_s": 60.0, "seed": seed}],
                        on_exit=Shutdown(reason="the engagement ended")))
    return actions


def generate_launch_description() -> LaunchDescription:
    return LaunchDescription([
        SetEnvironmentVariable("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST"),
        DeclareLaunchArgument("blue", default_value="expert", description="blue seat"),
        DeclareLaunchArgument("scenario", default_value="", description="scenario YAML"),
        DeclareLaunchArgument("bag", default_value="", description="bag folder to record"),
        DeclareLaunchArgument("seed", default_value="-1",
                              description="engagement seed; -1 = the scenario's"),
        OpaqueFunction(function=_graph),
    ])
