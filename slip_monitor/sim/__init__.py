"""The physics cell: a MuJoCo simulation of the palm, the pads and the held object, free of ROS.

Cell (slip_monitor.sim.cell) steps the physics; simulate and palm_poses
(slip_monitor.sim.motion) run a commanded joint motion through it;
CellSettings (slip_monitor.sim.settings) holds the ``cell`` section of
config/nodes.yaml.
"""
