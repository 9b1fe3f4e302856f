"""The grasp as a toppra second-order linear constraint: every Q_i <= target along a path.

Along a path q(s) the joints move with q_d = q' s_d and q_dd = q' s_dd +
q'' s_d^2, so the object's twist rate and the wrench on it (3.11) are
affine in (u, x) = (s_dd, s_d^2), gravity being the constant part. The
QP (3.15) answer is the min-norm lambda* = G^+ w (linear in w) plus a
squeeze along the null space of G that lifts a negative normal to zero.
For the gripper's two opposed soft contacts that squeeze adds the same
amount to both normals and nothing else, so the tangential forces, the
torsions and d = (lambda_1,fx - lambda_2,fx) / 2 stay linear in w, and
the normals are N_1 = F_ob + 2 max(d, 0), N_2 = F_ob + 2 max(-d, 0): a
normal bound is active whenever the object pushes on one finger. Both
N_i >= F_ob always; on either side of d = 0 the active bound is fixed and
N_i is affine. :func:`path_wrench_coefficients` reads the affine pieces
off three runs of the model (``analyze``, direct mode) per grid point.

Q_i <= target is the ellipse (f_t / (r mu N))^2 + (m_n / (r m_max(N)))^2
<= 1, r = sqrt(target), m_max = K N^(1 + gamma) (3.16-3.22). It is
replaced by an inscribed polygon, so the constraint is safe, never loose:
an M-gon in the (f_t, m_n) plane with vertices on both axes (pure force
and pure torsion are exact) and, since f_t = |(f_y, f_z)|, a P-gon of the
tangential force with vertices on the contact's y and z axes. The torsion
limit's N^gamma is bounded below by F_ob^gamma (N_i >= F_ob), which keeps
the rows linear. Rows per contact: M / 2 facets x P directions.
"""

import numpy as np
from toppra.constraint import DiscretizationType, LinearConstraint

from slip_monitor.model import analyze

# Columns of the constraint's v: (f_y, f_z, tau_x) of contact 1, of contact 2, then d.
V_COLUMNS = ('f_y_1', 'f_z_1', 'tau_1', 'f_y_2', 'f_z_2', 'tau_2', 'd')
N_V = len(V_COLUMNS)
D_COLUMN = N_V - 1
# Branch of each grid point: the sign of d assumed there, 0 = neither (N_i >= F_ob only).
BRANCH_NONE, BRANCH_PUSH_1, BRANCH_PUSH_2 = 0, 1, -1


def _v(result):
    lam = result.lam
    return np.column_stack([lam[:, 0, 1], lam[:, 0, 2], lam[:, 0, 3], lam[:, 1, 1], lam[:, 1, 2], lam[:, 1, 3],
                            0.5 * (lam[:, 0, 0] - lam[:, 1, 0])])


def path_wrench_coefficients(q, dq, ddq, params):
    """Affine pieces of v (see V_COLUMNS) along a path: v = a u + b x + c, u = s_dd, x = s_d^2.

    q, dq, ddq (S, 7): model joints q(s), q'(s), q''(s) at S grid points.
    Returns a, b, c (S, 7), grip F_ob (S,) [N] and the torsion scale K
    of m_n,max = K N^(1 + gamma) [N m / N^(1 + gamma)].
    Raises ValueError where the gap gives no squeeze (F_ob = 0).
    """
    index = np.arange(q.shape[0], dtype=float)
    zero = np.zeros_like(q)
    static = analyze(index, q, zero, zero, params, mode='direct')
    grip = static.grip_force
    if np.any(grip <= 0.0):
        k = int(np.argmax(grip <= 0.0))
        raise ValueError(f'finger gap {q[k, -1]:.4g} m squeezes nothing (d_e = {params.object.diameter:g} m): '
                         'no retiming holds a grasp that is lost')
    c = _v(static)
    a = _v(analyze(index, q, zero, dq, params, mode='direct')) - c
    b = _v(analyze(index, q, dq, ddq, params, mode='direct')) - c
    normal = static.normal_force.ravel()
    k = int(np.argmax(normal))
    scale = float(static.m_n_max.ravel()[k] / normal[k] ** (1.0 + params.friction.contact_radius_gamma))
    return a, b, c, grip, scale


