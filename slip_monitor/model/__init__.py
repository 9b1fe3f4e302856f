"""The grasp and friction model of the thesis (Chapters 2-4), free of ROS.

Conventions, stated once:

- SI units and radians throughout; batched arrays put time first.
- Joint vector q (T, 7): six arm joints [rad] and the finger gap q_7 [m].
- Twists are (v, omega), wrenches (f, tau), as the thesis's (2.13), (2.14).
- The object's twist and wrench live in B_N: origin at the CoM, axes
  aligned with the world (base) frame N.
- Local contact wrench lambda_i = (f_x, f_y, f_z, tau_x) in contact frame i
  (x = normal into the object, z = approach direction).
- Names carry their frames: R_wc (rotation of contact frame c in world w),
  p_wo (object origin in w), T_wc = T_w7 H_c^7.

Public API: load_params(path) -> Params;
analyze(t, q, qd, qdd, params, mode='direct' | 'reference') -> GraspResult;
analyze_sample(q, qd, qdd, params, t) -> GraspResult with T = 1 (one sample, fast);
robot_model(params.robot, params.gripper) -> Robot (joint names and count).
"""

from slip_monitor.model.analysis import GraspResult, analyze, analyze_sample
from slip_monitor.model.params import Params, load_params, params_from_dict
from slip_monitor.model.robot import robot_model
from slip_monitor.model.slip import SlipRegion

__all__ = ['analyze', 'analyze_sample', 'GraspResult', 'load_params', 'Params', 'params_from_dict', 'robot_model',
           'SlipRegion']
