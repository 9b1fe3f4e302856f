"""The MuJoCo cell: a palm carried along the arm's grasp frame, two force-driven pads, the held object.

The arm itself is kinematic: its commanded joints give, through the model's
forward kinematics, the grasp frame (the model's grasp_pose: origin at the
midpoint of the contacts, y the closing axis, z the approach, x = y x z),
which the palm, a free body, follows with inverse-dynamics feed-forward on
the commanded pose's second difference plus a PD on the pose error. (A
mocap weld would move the palm exactly but reports zero velocity at the
contacts, so friction would not see the motion.)

Palm frame = grasp frame: pad 1 sits on +y (contact 1, whose normal points
along -y into the object), pad 2 on -y. The object is a free body whose
frame starts on the palm's; its centre of mass sits at the parameter file's
object.com_offset (MJCF ``ipos``) with the full inertia tensor about it
(``fullinertia``, the model's object inertia in the grasp frame).

The contacts. Each pad touches the object at one point, a sphere about the
object frame's origin against the pad's face, with MuJoCo's soft-finger
contact: elliptic cones, condim 4 (two tangential forces and the torsion
about the normal, the ellipsoid of 3.22), mu from the parameter file and a
torsional coefficient m_n,max / N = kappa_k mu a (3.18, 3.20), a the patch
radius of the pad model at the pads' force (friction.patch: a = c N^gamma,
or the fixed pad radius). A box's or a bottle's flat face is not modelled
as a face: its pressure patch is the pad's, which is what the soft-finger
model describes, and a face's edge contacts would add torsion the model
does not have.

The grip force. MuJoCo's contact law is neither F_ob(dd) (4.3) nor a
force setting, so each pad is a slide joint pushed by a force actuator; the
contact only has to hold. Position-controlled (grip_force.source
polynomial, the soft ball): the actuators push with F_ob(q7), q7 the
gripper's gap, and the ball's collision radius follows q7 / 2 + F_ob(q7) / k,
k the contact's static stiffness measured once at start-up, so the pads
settle at the gap q7. Force-controlled (source constant or measured): the
actuators push with the commanded force (grip_force.force at the start,
then each command's), the object is rigid and its collision radius is
half its width + F / k - cell.pad_compliance F, so the pads settle
2 cell.pad_compliance F inside its width, where rubber pads would; the gap
q7 is where they are. Squeeze-axis loads: an equality constraint keeps
the two pad joints equal, as a centring gripper's linkage does, so a load L
along the closing axis adds +L/2 to one pad's normal force and takes L/2
from the other's: the minimum-norm split of the model's QP (3.15) while
both normals stay positive.
"""

from dataclasses import dataclass
import math

import mujoco
import numpy as np

from slip_monitor.control.grip import narrowest_gap
from slip_monitor.model.dynamics import object_inertia
from slip_monitor.model.friction import contact_radius, friction_constants, object_force
from slip_monitor.model.params import object_width

PADS = ('pad_1', 'pad_2')
CLOSING_SIGN = (1.0, -1.0)   # pad 1 on +y of the palm (grasp) frame, pad 2 on -y


def _vector(values):
    return ' '.join(repr(float(v)) for v in values)


def object_inertial(params, gap):
    """The object's MJCF <inertial>: mass, centre of mass (grasp frame) and the full tensor about it at gap [m]."""
    obj = params.object
    tensor = object_inertia(obj, gap)
    full = (tensor[0, 0], tensor[1, 1], tensor[2, 2], tensor[0, 1], tensor[0, 2], tensor[1, 2])
    return f'<inertial pos="{_vector(obj.com_offset)}" mass="{obj.mass!r}" fullinertia="{_vector(full)}"/>'


