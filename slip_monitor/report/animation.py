"""Animation of an analysed log, as the thesis's Animate script (3.8.5, Figure 3.6).

The fingers, the ball (the ellipsoid of (3.25), compressed along the closing
axis) and at each contact its friction ellipsoid, scaled by the normal
force: semi-axes s f_t,max along the two tangents and s m_n,max / a along the
normal, where a is the contact radius (3.18), so that torsion is drawn as the
force at the patch's rim. A dot marks the contact's load (f_y, f_z, tau_x / a)
in the same scale: inside the ellipsoid the contact holds, and the ellipsoid
turns red while Q_i >= 1. The view follows the ball.

GIF through matplotlib's Pillow writer; MP4 when ffmpeg is installed. The
frames are drawn on the package's off-screen figures (slip_monitor.report.plots).
"""

import math
import sys
from pathlib import Path

import numpy as np
from tqdm import tqdm

from slip_monitor.model.friction import contact_radius
from slip_monitor.report.plots import DPI, new_figure, size_in

# Drawing scale of the friction ellipsoids and loads [m per N]: 13 mm for the
# thesis's 1.33 N friction limit at q7 = 45.70 mm.
ELLIPSOID_SCALE = 0.01
# Finger plates as drawn, not the PG 70's: half width across the finger and
# extent along the approach direction from the contact [m]; a bar joins the
# plates' bases as the gripper's palm.
FINGER_HALF_WIDTH = 0.012
FINGER_REACH = (-0.045, 0.015)
# Half the edge of the view cube around the ball [m].
VIEW_HALF_WIDTH = 0.06
# Mesh resolution of the drawn ellipsoids (meridians, parallels).
MESH = (16, 9)
SUFFIXES = ('.gif', '.mp4')


def _ellipsoid_mesh(center, R, semi_axes):
    """Wireframe grid (3, n_u, n_v) of an ellipsoid with body axes R (3, 3) and semi-axes (3,)."""
    u = np.linspace(0.0, 2.0 * np.pi, MESH[0])
    v = np.linspace(0.0, np.pi, MESH[1])
    unit = np.stack([np.outer(np.cos(u), np.sin(v)), np.outer(np.sin(u), np.sin(v)),
                     np.outer(np.ones_like(u), np.cos(v))])
    return center[:, None, None] + np.einsum('ij,jkl->ikl', R * np.asarray(semi_axes)[None, :], unit)


def frame_times(t, fps, speed=1.0, start=None, duration=None):
    """Sample times [s] of the frames: ``speed`` seconds of log per second of video, from start for duration."""
    if not (fps > 0 and math.isfinite(fps)):
        raise ValueError(f'fps={fps!r}; expected > 0')
    if not (speed > 0 and math.isfinite(speed)):
        raise ValueError(f'speed={speed!r}; expected > 0')
    start = t[0] if start is None else start
    end = t[-1] if duration is None else start + duration
    if not (t[0] <= start < t[-1]) or end <= start:
        raise ValueError(f'start={start!r}, duration={duration!r}; the log covers {t[0]:.3f} to {t[-1]:.3f} s')
    end = min(end, t[-1])
    n = int(math.floor((end - start) * fps / speed + 1e-9)) + 1
    return start + np.arange(n) * speed / fps


def animate_analysis(analysis, path, params, fps=20.0, speed=1.0, start=None, duration=None, size_px=(640, 480)):
    """Write an animation of LogAnalysis ``analysis`` to path (.gif or .mp4); returns the path.

    start, duration: log seconds shown (default: all); size_px: (width, height).
    """
    from matplotlib import animation

    path = Path(path)
    if path.suffix not in SUFFIXES:
        raise ValueError(f'{path}: unknown animation format {path.suffix!r}; expected {" or ".join(SUFFIXES)}')
    if path.suffix == '.mp4' and not animation.writers.is_available('ffmpeg'):
        raise ValueError(f'{path}: MP4 needs ffmpeg, which is not installed; write a .gif instead')
    width, height = size_px
    if width < 16 or height < 16:
        raise ValueError(f'size={width}x{height}; expected at least 16x16 pixels')
    result = analysis.result
    times = frame_times(result.t, fps, speed, start, duration)
    index = np.clip(np.searchsorted(result.t, times), 0, result.t.size - 1)
    radius = contact_radius(result.normal_force, params.friction.contact_radius_c,
                            params.friction.contact_radius_gamma)
    ball_semi = params.object.diameter / 2.0

    fig = new_figure(size_in(size_px))
    ax = fig.add_subplot(projection='3d')

    def draw(frame):
        k = index[frame]
        ax.cla()
        center = result.motion.p_wo[k]
        gap = analysis.fit(np.array([result.t[k]]))[0][0, -1]
        ax.plot_wireframe(*_ellipsoid_mesh(center, result.motion.R_wo[k], (ball_semi, gap / 2.0, ball_semi)),
                          color='tab:orange', lw=0.4)
        bases = []
        for i in range(2):
            T = result.T_wc[k, i]
            c, x, y, z = T[:3, 3], T[:3, 0], T[:3, 1], T[:3, 2]
            corners = [c + y * sy * FINGER_HALF_WIDTH + z * FINGER_REACH[j] for sy, j in
                       ((-1, 0), (1, 0), (1, 1), (-1, 1), (-1, 0))]
            ax.plot(*np.array(corners).T, color='dimgray', lw=2.0)
            bases.append(c + z * FINGER_REACH[0])
            a = max(radius[k, i], np.finfo(float).tiny)
            semi = ELLIPSOID_SCALE * np.array([result.m_n_max[k, i] / a, result.f_t_max[k, i], result.f_t_max[k, i]])
            colour = 'tab:red' if result.slip[k, i] else 'black'
            ax.plot_wireframe(*_ellipsoid_mesh(c, T[:3, :3], np.maximum(semi, 1e-6)), color=colour, lw=0.5)
            f_y, f_z, tau_x = result.lam[k, i, 1:]
            load = c + ELLIPSOID_SCALE * (y * f_y + z * f_z + x * tau_x / a)
            ax.plot(*np.stack([c, load]).T, color=colour, lw=1.0)
            ax.scatter(*load, color=colour, s=8)
        ax.plot(*np.array(bases).T, color='dimgray', lw=3.0)
        for axis, lo in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), center):
            axis(lo - VIEW_HALF_WIDTH, lo + VIEW_HALF_WIDTH)
        ax.set_box_aspect((1, 1, 1))
        ax.tick_params(labelsize='x-small')
        ax.set_xlabel('x [m]')
        ax.set_ylabel('y [m]')
        ax.set_zlabel('z [m]')
        q1, q2 = result.quality_contacts[k]
        ax.set_title(f'{analysis.experiment or path.stem}  t = {result.t[k] - analysis.motion_start:6.3f} s  '
                     f'Q1 = {q1:.2f}  Q2 = {q2:.2f}', fontsize='small')

    movie = animation.FuncAnimation(fig, draw, frames=times.size)
    writer = animation.PillowWriter(fps=fps) if path.suffix == '.gif' else animation.FFMpegWriter(fps=fps)
    with tqdm(total=times.size, desc='animate', unit='frame', delay=2.0, disable=None, file=sys.stderr) as bar:
        movie.save(path, writer=writer, dpi=DPI, progress_callback=lambda *_: bar.update(1))
    return path
