"""Direct mode's two compositions give the same answer on every robot of model_cases.

analysis.direct_exact chains the compiled pieces in one call (the live
monitor's per-sample path); arm_motion -> direct_motion ->
result_from_motion chains the same pieces from Python (the path OSQP and
reference mode take). Each robot runs a motion with every joint and the
finger gap moving, at a held, a narrow (hard squeeze) and an open gap (no
squeeze), as one sample and as a batch.
"""

import dataclasses

import numpy as np
import pytest
from model_cases import FRANKA, FRANKA_READY, GAP, IRB140_URDF, LEVEL_Q6, LIFT, THESIS

from slip_monitor.model.analysis import analyze_sample, direct_result, result_from_motion
from slip_monitor.model.motion import arm_motion, direct_motion
from slip_monitor.model.params import RobotParams
from slip_monitor.model.robot import robot_model

IRB140 = dataclasses.replace(THESIS, robot=RobotParams(source='urdf_file', urdf_file=str(IRB140_URDF)))
CASES = {
    'thesis_dh': (THESIS, np.r_[np.zeros(5), LEVEL_Q6]),
    'irb140_urdf': (IRB140, np.r_[np.zeros(5), LEVEL_Q6]),
    'franka_urdf': (FRANKA, FRANKA_READY),
    'lift': (LIFT, np.zeros(2)),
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


def stepwise(t, q, qd, qdd, params):
    arm = arm_motion(q, qd, qdd, params.robot, params.gripper)
    return result_from_motion(t, q[:, -1], arm, direct_motion(arm), params, 'direct', 'exact')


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
    params, arm_q0 = CASES[case]
    assert robot_model(params.robot, params.gripper).n_joints == arm_q0.size + 1
    width = {'held': GAP, 'narrow': 0.01, 'open': params.object.diameter + 0.005}[gap]
    t, q, qd, qdd = moving(arm_q0, width)
    compiled = direct_result(t, q, qd, qdd, params, 'exact')
    assert np.all(np.isfinite(compiled.lam)) and compiled.quality_contacts.shape == (t.size, 2)
    assert_same(compiled, stepwise(t, q, qd, qdd, params))
    k = t.size // 2
    assert_same(analyze_sample(q[k], qd[k], qdd[k], params, t=t[k]), stepwise(t[k:k + 1], q[k:k + 1],
                                                                             qd[k:k + 1], qdd[k:k + 1], params))