def cell_xml(params, settings, palm_pose, gap, radius):
    """MJCF of the cell with the palm at palm_pose (4, 4), the pads at gap q7 [m], the contact sphere's radius [m]."""
    s = settings
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, palm_pose[:3, :3].flatten())
    stroke = 0.5 * (s.max_gap - s.min_gap)
    pads = ''
    for name, sign in zip(PADS, CLOSING_SIGN):
        pads += f'''
      <body name="{name}">
        <joint name="{name}" type="slide" axis="0 {-sign} 0" range="0 {stroke}" limited="true"/>
        <geom name="{name}" type="box" size="{s.pad_half_size} {s.pad_half_thickness} {s.pad_half_size}"
              pos="0 {sign * (0.5 * s.max_gap + s.pad_half_thickness)} 0" mass="{s.pad_mass}"
              contype="0" conaffinity="0"/>
      </body>'''
    contact = f'solref="{s.contact_timeconst} {s.contact_dampratio}" ' \
              f'solimp="{s.contact_impedance} {s.contact_impedance} 0.001 0.5 2"'
    pairs = ''.join(f'\n    <pair geom1="object" geom2="{name}" condim="4" friction="{params.friction.mu} '
                    f'{params.friction.mu} 0 0 0" {contact}/>' for name in PADS)
    motors = ''.join(f'\n    <motor name="{name}" joint="{name}" gear="1"/>' for name in PADS)
    g = params.robot.gravity
    where = f'pos="{_vector(palm_pose[:3, 3])}" quat="{_vector(quat)}"'
    return f'''<mujoco model="slip_cell">
  <option timestep="{s.timestep}" gravity="{g[0]} {g[1]} {g[2]}" cone="elliptic" impratio="{s.impratio}"
          noslip_iterations="{s.noslip_iterations}" noslip_tolerance="{s.noslip_tolerance}"/>
  <worldbody>
    <body name="palm" {where}>
      <freejoint name="palm"/>
      <inertial pos="0 0 0" mass="{s.palm_mass}" diaginertia="{s.palm_inertia} {s.palm_inertia} {s.palm_inertia}"/>
      {pads}
    </body>
    <body name="object" {where}>
      <freejoint name="object"/>
      {object_inertial(params, gap)}
      <geom name="object" type="sphere" size="{radius!r}" contype="0" conaffinity="0" mass="0"/>
    </body>
  </worldbody>
  <equality>
    <joint joint1="pad_1" joint2="pad_2" polycoef="0 1 0 0 0" solref="{4 * s.timestep} 1"/>
  </equality>
  <contact>{pairs}
  </contact>
  <actuator>{motors}
  </actuator>
</mujoco>'''


@dataclass(frozen=True)
class Truth:
    """Ground truth at one instant, relative to the fingers (the palm frame) since the grasp settled.

    displacement (3,): the object frame's origin (the grasp centre it was
    held at) [m] in the palm frame (y = closing axis); slip_distance: its
    part across the closing axis [m]; rotation: angle of the object's turn
    relative to the palm [rad]; slip_speed (2,): slip speed at each contact
    [m/s] (sliding plus the spin about the normal times the contact
    radius); sliding: either exceeds cell.slide_speed. Cell.first_slide
    dates the first slide from the last step at or below cell.onset_speed
    before it.
    """

    t: float
    displacement: np.ndarray
    slip_distance: float
    rotation: float
    slip_speed: np.ndarray
    sliding: bool


