"""A study's figures: metrics against each parameter, maps, pull-out curve, spread.

Pure functions from a results table (pandas DataFrame) to matplotlib figures; failed
points are left out of every figure (and counted in its title). A parameter is *drawn*
(random) when every row has its own value; the others are grid or list axes. Against a
grid axis a metric is the mean over the rest with its standard deviation as error bars
(over a Monte Carlo, the scatter's spread); against a drawn one every point is a dot;
maps are over grid axes only; ``spread`` is each metric's histogram over the draws.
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


def drawn(frame: Any, params: Sequence[str]) -> list[str]:
    """Return the parameters of ``params`` drawn at random: a value of its own every row."""
    return [p for p in params if len(frame) >= 8 and frame[p].nunique() == len(frame)]


def figures(frame: Any, plt: Any, metrics: Sequence[str] = DEFAULT_METRICS
            ) -> dict[str, Any]:
    """Return ``{file stem: figure}`` for a results table."""
    good = frame[~frame['failed'].astype(bool)]
    n_failed = int(frame['failed'].astype(bool).sum())
    note = f' ({n_failed} failed points left out)' if n_failed else ''
    params = varied(frame)
    random = drawn(frame, params)
    grid = [p for p in params if p not in random]
    out: dict[str, Any] = {}
    for p in params:
        others = [q for q in grid if q != p]
        fig, axes = plt.subplots(1, len(metrics), figsize=(4.2 * len(metrics), 3.6),
                                 squeeze=False)
        for ax, m in zip(axes[0], metrics, strict=True):
            groups = good.groupby(others[0]) if others else [(None, good)]
            for val, grp in groups:
                label = None if val is None else f'{others[0]} = {val:g}'
                if p in random:
                    ax.plot(grp[p], grp[m], 'o', ms=3, alpha=0.7, label=label)
                else:
                    st = grp.groupby(p)[m].agg(['mean', 'std'])
                    ax.errorbar(st.index, st['mean'], yerr=st['std'].fillna(0.0), fmt='o-',
                                ms=3, capsize=2, label=label)
            if others:
                ax.legend(fontsize=7)
            ax.set_xlabel(p)
            ax.set_ylabel(m)
            ax.grid(alpha=0.3)
        fig.suptitle(f'metrics against {p}{note}', fontsize=10)
        fig.tight_layout()
        out[f'vs_{p.replace(".", "_")}'] = fig
    if len(grid) >= 2:
        a, b = grid[:2]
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
    if random:
        fig, axes = plt.subplots(1, len(metrics), figsize=(4.2 * len(metrics), 3.6),
                                 squeeze=False)
        for ax, m in zip(axes[0], metrics, strict=True):
            groups = good.groupby(grid[0]) if grid else [(None, good)]
            for val, grp in groups:
                vals = grp[m].dropna()
                ax.hist(vals, bins=min(20, max(5, len(vals) // 4)), histtype='step',
                        label=None if val is None else f'{grid[0]} = {val:g}')
            if grid:
                ax.legend(fontsize=7)
            ax.set_xlabel(m)
            ax.set_ylabel('points')
            ax.grid(alpha=0.3)
        fig.suptitle(f'spread over the draws of {", ".join(random)}{note}', fontsize=10)
        fig.tight_layout()
        out['spread'] = fig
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
