"""The whole model over a motion: arm -> object -> wrenches -> friction -> slip."""

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from slip_monitor.model.advice import grip_advice
from slip_monitor.model.dynamics import inertia_constants, object_wrenches
from slip_monitor.model.friction import contact_friction, contact_friction_constants
from slip_monitor.model.grasp import grasp_matrix_transpose
from slip_monitor.model.chain import chain_motion
from slip_monitor.model.motion import (ObjectMotion, ReferenceMotion, arm_motion, direct_motion, direct_run,
                                       pack_arm)
from slip_monitor.model.robot import pinocchio_states, robot_model
from slip_monitor.model.slip import slip_regions
from slip_monitor.model.vectors import compiled
from slip_monitor.model.wrench import OsqpContactWrenches, checked_wrenches, exact_all, exact_two_soft_contact_wrenches

MODES = ('direct', 'reference')
# Any advice target in (0, 1) loads the same compiled code.
WARM_UP_TARGET = 0.5


@dataclass(frozen=True)
class GraspResult:
    """Per sample t (T,) and contact i = 1, 2 (axis 1 of the (T, 2) arrays).

    lam (T, 2, 4): local contact wrench lambda_i = (f_x, f_y, f_z, tau_x) in
        contact frame i [N, N m], the QP (3.15) answer before the grip force.
    grip_force (T,): the grip force F [N] added to both normals, per
        gripper.grip_force: F_ob (4.3), the set force, or the reading.
    normal_force (T, 2): N_i = lambda_i,fx + F [N].
    tangential_force (T, 2): f_t = |(f_y, f_z)| [N]; torsion (T, 2): m_n = tau_x [N m].
    f_t_max, m_n_max (T, 2): friction limits (3.16, 3.20) [N, N m].
    quality_contacts (T, 2): Q_i (3.22); quality (T,): Q (7.1) with f = F_ob.
    slip (T, 2): Q_i >= 1 (or the grasp lost); grasp_lost (T,): no grip force (gap >= the object's width).
    regions: SlipRegion tuple. wrench (T, 6): total contact wrench w (3.11)
    at the CoM, world-aligned. motion: ObjectMotion; T_wc (T, 2, 4, 4)
    contact frames; mode: 'direct' or 'reference'.
    """

    t: np.ndarray
    lam: np.ndarray
    grip_force: np.ndarray
    normal_force: np.ndarray
    tangential_force: np.ndarray
    torsion: np.ndarray
    f_t_max: np.ndarray
    m_n_max: np.ndarray
    quality_contacts: np.ndarray
    quality: np.ndarray
    slip: np.ndarray
    grasp_lost: np.ndarray
    regions: tuple
    wrench: np.ndarray
    motion: object
    T_wc: np.ndarray
    mode: str


def _check_motion(t, q, qd, qdd, n_joints):
    t = np.asarray(t, dtype=float)
    arrays = [np.asarray(x, dtype=float) for x in (q, qd, qdd)]
    if t.ndim != 1 or t.size < 1:
        raise ValueError(f't.shape={t.shape}; expected (T,) with T >= 1')
    for name, x in zip(('q', 'qd', 'qdd'), arrays):
        if x.shape != (t.size, n_joints):
            raise ValueError(f'{name}.shape={x.shape}; expected (T, {n_joints}) = ({t.size}, {n_joints})')
        if not np.all(np.isfinite(x)):
            raise ValueError(f'{name} has non-finite values at sample {int(np.argmin(np.isfinite(x).all(1)))}')
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise ValueError('t must be finite and strictly increasing')
    return (t, *arrays)


def contact_wrenches(arm, p_wo, wrench, solver='exact'):
    """Lambda (T, 8) from QP (3.15) with the exact solver or OSQP.

    arm: ArmMotion; p_wo (T, 3) object CoM; wrench (T, 6) total contact wrench w.
    """
    if solver == 'exact':
        return exact_two_soft_contact_wrenches(arm.rows, p_wo, wrench)
    if solver == 'osqp':
        G = np.swapaxes(grasp_matrix_transpose(arm.rows, p_wo), -1, -2)
        return OsqpContactWrenches(G.shape[-1]).solve_all(G, wrench)
    raise ValueError(f"solver={solver!r}; expected 'exact' or 'osqp'")


def friction_state(t, lam, gap, params, measured_grip=None):
    """Grip force, friction limits, Q_i, Q and slip for local wrenches lam (T, 2, 4) at gaps (T,) [m].

    measured_grip (T,) [N]: the grip readings of source 'measured' (see :func:`analyze`).
    """
    return friction_fields(t, contact_friction(np.ascontiguousarray(lam, dtype=float),
                                               np.ascontiguousarray(gap, dtype=float),
                                               grip_readings(measured_grip, len(t)),
                                               *contact_friction_constants(params)))


