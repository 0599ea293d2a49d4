"""Strip FEM convergence study, start-up and step cost of the real-time strip model.

Run from the repository root: ``python benchmarks/bench_fem.py`` (about a minute). Prints
markdown tables (the figures quoted in docs/fem.md).

1. Convergence (Poisson ratio 0, so Euler-Bernoulli is a fair yardstick): static tip
   compliance and first bending frequency against DOFs for linear tets (P1, including the
   paper-size mesh), quadratic tets (P2) and quadratic hexahedra (Hex2), against the finest
   Hex2 mesh as the reference.
2. Start-up of ``StripModel`` at the default resolution: cold (no cache, fresh process,
   imports included) and from the cache.
3. One step (begin_step + end_step) for 4 strips: reduced against full FEM, same mesh.
"""

from __future__ import annotations

import argparse
import math
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from ipmc_motor_ros.model import fem, reduced  # noqa: E402
from ipmc_motor_ros.model.motor import load_motor_config  # noqa: E402

_PAPER = load_motor_config('paper_literal')
GEOM = _PAPER.actuator.geometry          # Table 2, sample 1
MECH = _PAPER.mechanics                  # the material and the reduced model's settings
NU0 = replace(MECH.material, poisson_ratio=0.0)


def strip_model(**kw):
    """Return the shipped strip model on the Table 2 strip, with overrides."""
    kw.setdefault('cache_dir', None)
    return reduced.StripModel.from_params(GEOM, MECH, **kw)

STUDY = [
    ('paper (P1)', fem.RESOLUTIONS['paper']),
    ('P1 exactly 578 nodes', fem.Resolution('tet1', 16, 16, 1)),
    ('P1', fem.Resolution('tet1', 82, 12, 2)),
    ('P1', fem.Resolution('tet1', 164, 12, 4)),
    ('P2', fem.Resolution('tet2', 8, 1, 1)),
    ('P2', fem.Resolution('tet2', 16, 2, 1)),
    ('P2', fem.Resolution('tet2', 32, 2, 1)),
    ('Hex2 coarse', fem.RESOLUTIONS['coarse']),
    ('Hex2', fem.Resolution('hex2', 12, 2, 1)),
    ('Hex2 default', fem.RESOLUTIONS['default']),
    ('Hex2 fine', fem.RESOLUTIONS['fine']),
]
REFERENCE = ('Hex2 reference', fem.RESOLUTIONS['reference'])


def strip_figures(res: fem.Resolution) -> tuple[dict[str, int], float, float, float]:
    t0 = time.perf_counter()
    strip = fem.assemble_strip(GEOM, NU0, res)
    compliance = strip.tip_deflection(strip.static_solution(tip_force_n=1.0))
    freq = strip.first_frequency_hz()
    return strip.stats, compliance, freq, time.perf_counter() - t0


def convergence() -> None:
    eb_c = fem.cantilever_tip_compliance_m_per_n(GEOM, NU0)
    eb_f = fem.cantilever_first_frequency_hz(GEOM, NU0)
    ref_stats, ref_c, ref_f, ref_t = strip_figures(REFERENCE[1])
    print('## Convergence (sample 1, Poisson 0; reference = '
          f'{REFERENCE[0]} {REFERENCE[1].nx}x{REFERENCE[1].ny}x{REFERENCE[1].nz}, '
          f'{ref_stats["dofs"]} DOFs)\n')
    print(f'Euler-Bernoulli: compliance {eb_c:.4f} m/N, f1 {eb_f:.4f} Hz; reference: '
          f'{ref_c:.4f} m/N ({ref_c / eb_c - 1:+.2e}), {ref_f:.4f} Hz '
          f'({ref_f / eb_f - 1:+.2e})\n')
    print('| mesh | cells (x,y,z) | nodes | elements | DOFs | tip compliance m/N | '
          'ref/FEM (stiffness factor) | f1 Hz | f1 error | time s |')
    print('|---|---|---|---|---|---|---|---|---|---|')
    rows = STUDY + [REFERENCE]
    for name, res in rows:
        if (name, res) == REFERENCE:
            stats, c, f, t = ref_stats, ref_c, ref_f, ref_t
        else:
            stats, c, f, t = strip_figures(res)
        print(f'| {name} | {res.nx}x{res.ny}x{res.nz} | {stats["nodes"]} | '
              f'{stats["elements"]} | {stats["dofs"]} | {c:.4f} | {ref_c / c:.4g} | '
              f'{f:.3f} | {f / ref_f - 1:+.2e} | {t:.2f} |')
    print()
    print('Observed order (Hex2, 1x1 cross-section, x refinement, compliance vs nx=128):\n')
    print('| nx | DOFs | rel. error | order |')
    print('|---|---|---|---|')

    def comp(nx: int) -> tuple[float, int]:
        s = fem.assemble_strip(GEOM, NU0, fem.Resolution('hex2', nx, 1, 1))
        return s.tip_deflection(s.static_solution(tip_force_n=1.0)), s.stats['dofs']

    ref, _ = comp(128)
    prev = None
    for nx in (4, 8, 16, 32):
        c, dofs = comp(nx)
        err = abs(c - ref) / ref
        order = '' if prev is None else f'{math.log2(prev / err):.2f}'
        print(f'| {nx} | {dofs} | {err:.3e} | {order} |')
        prev = err
    print()


