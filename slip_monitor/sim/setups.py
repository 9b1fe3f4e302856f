"""A parameter file played by the cell's nodes: its arm, home, plan and the node arguments it needs; free of ROS.

slip-monitor closed-loop runs the thesis's ball on the IRB 140 by default;
with a preset (config/franka_hand_box.yaml, config/ur_bottle.yaml) the
nodes load that file, and this module says what else they must be told:
the URDF's absolute path (a node does not resolve it against the file, as
load_params does), the arm's joint names for the cell, the gripper joint
whose effort a measured grip reads (the cell publishes the pads' force
there), and the plan: the preset's shake (slip_monitor.sim.shake) from its
home, with its derivatives.
"""

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from slip_monitor.model import load_params
from slip_monitor.model.robot import robot_model
from slip_monitor.settings import node_defaults
from slip_monitor.sim.settings import CellSettings, home_joints
from slip_monitor.sim.shake import grasp_shake, Shake

# The plan's derivatives are central differences on a grid this many times finer than its points.
FINE = 20


@dataclass(frozen=True)
class Setup:
    """A parameter file for the cell's nodes: path, Params, CellSettings, arm joint names, home (n,) [rad]."""

    path: Path
    params: object
    cell: CellSettings
    joint_names: tuple
    home: np.ndarray

    def model_arguments(self):
        """--ros-args arguments every node of the run takes: the file, and its URDF by absolute path."""
        arguments = ['--params-file', str(self.path)]
        if self.params.robot.urdf_file:
            arguments += ['-p', f'robot.urdf_file:={self.params.robot.urdf_file}']
        return arguments

    def cell_arguments(self):
        """sim_cell_node's: the model's, and the arm's joint names (the cell publishes and follows them)."""
        return self.model_arguments() + ['-p', f'sim_cell.joint_names:=[{",".join(self.joint_names)}]']

    def monitor_arguments(self):
        """slip_monitor_node's: the model's, and for a measured grip the cell's gripper joint as its effort."""
        arguments = self.model_arguments()
        if self.params.gripper.grip_force.source == 'measured':
            arguments += ['-p', f'gripper.grip_force.effort_joint:={node_defaults("sim_cell")["gripper_joint"]}']
        return arguments


def load_setup(path):
    """Setup of a parameter file (its home: sim_cell.initial_joints_deg there, else the package's)."""
    path = Path(path).resolve()
    params = load_params(path)
    arm = robot_model(params.robot, params.gripper).joint_names[:-1]
    return Setup(path=path, params=params, cell=CellSettings.for_file(path), joint_names=tuple(arm),
                 home=home_joints(path, len(arm)))


def shake_plan(setup, frequency, amplitude, plan_step):
    """(t (T,), q (T, n), qd, qdd) of the setup's shake on a plan_step grid [s]; the gap is the object's width."""
    shake = Shake(frequency=frequency, amplitude=amplitude, gap=setup.params.object.width_m)
    h = plan_step / FINE
    t, q = grasp_shake(setup.params, setup.home, shake, h)
    qd = np.gradient(q[:, :-1], h, axis=0)
    qdd = np.gradient(qd, h, axis=0)
    return t[::FINE], q[::FINE, :-1], qd[::FINE], qdd[::FINE]