def _cross(a, b):
    """Cross product a x b of two 3-vectors, without the per-call overhead of np.cross."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _rotvec(R):
    """Rotation vector of R (3, 3) [rad]."""
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(R).flatten())
    vel = np.zeros(3)
    mujoco.mju_quat2Vel(vel, quat, 1.0)
    return vel


class Cell:
    """The cell, stepped one physics step at a time.

    params: the model's Params (robot gravity, gripper and its grip force
    source, object, friction); settings: CellSettings; palm_pose (4, 4):
    the commanded grasp frame at the start; gap: the gripper's finger gap
    q7 [m] at the start (position-controlled: it closes on the ball there;
    force-controlled: the pads close on the object with
    gripper.grip_force.force). The cell settles for settings.settle_time
    with the palm held, then t = 0 and ground truth start.
    """

    def __init__(self, params, settings, palm_pose, gap):
        self.params, self.settings = params, settings
        self.force_controlled = params.gripper.grip_force.force_controlled
        self._force_limit = settings.gripper_force
        self._force = min(float(params.gripper.grip_force.force), settings.gripper_force)
        self.width = object_width(params.object)
        if self.force_controlled and not settings.min_gap < self.width < settings.max_gap:
            raise ValueError(f'object width {self.width!r} m; expected cell.min_gap={settings.min_gap!r} < width < '
                             f'cell.max_gap={settings.max_gap!r}')
        self.closest_gap = self._closest_gap()
        self.gap = self.width if self.force_controlled else float(np.clip(gap, self.closest_gap, settings.max_gap))
        self.gap_target = self.gap
        palm_pose = np.asarray(palm_pose, dtype=float)
        self._stiffness = np.inf
        self._build(palm_pose)
        self._stiffness = self._measure_stiffness(palm_pose)
        self._build(palm_pose)
        self._settle(palm_pose)

    # --- construction -----------------------------------------------------------------------------------
    def _closest_gap(self):
        """Smallest gap the gripper reaches: cell.min_gap, or where F_ob meets the force limit."""
        if self.force_controlled:
            return self.settings.min_gap
        obj = self.params.object
        return narrowest_gap(lambda gap: float(object_force(gap, obj.diameter, obj.force_poly)),
                             self.settings.min_gap, self.settings.max_gap, self._force_limit)

    def _unloaded_gap(self):
        """Gap [m] at which the pads touch the object without pressing: the rigid object's width, or q7."""
        return self.width if self.force_controlled else self.gap

    def _build(self, palm_pose):
        xml = cell_xml(self.params, self.settings, palm_pose, self.gap, 0.5 * self._unloaded_gap())
        self.model = mujoco.MjModel.from_xml_string(xml)
        self.data = mujoco.MjData(self.model)
        m = self.model
        self._palm = m.body('palm').id
        self._object = m.body('object').id
        self._object_geom = m.geom('object').id
        self._pad_geoms = [m.geom(name).id for name in PADS]
        self._pad_joints = [m.joint(name).qposadr[0] for name in PADS]
        self._pairs = list(range(m.npair))
        self._palm_dof = int(m.joint('palm').dofadr[0])
        self._object_dof = int(m.joint('object').dofadr[0])
        self._object_mass = self.params.object.mass
        self._com = np.asarray(self.params.object.com_offset, dtype=float)
        self._mass = float(m.body_subtreemass[self._palm] + self._object_mass)
        self._gravity = np.asarray(self.params.robot.gravity)
        for adr in self._pad_joints:
            self.data.qpos[adr] = 0.5 * (self.settings.max_gap - self.gap)
        self._apply_gripper()
        mujoco.mj_forward(m, self.data)
        self._poses = [palm_pose, palm_pose]
        self._w_cmd = np.zeros(3)
        omega_n = 2.0 * np.pi * self.settings.tracking_frequency
        self._gains = omega_n**2, 2.0 * self.settings.tracking_damping * omega_n
        self.t = -self.settings.settle_time
        self._reference = None
        self.first_slide = None

    def _measure_stiffness(self, palm_pose):
        """Static normal stiffness of one contact [N/m], from the pads' gap after settling on the unloaded radius."""
        self._settle(palm_pose)
        separation = self.pad_gap()
        return self.pad_force() / max(0.5 * (self._unloaded_gap() - separation), np.finfo(float).tiny)

    def _settle(self, palm_pose):
        for _ in range(int(round(self.settings.settle_time / self.settings.timestep))):
            self.step(palm_pose)
        self.t = 0.0
        self._reference = self._relative_pose()
        self.first_slide = None
        self._quiet_at = 0.0
        self.slip_speed, self.sliding = np.zeros(2), False

    # --- gripper ----------------------------------------------------------------------------------------
    def command_gap(self, gap, max_force=None):
        """A gripper command: the gap [m] and the force [N] it carries.

        Position-controlled: the gripper moves to the gap (at
        cell.gripper_speed, within its stroke) and max_force limits its
        force. Force-controlled: the pads push with max_force (None: the
        force they push with now) and stay closed on the object whatever
        the gap. Either way never above cell.gripper_force.
        """
        if self.force_controlled:
            if max_force is not None and min(float(max_force), self.settings.gripper_force) != self._force:
                self._force = min(max(float(max_force), 0.0), self.settings.gripper_force)
                self._apply_gripper()
            return
        self.gap_target = float(gap)
        limit = self.settings.gripper_force if max_force is None else min(float(max_force),
                                                                          self.settings.gripper_force)
        if limit != self._force_limit:
            self._force_limit = limit
            self.closest_gap = self._closest_gap()

    def pad_force(self):
        """Force each pad pushes with now [N]: F_ob(q7) (4.3), or the commanded force."""
        if self.force_controlled:
            return self._force
        obj = self.params.object
        return float(object_force(self.gap, obj.diameter, obj.force_poly))

    def _apply_gripper(self):
        force = self.pad_force()
        self.data.ctrl[:] = force
        # The pad model's patch (a fixed pad is the power law with gamma = 0) at the pads' force.
        mu, c, gamma, kappa, _ = friction_constants(self.params.friction)
        radius = float(contact_radius(force, c, gamma))
        self.model.pair_friction[self._pairs, 2] = kappa * mu * radius
        self._contact_radius = radius
        # The pads settle where the contact's own compliance is cancelled: at q7, or a rigid object's faces
        # cell.pad_compliance * F inside the unloaded pads (once k is known: it is measured on the bare radius).
        measured = math.isfinite(self._stiffness)
        settled = self.settings.pad_compliance * force if self.force_controlled and measured else 0.0
        size = 0.5 * self._unloaded_gap() + force / self._stiffness - settled
        self.model.geom_size[self._object_geom, 0] = size
        self.model.geom_rbound[self._object_geom] = size

    def _move_gripper(self):
        if self.force_controlled:
            return
        s = self.settings
        target = min(max(self.gap_target, self.closest_gap), s.max_gap)
        if target != self.gap:
            self.gap += min(max(target - self.gap, -s.gripper_speed * s.timestep), s.gripper_speed * s.timestep)
            self._apply_gripper()

    def pad_gap(self):
        """Distance between the pad faces [m]."""
        p = self.data.geom_xpos[self._pad_geoms]
        y = self.data.xmat[self._palm].reshape(3, 3)[:, 1]
        return float(np.dot(p[0] - p[1], y)) - 2.0 * self.settings.pad_half_thickness

    # --- palm -------------------------------------------------------------------------------------------
    def palm_pose(self):
        """Actual palm pose (4, 4)."""
        T = np.eye(4)
        T[:3, :3] = self.data.xmat[self._palm].reshape(3, 3)
        T[:3, 3] = self.data.xpos[self._palm]
        return T

    def tracking_error(self):
        """Distance [m] between the palm and the position it was commanded to reach by now."""
        return float(np.linalg.norm(self.data.xpos[self._palm] - self._poses[1][:3, 3]))

    def _drive_palm(self, pose_next):
        """Palm wrench: inverse dynamics of the commanded second difference, plus PD on the pose error.

        With MuJoCo's semi-implicit Euler step, v_k = (p_k - p_{k-1}) / h and
        a_k = (p_{k+1} - 2 p_k + p_{k-1}) / h^2 reproduce the commanded
        samples exactly when the feed-forward is exact. The held object
        counts as a point mass at its centre of mass: its weight and inertial
        force also turn the palm when the centre of mass is off the palm's origin.
        """
        s, h = self.settings, self.settings.timestep
        before, now = self._poses
        R_now = now[:3, :3]
        v_cmd = (now[:3, 3] - before[:3, 3]) / h
        a_cmd = (pose_next[:3, 3] - 2.0 * now[:3, 3] + before[:3, 3]) / h**2
        # Body-frame rates, as MuJoCo's free joint keeps them; this step's w_next is the next one's w_now.
        w_now = self._w_cmd
        w_next = _rotvec(R_now.T @ pose_next[:3, :3]) / h
        self._w_cmd = w_next
        alpha = (w_next - w_now) / h
        kp, kd = self._gains
        p, R = self.data.xpos[self._palm], self.data.xmat[self._palm].reshape(3, 3)
        v, w_body = self._velocity(self._palm_dof)
        force = self._mass * (a_cmd - self._gravity + kp * (now[:3, 3] - p) + kd * (v_cmd - v))
        # The palm's inertia is isotropic, so w x I w vanishes.
        torque_body = s.palm_inertia * (alpha + kp * (R.T @ _rotvec(R_now @ R.T)) + kd * (R.T @ R_now @ w_now - w_body))
        carried = R @ _cross(self._com, R.T @ (self._object_mass * (a_cmd - self._gravity)))
        self.data.xfrc_applied[self._palm, :3] = force
        self.data.xfrc_applied[self._palm, 3:] = R @ torque_body + carried

    # --- stepping ---------------------------------------------------------------------------------------
    def step(self, pose_next):
        """One physics step towards the commanded palm pose at t + h, pose_next (4, 4).

        Tracks sliding and the first slide; the full ground truth is truth().
        """
        self._move_gripper()
        self._drive_palm(np.asarray(pose_next, dtype=float))
        mujoco.mj_step(self.model, self.data)
        if self.force_controlled:
            self.gap = self.pad_gap()
        self._poses = [self._poses[1], np.asarray(pose_next, dtype=float)]
        self.t += self.settings.timestep
        if self._reference is None:
            return
        self.slip_speed = self._slip_speeds()
        fastest = self.slip_speed.max()
        if fastest <= self.settings.onset_speed:
            self._quiet_at = self.t
        self.sliding = bool(fastest > self.settings.slide_speed)
        if self.sliding and self.first_slide is None:
            # Dated from where this slide left the creep level, not from where it crossed slide_speed.
            self.first_slide = self._quiet_at + self.settings.timestep

    def _velocity(self, dof):
        """A free body's linear velocity (world) and angular velocity (body frame), as MuJoCo keeps them."""
        return self.data.qvel[dof:dof + 3], self.data.qvel[dof + 3:dof + 6]

    # --- ground truth -----------------------------------------------------------------------------------
    def _relative_pose(self):
        R_p, p_p = self.data.xmat[self._palm].reshape(3, 3), self.data.xpos[self._palm]
        R_o, p_o = self.data.xmat[self._object].reshape(3, 3), self.data.xpos[self._object]
        return R_p.T @ (p_o - p_p), R_p.T @ R_o

    def _slip_speeds(self):
        """Slip speed at each contact (2,) [m/s].

        The object's point against the pad's, across the normal, plus the
        spin about the normal times the contact radius.
        """
        d = self.data
        R_p, R_o = d.xmat[self._palm].reshape(3, 3), d.xmat[self._object].reshape(3, 3)
        v_p, w_p = self._velocity(self._palm_dof)
        v_o, w_o = self._velocity(self._object_dof)
        w_p, w_o = R_p @ w_p, R_o @ w_o
        normal = R_p[:, 1]
        # Object point minus pad point at c_i = p_o +- (q7 / 2) n: u +- (q7 / 2) (w_o - w_p) x n.
        u = v_o - v_p - _cross(w_p, d.xpos[self._object] - d.xpos[self._palm])
        spin = w_o - w_p
        turning = 0.5 * self.gap * _cross(spin, normal)
        twist = abs(spin @ normal) * self._contact_radius
        speeds = np.empty(2)
        for k, sign in enumerate(CLOSING_SIGN):
            slip = u + sign * turning
            slip -= (slip @ normal) * normal
            speeds[k] = math.sqrt(slip @ slip) + twist
        return speeds

    def truth(self):
        """Ground truth after the last step (Truth)."""
        offset, turn = self._relative_pose()
        offset0, turn0 = self._reference
        displacement = offset - offset0
        return Truth(t=self.t, displacement=displacement, slip_distance=math.hypot(displacement[0], displacement[2]),
                     rotation=float(np.linalg.norm(_rotvec(turn @ turn0.T))), slip_speed=self.slip_speed.copy(),
                     sliding=self.sliding)

    def contact_wrenches(self):
        """Per pad (2, 3): normal force, tangential force [N] and torsion about the normal [N m] on the object.

        Magnitudes, from MuJoCo's contact solution in each contact's frame.
        """
        result = np.zeros((2, 3))
        wrench = np.zeros(6)
        for i in range(self.data.ncon):
            contact = self.data.contact[i]
            pad = [g for g in (contact.geom1, contact.geom2) if g in self._pad_geoms]
            if not pad:
                continue
            mujoco.mj_contactForce(self.model, self.data, i, wrench)
            k = self._pad_geoms.index(pad[0])
            result[k] += (wrench[0], np.hypot(wrench[1], wrench[2]), abs(wrench[3]))
        return result
