"""Plot of a plan's check: max Q_i over time for the plan, its uniform scaling and its retiming."""

import numpy as np

from slip_monitor.planning.check import check_motion
from slip_monitor.planning.retime import scaled

PLOT_SIZE_PX = (1100, 500)
PLOT_DPI = 100


def plot_assessment(assessment, params, path, title=''):
    """PNG: max(Q_1, Q_2) against time for the plan, the plan k times slower, and the retimed plan.

    The horizontal lines are the target and Q_i = 1 (slip).
    """
    import matplotlib
    matplotlib.use('Agg')
    from matplotlib import pyplot as plt

    check = assessment.check
    fig = plt.figure(figsize=(PLOT_SIZE_PX[0] / PLOT_DPI, PLOT_SIZE_PX[1] / PLOT_DPI), dpi=PLOT_DPI)
    ax = fig.add_subplot()
    ax.plot(check.t, np.max(check.quality_contacts, axis=1), color='black', lw=1.0, label='plan')
    scaling = assessment.scaling
    if scaling is not None and scaling.feasible and scaling.k > 1.0:
        slow = check_motion(scaled(check.motion, scaling.k), params, check.target)
        ax.plot(slow.t, np.max(slow.quality_contacts, axis=1), color='tab:blue', lw=1.0,
                label=f'uniformly scaled, k = {scaling.k:.3g}')
    retiming = assessment.retiming
    if retiming is not None and retiming.plan is not None:
        ax.plot(retiming.check.t, np.max(retiming.check.quality_contacts, axis=1), color='tab:green', lw=1.0,
                label=f'retimed (toppra), {retiming.duration:.3f} s')
    ax.axhline(check.target, color='tab:orange', ls='--', lw=1.0, label=f'target {check.target:g}')
    ax.axhline(1.0, color='tab:red', ls=':', lw=1.0, label='slip (Q_i = 1)')
    ax.set_xlabel('time from the plan\'s start [s]')
    ax.set_ylabel('max(Q_1, Q_2)')
    ax.set_title(title or 'Q_i over the plan')
    ax.legend(loc='upper right')
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
