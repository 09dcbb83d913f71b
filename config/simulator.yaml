# simulator_node parameters (ROS 2 parameter file: --ros-args --params-file config/simulator.yaml).
# Descriptions and ranges: bvr_nodes/nodes/simulator_node.py.
simulator_node:
  ros__parameters:
    scenario: ""              # empty: the package's config/scenario_default.yaml
    mode: ""                  # lockstep | realtime; empty: the scenario's mode
    startup_timeout_s: 10.0   # lockstep: wall s to wait for the AI controllers before step 0