def polygon_rows(sides):
    """Facet normals of the inscribed polygons: (M/2, 2) ellipse facets (cos, sin), (P, 2) force directions.

    sides: M = P, a multiple of 4 so that both polygons have vertices on the axes.
    """
    if sides < 8 or sides % 4:
        raise ValueError(f'polygon sides={sides!r}; expected a multiple of 4, >= 8')
    angles = (2 * np.arange(sides) + 1) * np.pi / sides
    facets = np.column_stack([np.cos(angles), np.sin(angles)])
    return facets[facets[:, 0] > 0], facets


def grasp_rows(grip, scale, params, target, sides, branch):
    """F (S, k, 7) and g (S, k) of F v <= g: every Q_i <= target, inscribed polygons (module doc).

    grip (S,) F_ob [N]; scale K; branch (S,) BRANCH_* per grid point: the
    sign of d assumed there (its own row keeps d on that side).
    """
    ellipse, directions = polygon_rows(sides)
    r = np.sqrt(target)
    mu, gamma = params.friction.mu, params.friction.contact_radius_gamma
    inner = np.cos(np.pi / sides)  # an inscribed regular polygon's facets lie this far in, on the unit circle
    S = grip.size
    rows_per_contact = ellipse.shape[0] * directions.shape[0]
    F = np.zeros((S, 2 * rows_per_contact + 1, N_V))
    g = np.zeros((S, 2 * rows_per_contact + 1))
    force = (ellipse[:, 0, None, None] * directions[None, :, :] / (inner * r * mu)).reshape(-1, 2)
    torsion = np.repeat(ellipse[:, 1], directions.shape[0])
    for i in range(2):
        rows = slice(i * rows_per_contact, (i + 1) * rows_per_contact)
        F[:, rows, 3 * i:3 * i + 2] = force
        F[:, rows, 3 * i + 2] = torsion[None, :] / (r * scale * grip[:, None] ** gamma)
        # N_i = F_ob + 2 d on contact 1's push side, F_ob - 2 d on contact 2's.
        pushes = branch == (BRANCH_PUSH_1 if i == 0 else BRANCH_PUSH_2)
        F[:, rows, D_COLUMN] = np.where(pushes, -inner * 2.0 * (1 if i == 0 else -1), 0.0)[:, None]
        g[:, rows] = inner * grip[:, None]
    F[:, -1, D_COLUMN] = -branch
    return F, g


class GraspConstraint(LinearConstraint):
    """toppra constraint: both Q_i <= target at every grid point (interpolation scheme).

    to_model: (path values (S, n), derivative 0 | 1 | 2) -> model joints
    (S, 7); branch: None (N_i >= F_ob everywhere) or (S,) BRANCH_* on the
    grid toppra will use. After compute_constraint_params, ``coefficients``
    holds (a, b, c) for branch selection.
    """

    def __init__(self, to_model, params, target, sides=16, branch=None):
        super().__init__()
        self.to_model, self.params, self.target, self.sides, self.branch = to_model, params, target, sides, branch
        self.coefficients = None
        self.set_discretization_type(DiscretizationType.Interpolation)

    def compute_constraint_params(self, path, gridpoints, *args, **kwargs):
        q, dq, ddq = (self.to_model(path(gridpoints, k), k) for k in range(3))
        a, b, c, grip, scale = path_wrench_coefficients(q, dq, ddq, self.params)
        self.coefficients = (a, b, c)
        branch = np.zeros(gridpoints.size) if self.branch is None else self.branch
        F, g = grasp_rows(grip, scale, self.params, self.target, self.sides, branch)
        return a, b, c, F, g, None, None

