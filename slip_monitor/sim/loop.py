"""The closed loop without ROS: the cell, the online monitor's grip advice and the grip controller, in one process.

What slip-monitor closed-loop runs (b) over DDS, stepped here on one
clock: the cell steps the motion; at every sample period the online model
(slip_monitor.model.online, the monitor node's code) takes the arm's joints
with the cell's finger gap (a measured grip's reading is not passed: the
model takes the set force); every advice period its grip
advice (slip_monitor.model.advice, at the monitor's target) goes to the grip
controller (slip_monitor.control.grip, the node's rules: a force for a
force-controlled gripper, a gap otherwise), whose command the cell takes at
once. Quick enough for a unit test, and free of the network's delays, so
it shows what the rules do, not what the transport adds.
"""

import numpy as np

from slip_monitor.control.grip import ForceGripController, GripController
from slip_monitor.live.samples import Sample
from slip_monitor.model.advice import grip_advice
from slip_monitor.model.friction import object_force
from slip_monitor.model.online import OnlineGrasp
from slip_monitor.sim.cell import Cell
from slip_monitor.sim.motion import palm_poses, simulate
from slip_monitor.units import NS_PER_S


def grip_controller_for(params, grip_settings):
    """The grip controller node's controller for params' gripper: ForceGripController or GripController."""
    grip = params.gripper.grip_force
    if grip.force_controlled:
        return ForceGripController(grip_settings, grip.force, grip.max_force)
    obj = params.object
    return GripController(grip_settings, lambda gap: float(object_force(gap, obj.diameter, obj.force_poly)))


def closed_loop(params, settings, grip_settings, q, sample_period, advice_target, advice_period):
    """Run joints q (T, n) (the cell's step apart; last column the gap) with the grip controlled.

    Returns (CellRun, commands): commands (K, 2) of (t [s], the controller's
    command: a force [N] or a gap [m]) at each sample.
    """
    poses = palm_poses(q, params)
    cell = Cell(params, settings, poses[0], q[0, -1])
    controller = grip_controller_for(params, grip_settings)
    online = OnlineGrasp(params)
    stride = int(round(sample_period / settings.timestep))
    advice_every = max(int(round(advice_period / sample_period)), 1)
    commands, samples = [], [0]

    def control(cell, k):
        if k % stride:
            return
        joints = np.append(q[k, :-1], cell.gap)
        step = online.push(Sample(stamp_ns=int(round(cell.t * NS_PER_S)), q=joints, grasp=''))
        samples[0] += 1
        if step.result is not None and samples[0] % advice_every == 0:
            advice = grip_advice(step.result.lam[0], params, advice_target)
            if advice.feasible:
                controller.advise(cell.t, advice.grip_force if cell.force_controlled else advice.gap)
        command = controller.update(cell.t)
        commands.append((cell.t, command))
        if cell.force_controlled:
            cell.command_gap(grip_settings.min_gap, command)
        else:
            cell.command_gap(command, grip_settings.max_force)

    return simulate(cell, poses, before_step=control), np.array(commands)