def grip_readings(measured_grip, samples):
    """The measured grip (T,) [N] as the compiled model takes it: NaN (the set force) where None."""
    if measured_grip is None:
        return np.full(samples, np.nan)
    readings = np.ascontiguousarray(measured_grip, dtype=float).reshape(-1)
    if readings.shape != (samples,):
        raise ValueError(f'measured_grip has {readings.size} values; expected {samples}, one per sample')
    if np.any(np.isinf(readings)) or np.any(readings < 0.0):
        raise ValueError('measured_grip must be finite and >= 0 N (NaN: no reading)')
    return readings


def object_constants(params):
    """(mass, CoM offset, inertia_constants) of Params' object: what the compiled dynamics take."""
    obj = params.object
    return float(obj.mass), tuple(float(v) for v in obj.com_offset), inertia_constants(obj)


def friction_fields(t, friction):
    """The GraspResult fields of contact_friction's answer, with slip (Q_i >= 1) and its regions."""
    grip, normal, tangential, torsion, f_t_max, m_n_max, quality_contacts, quality, grasp_lost = friction
    slip = quality_contacts >= 1.0
    return dict(grip_force=grip, normal_force=normal, tangential_force=tangential, torsion=torsion,
                f_t_max=f_t_max, m_n_max=m_n_max, quality_contacts=quality_contacts,
                quality=quality, slip=slip, grasp_lost=grasp_lost,
                regions=slip_regions(t, slip, quality_contacts))


def analyze(t, q, qd, qdd, params, mode=None, solver=None, measured_grip=None):
    """Run the grasp model over a motion.

    t (T,) [s] strictly increasing; q, qd, qdd (T, n): six arm joints [rad,
    rad/s, rad/s^2] and the finger gap q_7 [m, m/s, m/s^2]; params: Params.
    mode: 'direct' or 'reference' (default params.simulation.mode);
    solver: 'exact' or 'osqp' (default params.simulation.wrench_solver);
    measured_grip (T,) [N]: the grip force read at each sample, for
    gripper.grip_force.source 'measured' (NaN: no fresh reading, the set
    force stands in); the other sources ignore it.
    Returns GraspResult.
    """
    mode = params.simulation.mode if mode is None else mode
    solver = params.simulation.wrench_solver if solver is None else solver
    if mode not in MODES:
        raise ValueError(f"mode={mode!r}; expected 'direct' or 'reference'")
    t, q, qd, qdd = _check_motion(t, q, qd, qdd, robot_model(params.robot, params.gripper).n_joints)
    readings = grip_readings(measured_grip, t.size)
    if mode == 'direct':
        return direct_result(t, q, qd, qdd, params, solver, readings)
    arm = arm_motion(q, qd, qdd, params.robot, params.gripper)
    motion = ReferenceMotion(params).run(t, q, qd, qdd, arm=arm)
    return result_from_motion(t, q[:, -1], arm, motion, params, mode, solver, readings)


def analyze_sample(q, qd, qdd, params, t=0.0, solver=None, measured_grip=math.nan):
    """The grasp model in direct mode for one joint sample, the live monitor's path.

    q, qd, qdd (n,): the joint vector [rad, m] and its rates (n =
    robot_model(params.robot, params.gripper).n_joints: the arm joints, then
    the finger gap); t [s]: the time it describes; measured_grip [N]: the
    grip force read then (source 'measured'; NaN: none). Returns GraspResult
    with T = 1, the same numbers as analyze() on that sample.
    """
    n_joints = robot_model(params.robot, params.gripper).n_joints
    arrays = []
    for name, x in (('q', q), ('qd', qd), ('qdd', qdd)):
        x = np.asarray(x, dtype=float).reshape(1, -1)
        if x.shape[1] != n_joints:
            raise ValueError(f'{name} has {x.shape[1]} values; expected {n_joints}')
        arrays.append(x)
    if not np.isfinite(arrays).all():
        raise ValueError('q, qd, qdd must be finite')
    solver = params.simulation.wrench_solver if solver is None else solver
    return direct_result(np.array([float(t)]), *arrays, params, solver, grip_readings([measured_grip], 1))


