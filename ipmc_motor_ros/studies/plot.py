"""A study's figures: a metric against each parameter, a map over two, the pull-out curve.

Pure functions from a results table (pandas DataFrame) to matplotlib figures; failed
points are left out of every figure (and counted in its title).
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from .point import METRICS

LOAD = 'rotor.load_torque_nm'
PERIOD = 'drive.period_s'
#: The metrics drawn by default.
DEFAULT_METRICS = ('stages_made', 'mean_speed_radps', 'energy_per_stage_j')


def varied(frame: Any) -> list[str]:
    """Return the parameter columns that take more than one value."""
    params = [c for c in frame.columns if c not in METRICS and c != 'index']
    return [c for c in params if frame[c].nunique() > 1]


def pull_out_curve(frame: Any) -> tuple[np.ndarray, np.ndarray]:
    """Return (Ts, largest load with no missed stage) per period of a period x load study."""
    ok = frame[~frame['failed'].astype(bool)]
    periods, torques = [], []
    for ts, group in ok.groupby(PERIOD):
        held = group[group['stages_missed'] == 0]
        periods.append(float(ts))
        torques.append(float(held[LOAD].max()) if len(held) else 0.0)
    return np.array(periods), np.array(torques)


def figures(frame: Any, plt: Any, metrics: Sequence[str] = DEFAULT_METRICS
            ) -> dict[str, Any]:
    """Return ``{file stem: figure}`` for a results table."""
    good = frame[~frame['failed'].astype(bool)]
    n_failed = int(frame['failed'].astype(bool).sum())
    note = f' ({n_failed} failed points left out)' if n_failed else ''
    params = varied(frame)
    out: dict[str, Any] = {}
    for p in params:
        others = [q for q in params if q != p]
        fig, axes = plt.subplots(1, len(metrics), figsize=(4.2 * len(metrics), 3.6),
                                 squeeze=False)
        for ax, m in zip(axes[0], metrics, strict=True):
            if others:            # one line per value of the next parameter, others mean
                key = others[0]
                for val, grp in good.groupby(key):
                    s = grp.groupby(p)[m].mean()
                    ax.plot(s.index, s.values, 'o-', ms=3, label=f'{key} = {val:g}')
                ax.legend(fontsize=7)
            else:
                s = good.groupby(p)[m].agg(['mean', 'std'])
                ax.errorbar(s.index, s['mean'], yerr=s['std'].fillna(0.0), fmt='o-', ms=3)
            ax.set_xlabel(p)
            ax.set_ylabel(m)
            ax.grid(alpha=0.3)
        fig.suptitle(f'metrics against {p}{note}', fontsize=10)
        fig.tight_layout()
        out[f'vs_{p.replace(".", "_")}'] = fig
    if len(params) >= 2:
        a, b = params[:2]
        for m in metrics[:1]:
            table = good.pivot_table(index=b, columns=a, values=m, aggfunc='mean')
            fig, ax = plt.subplots(figsize=(5.5, 4.2))
            mesh = ax.pcolormesh(table.columns.values, table.index.values, table.values,
                                 shading='nearest')
            fig.colorbar(mesh, ax=ax, label=m)
            ax.set_xlabel(a)
            ax.set_ylabel(b)
            ax.set_title(f'{m} over {a} x {b}{note}', fontsize=10)
            fig.tight_layout()
            out[f'map_{m}'] = fig
    if LOAD in params and PERIOD in params:
        ts, tq = pull_out_curve(frame)
        fig, ax = plt.subplots(figsize=(5.5, 4.0))
        ax.plot(2.0 / ts, tq, 'o-')
        ax.set_xlabel('step rate 2 / Ts [stages/s]')
        ax.set_ylabel('pull-out torque [N m] (largest load without a missed stage)')
        ax.grid(alpha=0.3)
        ax.set_title(f'pull-out curve{note}', fontsize=10)
        fig.tight_layout()
        out['pull_out'] = fig
    return out