_STARTUP = '''
import sys, time
t0 = time.perf_counter()
from ipmc_motor_ros.model.fem import StripGeometry, StripMaterial
from ipmc_motor_ros.model.reduced import StripModel
t1 = time.perf_counter()
m = StripModel(StripGeometry(*{geom!r}), StripMaterial(*{mat!r}), resolution={res!r},
               n_modes={n_modes!r}, damping_ratio={zeta!r}, cache_dir={cache!r})
t2 = time.perf_counter()
print(t1 - t0, t2 - t1, int(m.loaded_from_cache), int('skfem' in sys.modules))
'''


def startup(res: str, repeats: int) -> None:
    print(f'## Start-up at resolution {res!r} (fresh process each; best of {repeats})\n')
    print('| case | imports s | constructor s | total s | from cache | skfem imported |')
    print('|---|---|---|---|---|---|')
    for label in ('cold (no cache)', 'from cache'):
        best = None
        for _ in range(repeats):
            with tempfile.TemporaryDirectory() as tmp:
                if label == 'from cache':
                    strip_model(resolution=res, cache_dir=tmp)
                m = MECH.material
                code = _STARTUP.format(
                    res=res, cache=tmp, n_modes=MECH.n_modes, zeta=MECH.damping_ratio,
                    geom=(GEOM.length_m, GEOM.width_m, GEOM.thickness_m),
                    mat=(m.youngs_modulus_pa, m.poisson_ratio, m.density_kg_m3))
                out = subprocess.run([sys.executable, '-c', code], cwd=ROOT, check=True,
                                     capture_output=True, text=True).stdout.split()
            imp, ctor, cached, skf = float(out[0]), float(out[1]), out[2], out[3]
            if best is None or imp + ctor < best[0] + best[1]:
                best = (imp, ctor, cached, skf)
        imp, ctor, cached, skf = best
        print(f'| {label} | {imp:.3f} | {ctor:.4f} | {imp + ctor:.3f} | {cached} | {skf} |')
    print()


def step_cost(res: str, n_strips: int) -> None:
    dt = 1e-3
    red = strip_model(resolution=res)
    full = strip_model(resolution=res, mode='full')
    rng = np.random.default_rng(0)
    k = rng.normal(size=n_strips)
    force = rng.normal(size=n_strips) * 1e-4

    def per_step(model: reduced.StripModel, n: int) -> float:
        state = model.new_state(n_strips)
        model.end_step(state, dt, k, force)  # factorise / build the step system first
        best = math.inf
        for _ in range(5):
            t0 = time.perf_counter()
            for _ in range(n):
                model.begin_step(state, dt, k)
                state = model.end_step(state, dt, k, force)
            best = min(best, (time.perf_counter() - t0) / n)
        return best

    t_red = per_step(red, 4000)
    t_full = per_step(full, 40)
    print(f'## One step (begin_step + end_step), {n_strips} strips, dt = 1 ms, resolution '
          f'{res!r} (best of 5 runs)\n')
    print('| model | state size per strip | time per step | ratio |')
    print('|---|---|---|---|')
    print(f'| full FEM (SuperLU, {full.n_dofs} free DOFs) | {full.n_state} | '
          f'{t_full * 1e3:.3f} ms | 1 |')
    print(f'| reduced ({red.n_modes} modes + 2 static) | {red.n_state} | '
          f'{t_red * 1e6:.2f} us | {t_full / t_red:.0f}x cheaper |')
    print()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--resolution', default='default')
    parser.add_argument('--skip-convergence', action='store_true')
    parser.add_argument('--repeats', type=int, default=3)
    args = parser.parse_args()
    if not args.skip_convergence:
        convergence()
    startup(args.resolution, args.repeats)
    step_cost(args.resolution, 4)


if __name__ == '__main__':
    main()