def direct_result(t, q, qd, qdd, params, solver='exact', measured_grip=None):
    """Direct mode over checked samples t (T,), q, qd, qdd (T, n): GraspResult.

    With the exact solver the whole chain runs as one compiled call
    (:func:`direct_exact`); with OSQP it goes step by step. measured_grip:
    (T,) [N] as in :func:`analyze`.
    """
    readings = grip_readings(measured_grip, len(t))
    if solver != 'exact':
        arm = arm_motion(q, qd, qdd, params.robot, params.gripper)
        motion = direct_motion(arm, params.object.com_offset)
        return result_from_motion(t, q[:, -1], arm, motion, params, 'direct', solver, readings)
    chain, S, s0 = robot_model(params.robot, params.gripper).kinematics
    answer = direct_exact(chain, S, s0, q, qd, qdd, readings, *object_constants(params),
                          np.asarray(params.robot.gravity, dtype=float), *contact_friction_constants(params))
    T_wc, p_wo, R_wo, nu, nu_dot, wrench, lam, friction = answer
    lam = checked_wrenches(lam, wrench).reshape(len(t), 2, 4)
    motion = ObjectMotion(p_wo=p_wo, R_wo=R_wo, nu=nu, nu_dot=nu_dot, pose_drift=np.zeros(len(t)))
    return GraspResult(t=t, lam=lam, wrench=wrench, motion=motion, T_wc=T_wc, mode='direct',
                       **friction_fields(t, friction))


@compiled
def direct_exact(chain, S, s0, q, qd, qdd, measured, mass, com_offset, inertia, gravity, source, width, force_poly,
                 force, mu, c, gamma, kappa, limit):
    """Direct mode with the exact solver, compiled end to end (3.9, 3.12, 3.11, 3.15, then contact_friction).

    The same compiled steps, in the same order, as arm_motion, direct_motion
    and result_from_motion, without a return to Python between them; measured
    (T,) the grip readings [N], then object_constants, gravity and
    contact_friction_constants. Why a second composition: the live monitor
    answers one sample at a time, and each of those six calls from Python
    pays numba's dispatch on its arguments, which for one sample weighs
    against the little arithmetic it does; the Python chain stays for what
    cannot be compiled (OSQP) or carries state from sample to sample
    (reference mode's RK4). test/test_direct_paths.py holds the two equal on
    every robot of the tests. Returns T_wc, p_wo, R_wo, nu, nu_dot, wrench w,
    lambda (T, 8) and contact_friction's answer.
    """
    T_wc, twist, rate = chain_motion(chain, *pinocchio_states(S, s0, q, qd, qdd))
    rows = pack_arm(T_wc, twist, rate)
    p_wo, R_wo, nu, nu_dot = direct_run(rows, com_offset)
    gap = q[:, -1].copy()
    wrench = object_wrenches(R_wo, nu, nu_dot, gap, inertia, mass, gravity)
    lam = exact_all(rows, p_wo, wrench)
    friction = contact_friction(lam.reshape(-1, 2, 4), gap, measured, source, width, force_poly, force, mu, c, gamma,
                                kappa, limit)
    return T_wc, p_wo, R_wo, nu, nu_dot, wrench, lam, friction


@lru_cache(maxsize=8)
def warm_up(params, modes=MODES):
    """Run the model and the grip advice once on still samples, so their compiled code is loaded in advance.

    The first call of each compiled function loads it from the cache (or
    compiles it, the first time after an install): about 1 s that a live
    monitor should spend at start-up, not on its first joint sample. Once
    per process and parameters: the loaded code stays.
    """
    n = robot_model(params.robot, params.gripper).n_joints
    q = np.zeros((2, n))
    q[:, -1] = 0.5 * params.object.width_m
    zero = np.zeros_like(q)
    # analyze_sample and analyze share direct mode's compiled call (direct_result): one run per mode loads it all.
    for mode in modes:
        still = analyze(np.array([0.0, params.simulation.step]), q, zero, zero, params, mode=mode)
    grip_advice(still.lam[0], params, WARM_UP_TARGET)


def result_from_motion(t, gap, arm, motion, params, mode, solver='exact', measured_grip=None):
    """Wrenches (3.11, 3.15), friction and slip for an arm and object motion already computed.

    gap (T,) finger gap [m]; arm: ArmMotion; motion: ObjectMotion;
    measured_grip (T,) [N] as in :func:`analyze`.
    """
    n = len(t)
    mass, _, inertia = object_constants(params)
    wrench = object_wrenches(motion.R_wo, motion.nu, motion.nu_dot, np.ascontiguousarray(gap, dtype=float), inertia,
                             mass, np.asarray(params.robot.gravity, dtype=float))
    lam = contact_wrenches(arm, motion.p_wo, wrench, solver).reshape(n, 2, 4)
    return GraspResult(t=t, lam=lam, wrench=wrench, motion=motion, T_wc=arm.T_wc, mode=mode,
                       **friction_state(t, lam, gap, params, measured_grip))
