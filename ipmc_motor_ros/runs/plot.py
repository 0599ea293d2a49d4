"""PNG figures of a recorded run in the style of the paper's Fig 11 (matplotlib, Agg)."""

from __future__ import annotations

import math
from pathlib import Path

from .analysis import RunData, Series

FIGURE_NAME = 'motor_run.png'


def _lines(ax, series: Series | None, scale: float = 1.0, style: str = '-') -> bool:
    if series is None or len(series.t) == 0:
        ax.text(0.5, 0.5, 'not recorded', ha='center', va='center', transform=ax.transAxes,
                color='0.5')
        return False
    for k in range(series.values.shape[1]):
        label = series.labels[k] if k < len(series.labels) else f'#{k + 1}'
        ax.plot(series.t, series.values[:, k] * scale, style, lw=1.0, label=label)
    return True


#: The panels with one set of lines: (series of RunData, y label, title).
_LINE_PANELS = {'voltages': ('voltages', 'phase voltage (V)', 'Phase voltages'),
                'curvatures': ('curvatures', 'curvature (1/m)', 'Actuator curvatures')}


def _panel(ax, kind: str, data: RunData) -> None:
    if kind in _LINE_PANELS:
        name, ylabel, title = _LINE_PANELS[kind]
        if _lines(ax, getattr(data, name)):
            ax.legend(loc='upper right', fontsize='small', ncol=4)
        ax.set_ylabel(ylabel)
        ax.set_title(title)
    elif kind == 'forces':
        has = _lines(ax, data.contact_forces, scale=1e3)
        ax.set_ylabel('contact force (mN)')
        ax.set_title('Contact forces and currents')
        if has:
            ax.legend(loc='upper left', fontsize='small', ncol=4)
        if data.currents is not None:
            twin = ax.twinx()
            twin.set_prop_cycle(None)
            _lines(twin, data.currents, scale=1e3, style='--')
            twin.set_ylabel('current (mA, dashed)')
    elif kind == 'angle':
        _lines(ax, data.rotor_angle, scale=180.0 / math.pi)
        ax.set_ylabel('rotor angle (deg)')
        ax.set_title('Rotor angle')
        if data.rotor_angle is not None and len(data.rotor_angle.t):
            top = math.degrees(float(max(data.rotor_angle.values.max(), 0.0)))
            bottom = math.degrees(float(min(data.rotor_angle.values.min(), 0.0)))
            if top - bottom <= 90 * 40:
                ax.set_yticks(range(int(bottom // 90) * 90, int(top // 90 + 2) * 90, 90))
    ax.grid(True, alpha=0.3)


PANELS = (('voltages', 'phase_voltages.png'), ('forces', 'contact_forces_currents.png'),
          ('curvatures', 'curvatures.png'), ('angle', 'rotor_angle.png'))


def plot_run(data: RunData, out_dir: Path | str, title: str = '') -> list[Path]:
    """Write the combined figure and one PNG per panel into ``out_dir``; return the paths."""
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    xlabel = 'time (s)' if data.time_source == 'header stamps' else 'time (s, log time)'
    written = []
    fig, axes = plt.subplots(len(PANELS), 1, sharex=True, figsize=(9, 11))
    for ax, (kind, _) in zip(axes, PANELS):
        _panel(ax, kind, data)
    axes[-1].set_xlabel(xlabel)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(out / FIGURE_NAME, dpi=120)
    plt.close(fig)
    written.append(out / FIGURE_NAME)
    for kind, name in PANELS:
        fig, ax = plt.subplots(figsize=(8, 3.5))
        _panel(ax, kind, data)
        ax.set_xlabel(xlabel)
        fig.tight_layout()
        fig.savefig(out / name, dpi=120)
        plt.close(fig)
        written.append(out / name)
    return written
