"""The cell played along a timeline of joint plans and gripper commands, as a robot driver would; free of ROS.

Time t is the cell's: 0 when the grasp has settled. The arm holds its
initial joints until a plan arrives, then follows it (FollowedPlan); the
physics steps are grouped into batches whose palm poses come from one
vectorised forward-kinematics call.
"""

from dataclasses import dataclass

import numpy as np

from slip_monitor.sim.cell import Cell
from slip_monitor.sim.motion import palm_poses
from slip_monitor.sim.trajectory import FollowedPlan, TrajectoryPoints

# Names of the ground-truth values the player reports per sample, in order (sensor_msgs/JointState ~/object).
OBJECT_FIELDS = ('slip_distance', 'slip_speed_1', 'slip_speed_2', 'sliding', 'rotation', 'displacement_x',
                 'displacement_y', 'displacement_z', 'gap', 'pad_gap', 'tracking_error', 'first_slide')


@dataclass(frozen=True)
class Sample:
    """One published instant: t [s], arm joints q (n,) [rad], gap [m], grip_force [N], values by OBJECT_FIELDS.

    grip_force: the force each pad pushes with (what a gripper reports as
    its effort); values: the ground truth; first_slide is -1 until the object first slides, then its t [s].
    """

    t: float
    q: np.ndarray
    gap: float
    grip_force: float
    values: np.ndarray


class CellPlayer:
    """The cell, its arm plan and its sampling.

    params: the model's Params; settings: CellSettings; q_arm (n,) [rad] and
    gap [m] at the start; publish_period: simulated seconds between Samples.
    """

    def __init__(self, params, settings, q_arm, gap, publish_period):
        self.params = params
        self._q0 = np.asarray(q_arm, dtype=float)
        self._plan = None
        self._period = float(publish_period)
        self.cell = Cell(params, settings, self._poses(self._q0[None], gap)[0], gap)
        self._next = self._period

    def _poses(self, q_arm, gap):
        return palm_poses(np.column_stack([q_arm, np.full(len(q_arm), gap)]), self.params)

    def arm(self, t):
        """Arm joints (T, 6) [rad] at times t (T,) [s]."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        return np.repeat(self._q0[None], t.size, axis=0) if self._plan is None else self._plan(t)

    def follow(self, points):
        """Start a new plan (TrajectoryPoints, start in cell time; 0 or earlier = now) from where the arm is.

        Returns the cell time [s] it ends at.
        """
        now = self.cell.t
        start = points.start if points.start > now else now
        qd_now = np.zeros_like(self._q0) if self._plan is None else self._plan.velocity([now])[0]
        self._plan = FollowedPlan(points, start, self.arm([now])[0], qd_now)
        return self._plan.end

    def stop(self):
        """Hold the arm where it is now, as a controller does when its goal is canceled."""
        here = self.arm([self.cell.t])
        self.follow(TrajectoryPoints(start=0.0, times=np.zeros(1), positions=here, velocities=None,
                                     accelerations=None))

    def advance(self, t_end):
        """Step the physics up to t_end [s]; returns the Samples that fell due on the way."""
        h = self.cell.settings.timestep
        steps = int(np.floor((t_end - self.cell.t) / h + 1e-9))
        if steps <= 0:
            return []
        times = self.cell.t + h * np.arange(1, steps + 1)
        q = self.arm(times)
        poses = self._poses(q, self.cell.gap)
        samples = []
        for k in range(steps):
            self.cell.step(poses[k])
            if self.cell.t >= self._next - 0.5 * h:
                self._next += self._period
                truth = self.cell.truth()
                first = -1.0 if self.cell.first_slide is None else self.cell.first_slide
                values = np.array([truth.slip_distance, *truth.slip_speed, float(truth.sliding), truth.rotation,
                                   *truth.displacement, self.cell.gap, self.cell.pad_gap(),
                                   self.cell.tracking_error(), first])
                samples.append(Sample(t=truth.t, q=q[k], gap=self.cell.gap, grip_force=self.cell.pad_force(),
                                      values=values))
        return samples
