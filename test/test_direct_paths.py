"""Direct mode's two compositions give the same answer on every robot of model_cases.

analysis.direct_exact chains the compiled pieces in one call (the live
monitor's per-sample path); arm_motion -> direct_motion ->
result_from_motion chains the same pieces from Python (the path OSQP and
reference mode take). Each robot and preset runs a motion with every joint
and the finger gap moving, at a held, a narrow (hard squeeze) and an open
gap (no squeeze), as one sample and as a batch; the measured-grip preset
with readings, one of them missing.
"""

import dataclasses

import numpy as np
import pytest
from model_cases import FRANKA, FRANKA_READY, GAP, IRB140_URDF, LEVEL_Q6, LIFT, THESIS

from slip_monitor.model import load_params
from slip_monitor.model.analysis import analyze_sample, direct_result, result_from_motion
from slip_monitor.model.motion import arm_motion, direct_motion
from slip_monitor.model.params import RobotParams
from slip_monitor.model.robot import robot_model
from slip_monitor.share import share_path

IRB140 = dataclasses.replace(THESIS, robot=RobotParams(source='urdf_file', urdf_file=str(IRB140_URDF)))
# params, the arm's pose, the held gap and the open one [m] (at or beyond the object's width: no squeeze).
CASES = {
    'thesis_dh': (THESIS, np.r_[np.zeros(5), LEVEL_Q6], GAP, 0.058),
    'irb140_urdf': (IRB140, np.r_[np.zeros(5), LEVEL_Q6], GAP, 0.058),
    'franka_urdf': (FRANKA, FRANKA_READY, GAP, 0.058),
    'lift': (LIFT, np.zeros(2), GAP, 0.058),
    'franka_hand_box': (load_params(share_path('config', 'franka_hand_box.yaml')), FRANKA_READY, 0.045, 0.053),
    'ur_bottle': (load_params(share_path('config', 'ur_bottle.yaml')), np.array([0.3, -1.2, 1.4, -1.8, -1.57, 0.2]),
                  0.068, 0.073),
}
FIELDS = ('lam', 'wrench', 'T_wc', 'grip_force', 'normal_force', 'tangential_force', 'torsion', 'f_t_max', 'm_n_max',
          'quality_contacts', 'quality', 'slip', 'grasp_lost')


def moving(arm_q0, gap, samples=40, rate=250.0):
    """Every joint swinging at its own frequency about arm_q0, the gap about gap: t (T,), q, qd, qdd (T, n)."""
    n = arm_q0.size + 1
    t = np.arange(samples) / rate
    omega = 2 * np.pi * (0.7 + 0.3 * np.arange(n))
    amplitude = np.r_[np.full(n - 1, 0.3), 0.002]
    q = np.r_[arm_q0, gap] + amplitude * np.sin(omega * t[:, None])
    return t, q, amplitude * omega * np.cos(omega * t[:, None]), -amplitude * omega ** 2 * np.sin(omega * t[:, None])


def stepwise(t, q, qd, qdd, params, measured):
    arm = arm_motion(q, qd, qdd, params.robot, params.gripper)
    return result_from_motion(t, q[:, -1], arm, direct_motion(arm, params.object.com_offset), params, 'direct', 'exact',
                              measured)


def assert_same(compiled, python):
    for name in FIELDS:
        np.testing.assert_allclose(getattr(compiled, name), getattr(python, name), rtol=1e-12, atol=1e-12,
                                   err_msg=name)
    for name in ('p_wo', 'R_wo', 'nu', 'nu_dot'):
        np.testing.assert_allclose(getattr(compiled.motion, name), getattr(python.motion, name), rtol=1e-12,
                                   atol=1e-12, err_msg=name)
    assert compiled.regions == python.regions


@pytest.mark.parametrize('case', CASES)
@pytest.mark.parametrize('gap', ['held', 'narrow', 'open'])
def test_the_one_call_direct_path_equals_the_step_by_step_one(case, gap):
    params, arm_q0, held, wide = CASES[case]
    assert robot_model(params.robot, params.gripper).n_joints == arm_q0.size + 1
    t, q, qd, qdd = moving(arm_q0, {'held': held, 'narrow': 0.01, 'open': wide}[gap])
    measured = 60.0 + 20.0 * np.sin(t)
    measured[3] = np.nan
    compiled = direct_result(t, q, qd, qdd, params, 'exact', measured)
    assert np.all(np.isfinite(compiled.lam)) and compiled.quality_contacts.shape == (t.size, 2)
    assert compiled.grasp_lost.all() == (gap == 'open')
    assert_same(compiled, stepwise(t, q, qd, qdd, params, measured))
    k = t.size // 2
    one = slice(k, k + 1)
    assert_same(analyze_sample(q[k], qd[k], qdd[k], params, t=t[k], measured_grip=measured[k]),
                stepwise(t[one], q[one], qd[one], qdd[one], params, measured[one]))
