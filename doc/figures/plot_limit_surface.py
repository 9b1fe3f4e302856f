"""Plot the friction ellipsoid (3.17) and the exact soft-finger limit curves: doc/figures/limit_surface.png.

Run: .venv/bin/python doc/figures/plot_limit_surface.py
"""

from pathlib import Path

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from slip_monitor.model.friction import limit_surface_curve, power_law_pressure  # noqa: E402

OUT = Path(__file__).with_name('limit_surface.png')


def main():
    figure, axes = plt.subplots(figsize=(5.5, 5.0))
    angle = np.linspace(0.0, 0.5 * np.pi, 200)
    axes.plot(np.cos(angle), np.sin(angle), 'k--', label='ellipsoid (3.17), the thesis')
    for k, style in ((2.0, 'C0'), (4.0, 'C3')):
        translation, torsion = limit_surface_curve(power_law_pressure(k))
        worst = np.argmin(translation**2 + torsion**2)
        axes.plot(translation, torsion, style, label=f'exact limit, k = {k:g}')
        axes.plot(translation[worst], torsion[worst], 'o', color=style)
        axes.annotate(f'ellipsoid Q_i = {translation[worst]**2 + torsion[worst]**2:.3f}',
                      (translation[worst], torsion[worst]), textcoords='offset points',
                      xytext=(-150 if k == 2.0 else 10, -25 if k == 2.0 else 10), color=style)
    axes.set_xlabel('f_t / (mu N)')
    axes.set_ylabel('m_n / m_n,max')
    axes.set_xlim(0.0, 1.05)
    axes.set_ylim(0.0, 1.05)
    axes.set_aspect('equal')
    axes.legend(loc='lower left')
    axes.set_title('Soft-finger friction limit: ellipsoid and exact')
    figure.tight_layout()
    figure.savefig(OUT, dpi=110)
    print(f'wrote {OUT}')


if __name__ == '__main__':
    main()
