"""Input waveforms sampled for a fixed-step run (ROS-free)."""

from __future__ import annotations

import numpy as np

from .errors import ConfigError, excerpt

WAVEFORMS = ('step', 'square', 'sine')


def sample_waveform(kind: str, amplitude_v: float, period_s: float, n_steps: int,
                    dt_s: float) -> np.ndarray:
    """Return the input of each step, sampled at the step midpoints (n_steps,).

    ``step``: U from t = 0; ``square``: +U for the first half period, -U for the second;
    ``sine``: U sin(2 pi t / T). Sampling at the midpoint makes the zero-order hold
    second-order accurate for smooth inputs, and puts every square-wave edge exactly on a
    step boundary when the half period is a multiple of the step.
    """
    if kind not in WAVEFORMS:
        raise ConfigError(f'unknown waveform {excerpt(kind)}; allowed: {list(WAVEFORMS)}')
    t = (np.arange(n_steps) + 0.5) * dt_s
    if kind == 'step':
        return np.full(n_steps, float(amplitude_v))
    if not period_s > 0.0:
        raise ConfigError(f'period_s = {excerpt(period_s)} must be > 0 for a {kind} wave')
    if kind == 'square':
        return np.where(np.mod(t, period_s) < 0.5 * period_s, amplitude_v, -amplitude_v)
    return amplitude_v * np.sin(2.0 * np.pi * t / period_s)
