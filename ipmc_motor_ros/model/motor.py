"""The IPMC motor: four actuators, FEM-reduced strips, whole-strip contact, a rigid rotor.

Planar model in the motor frame: z is the rotor axis, the rotor centre is the origin, angles
are counter-clockwise about +z. Each strip k is clamped at radius ``clamp_radius_m`` and
angle ``theta_k``; its undeformed axis ``e_k`` points at the rotor centre, turned by the tilt
``alpha_k``; its bending direction ``n_k = R(-90 deg) e_k``. The electrical curvature
``y_k`` of eq (5) bends it by the geometric curvature ``kappa_k = p_k y_k`` towards ``n_k``
(``p_k = +-1`` the mounting polarity); :mod:`.kinematics` gives its deformed mid-line.

:class:`MotorSimulator` is the public face: it builds the strip model and the constant
:class:`.motor_kernel.MotorModel` from a :class:`.motor_config.MotorConfig`, owns the
changing :class:`.motor_kernel.MotorData` and steps them with the compiled
:func:`.motor_kernel.motor_steps` (its module docstring has the step). Configuration
(:mod:`.motor_config`), the state snapshot (:mod:`.motor_state`), the contact geometry
(:mod:`.contact`) and solver (:mod:`.lcp`), the kinematics and the drawing
(:mod:`.render`) live in modules of their own.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from . import actuator as act
from .contact import RotorOutline, decode_key, new_contacts
from .errors import ConfigError, SimulationError, StartInsideRotorError
from .faults import Faults, series_resistance_ohm
from .fem import rotor_mass_properties
from .kinematics import StripShape, build_shape, place_strip
from .limits import (  # (re-exported: __all__)
    PENETRATION_LIMIT_M,
    SELF_CONTACT_TURN_RAD,
    SURFACE_STRAIN_IDENTIFIED_AT_V,
    TIME_STEP_RANGE_S,
)
from .motor_config import (  # (re-exported: the motor's public names, __all__)
    ClosedLoopGains,
    ContactParams,
    DriveDefaults,
    MotorConfig,
    RotorDynamics,
    StatorGeometry,
    available_configs,
    config_from_mapping,
    load_motor_config,
    models_dir,
    strip_mounts,
)
from .motor_kernel import (  # (re-exported: __all__)
    CONTACT_MARGIN_M,
    MAX_CONTACTS,
    OUTPUT_DTYPE,
    SNAPSHOT_ROWS,
    STATE_DTYPE,
    MotorData,
    MotorModel,
    fill_snapshot,
    measure_contacts,
    motor_hold,
    motor_run,
    new_faults,
    new_work,
)
from .motor_state import STATE_ARRAYS, EnergyLedger, MotorState, _new_state
from .reduced import StripModel

__all__ = [
    'CONTACT_MARGIN_M',
    'ClosedLoopGains',
    'Contact',
    'ContactParams',
    'DriveDefaults',
    'MAX_CONTACTS',
    'MAX_STATIONS',
    'MotorConfig',
    'MotorData',
    'MotorModel',
    'MotorSimulator',
    'OUTPUT_DTYPE',
    'PENETRATION_LIMIT_M',
    'REGION_MARGIN_M',
    'RotorDynamics',
    'SELF_CONTACT_TURN_RAD',
    'SNAPSHOT_ROWS',
    'STATE_DTYPE',
    'STATION_SPACING_M',
    'SURFACE_STRAIN_IDENTIFIED_AT_V',
    'StatorGeometry',
    'TIME_STEP_RANGE_S',
    'TRACE_ACTUATOR_FIELDS',
    'available_configs',
    'config_from_mapping',
    'contact_stations',
    'fill_snapshot',
    'load_motor_config',
    'measure_contacts',
    'models_dir',
    'motor_hold',
    'motor_run',
    'new_faults',
    'new_work',
    'rotor_stations',
    'simulator_started_clear',
    'strip_mounts',
]


#: Largest spacing of the contact stations along the strip (m): the mid-line between two
#: stations departs from their chord by at most kappa ds^2 / 8 (0.17 um at the 8.3 1/m of
#: 1 V, 0.54 um at the 27 1/m where eq 8 ends).
STATION_SPACING_M = 4.0e-4
MAX_STATIONS = 64

#: The per-actuator arrays of :meth:`MotorSimulator.run`'s trace (the state's, in its order).
TRACE_ACTUATOR_FIELDS = STATE_ARRAYS

#: The contact stations reach this far (m) beyond what the rotor outline, the strip's
#: half-thickness and the candidate margin need: a strip point at arc length s is never
#: nearer the rotor centre than ``|clamp| - s`` less its elastic stretch, far below this.
REGION_MARGIN_M = 5.0e-4


def _uniform(lo: float, hi: float, at_least: int) -> np.ndarray:
    """Stations from ``lo`` to ``hi``, at most :data:`STATION_SPACING_M` apart."""
    return np.linspace(lo, hi, max(math.ceil((hi - lo) / STATION_SPACING_M) + 1, at_least))


def rotor_stations(config: MotorConfig) -> np.ndarray:
    """Return the stations (m from the clamp) of the part of a strip that can reach the rotor.

    The mid-line is inextensible, so a point at arc length s is within s of its clamp: it
    can reach the rotor only if ``s >= |clamp| - (outline radius + half-thickness +
    margins)``. From there to the tip, at most :data:`STATION_SPACING_M` apart (at least
    4); the last is the tip. The reduced strip model holds the FEM's static compliance at
    each of them exactly.
    """
    length = config.actuator.geometry.length_m
    reach = (math.hypot(config.rotor.tooth_tip_radius_m, 0.5 * config.rotor.tooth_length_m)
             + 0.5 * config.actuator.geometry.thickness_m + CONTACT_MARGIN_M + REGION_MARGIN_M)
    # (a strip that cannot reach the rotor at all still gets the stations of its tip end)
    s_min = max(0.0, min(config.stator.clamp_radius_m - reach, length - 3 * STATION_SPACING_M))
    s = _uniform(s_min, length, 4)
    if s[0] <= 0.0:
        s = np.linspace(length / s.size, length, s.size)
    return s


def contact_stations(config: MotorConfig) -> np.ndarray:
    """Return the contact stations (m from the clamp) of ``config``'s strips.

    The :func:`rotor_stations`, and below them the FEM's element edges over the part of a
    strip that can reach another strip: strips k and l, inextensible, can touch only at
    points with ``s_k + s_l >= |clamp_k - clamp_l| - (thickness + margins)``, so only
    where ``s >= |clamp_k - clamp_l| - L - (thickness + margins)``. (Between two element
    edges the mid-line is one arc: the strip-strip contact takes its sagitta off the gap,
    :func:`.contact.segment_sagitta`.) At most :data:`MAX_STATIONS` in all.
    """
    from .fem import get_resolution

    length = config.actuator.geometry.length_m
    thick = config.actuator.geometry.thickness_m
    rotor = rotor_stations(config)
    clamp, _ = strip_mounts(config.stator)
    s_strips = math.inf
    for k in range(len(clamp)):
        for j in range(k + 1, len(clamp)):
            s_strips = min(s_strips, float(np.hypot(*(clamp[k] - clamp[j]))) - length - thick
                           - CONTACT_MARGIN_M - REGION_MARGIN_M)
    n_el = get_resolution(config.mechanics.resolution).nx
    edges = np.linspace(0.0, length, n_el + 1)[1:]
    below = edges[(edges < rotor[0] - 1e-9 * length)
                  & (edges > s_strips - length / n_el)]
    s = np.concatenate([below, rotor])
    if s.size > MAX_STATIONS:
        raise ConfigError(
            f'{config.name}: {(length - s[0]) * 1e3:.1f} mm of each strip can reach the rotor '
            f'or another strip: more than {MAX_STATIONS} contact stations')
    return s


class Contact(NamedTuple):
    """A contact carrying force.

    ``strip`` (0-based); ``kind``: ``'tooth'`` (a station on a flank or the top face),
    ``'corner'`` (a tooth's top corner on the strip between two stations) or ``'hub'``;
    ``tooth`` (0-based, -1 for the hub); the point on the rotor surface, the force on
    the strip and the contact normal (unit, from the rotor into the strip) the force was
    solved along, in the motor frame (m, N).
    """

    strip: int
    kind: str
    tooth: int
    point_m: np.ndarray
    force_n: np.ndarray
    normal: np.ndarray


class MotorSimulator:
    """The whole motor, stepped deterministically: ``step(dt_s, phase_voltages_v)``.

    The strip model (FEM assembly, modal reduction with the contact stations' static
    corrections) is built once at construction (or read from the on-disk cache); the
    per-step :class:`MotorModel` is built once per dt.
    """

    def __init__(self, config: MotorConfig, *, cache_dir: str | None = None,
                 strip_model: StripModel | None = None):
        self.config = config
        self.n_actuators = config.n_actuators
        self.contact_stations_m = contact_stations(config)
        stations = tuple(float(x) for x in rotor_stations(config))
        if strip_model is not None and strip_model.load_stations_m != stations:
            if cache_dir is None and strip_model.cache_dir is not None:
                cache_dir = str(strip_model.cache_dir)
            strip_model = None
        self.strip_model = strip_model or StripModel.from_params(
            config.actuator.geometry, config.mechanics, load_stations_m=stations,
            **({'cache_dir': cache_dir} if cache_dir else {}))
        sm = self.strip_model
        self.rotor_mass = rotor_mass_properties(config.rotor)
        clamp, e_dir = strip_mounts(config.stator)
        n_dir = np.column_stack([e_dir[:, 1], -e_dir[:, 0]])
        geom = config.actuator.geometry
        r = config.rotor
        geo = RotorOutline(
            hub_radius_m=r.outer_radius_m, tooth_tip_radius_m=r.tooth_tip_radius_m,
            tooth_half_width_m=0.5 * r.tooth_length_m, n_teeth=int(r.n_teeth),
            initial_angle_rad=config.rotor_dynamics.initial_angle_rad,
            half_thickness_m=0.5 * geom.thickness_m, margin_m=CONTACT_MARGIN_M)
        s = self.contact_stations_m
        ea = config.mechanics.material.youngs_modulus_pa * geom.width_m * geom.thickness_m
        self._ea = ea
        # the model's parts that do not depend on the time step (model() adds those that do)
        rd = config.rotor_dynamics
        nan = np.full(sm.n_dofs, np.nan)
        self._base = MotorModel(
            h=math.nan, actuator=config.actuator.coefficients(),
            polarity=np.array(config.stator.polarity, dtype=np.float64),
            clamp=clamp, e_dir=e_dir, n_dir=n_dir,
            shape=build_shape(s, sm.midline_rows, sm.element_edges_m,
                              sm.static_curvature_response),
            g_curv=np.ascontiguousarray(sm.curvature_load), pq=nan, pv=nan, inv_s=nan,
            vel_a=math.nan, vel_b=math.nan, kappa0_weight=math.nan,
            c_ax=np.minimum.outer(s, s) / ea, geo=geo,
            inertia_kg_m2=self.rotor_mass.polar_inertia_kg_m2,
            viscous_friction_nms=rd.viscous_friction_nms,
            coulomb_friction_nm=rd.coulomb_friction_nm,
            coulomb_velocity_epsilon_radps=rd.coulomb_velocity_epsilon_radps,
            friction_coefficient=config.contact.friction_coefficient)
        self._models: dict[float, MotorModel] = {}
        self._load_torque = config.rotor_dynamics.load_torque_nm
        self._centerline_shapes: dict[int, StripShape] = {}
        self._faults = Faults()
        self.reset()

    # -- parameters --------------------------------------------------------------------
    @property
    def load_torque_limit_nm(self) -> float:
        """Return the largest |load torque| this motor takes (scales.load_torque_limit_nm)."""
        limit = self.__dict__.get('_load_limit')
        if limit is None:
            from .scales import load_torque_limit_nm
            limit = self.__dict__['_load_limit'] = load_torque_limit_nm(self.config)
        return limit

    @property
    def load_torque_nm(self) -> float:
        """Return the external load torque (N m; positive resists positive rotation)."""
        return self._load_torque

    @load_torque_nm.setter
    def load_torque_nm(self, value: float) -> None:
        x = float(value)
        if not math.isfinite(x):
            raise SimulationError(f'load torque must be finite, got {value!r}')
        if abs(x) > self.load_torque_limit_nm:
            raise SimulationError(f'load torque {x:.4g} N m is beyond the '
                                  f'{self.load_torque_limit_nm:.3g} N m all strips together '
                                  'hold (the blocking torque)')
        self._load_torque = x
        self._data.st[0]['load_torque_nm'] = x

    def model(self, dt_s: float) -> MotorModel:
        """Return the constant model at step ``dt_s`` (built once per dt)."""
        dt = float(dt_s)
        entry = self._models.get(dt)
        if entry is None:
            scheme = self.config.mechanics.time_scheme
            pq, pv, inv_s = self.strip_model.modal_step(dt, scheme)
            mid = scheme == 'midpoint'
            entry = self._base._replace(h=dt, pq=pq, pv=pv, inv_s=inv_s,
                                        vel_a=2.0 if mid else 1.0, vel_b=1.0 if mid else 0.0,
                                        kappa0_weight=0.5 if mid else 0.0)
            self._models[dt] = entry
        return entry

    # -- state -------------------------------------------------------------------------
    def reset(self) -> None:
        """Return to the initial state: rest, no charge, rotor at its initial angle."""
        n = self.n_actuators
        nr = self.strip_model.n_dofs
        n_st = self.contact_stations_m.size
        mc = MAX_CONTACTS
        nt = self.config.rotor.n_teeth
        self._data = MotorData(
            v=np.zeros(n), y=np.zeros(n), q=np.zeros((n, nr)), qd=np.zeros((n, nr)),
            pos=np.zeros((n, n_st, 2)), nu=np.zeros((n, n_st, 2)), tau=np.zeros((n, n_st, 2)),
            st=np.zeros(1, dtype=STATE_DTYPE), out=np.zeros(n, dtype=OUTPUT_DTYPE),
            warm_key=np.zeros(mc, dtype=np.int64), warm_status=np.zeros(mc, dtype=np.int64),
            n_warm=np.zeros(1, dtype=np.int64), contacts=new_contacts(mc, nt, n_st, n),
            n_contacts=np.zeros(1, dtype=np.int64), ahead=new_contacts(mc, nt, n_st, n),
            n_ahead=np.zeros(1, dtype=np.int64), snap=np.zeros((SNAPSHOT_ROWS, n)),
            axial=np.zeros((n, n_st)), fmod_last=np.zeros((n, nr)),
            faults=new_faults(n, 1.0 / self.config.actuator.resistance_ohm),
            work=new_work(n, n_st, nr, mc, self._base.shape.lin_t.shape[1], nt))
        d = self._data
        d.st[0]['load_torque_nm'] = self._load_torque
        d.pos[:], d.nu[:], d.tau[:] = self.midlines_at(self._base.shape)   # straight, at rest
        # (the first step's contact candidates with it)
        pen = measure_contacts(d.pos, 0.0, self._base.geo, d.ahead, d.n_ahead,
                               self._base.e_dir, self._base.n_dir)
        if pen > 0.0:
            raise StartInsideRotorError(
                f'{self.config.name}: at rest the strips reach {pen * 1e6:.1f} um into the '
                'rotor; change rotor.initial_angle_deg or the stator layout', pen)
        self._u = d.snap[0]                # the applied voltages (row 0 of the snapshot)
        self._shape = (n,)
        self.set_faults(self._faults)      # (kept over a reset; a dried strip is wet again)
        fill_snapshot(self._u, d)

    # -- faults ------------------------------------------------------------------------
    @property
    def faults(self) -> Faults:
        """Return the injected faults (:mod:`.faults`).

        The encoder's and the command path's are the caller's to apply
        (:class:`.faults.FaultyEncoder`, :class:`.faults.CommandDelay`).
        """
        return self._faults

    def set_faults(self, faults: Faults) -> None:
        """Inject ``faults`` into the actuators from now on (ConfigError: not for this motor).

        A short is a bridge between the electrodes: the drive's current flows through it
        behind the electrode resistance, the polymer discharges into it through its Rc; a
        strip newly stuck keeps its present shape; a dehydration rate acts on the hydration
        the strip has now.
        """
        if not isinstance(faults, Faults):
            raise ConfigError(f'faults must be a Faults, got {type(faults).__name__}')
        per = faults.for_actuators(self.n_actuators)
        c = self.config.actuator.constants
        f = self._data.faults
        for k, a in enumerate(per):
            r = series_resistance_ohm(a, c.electrode_resistance_ohm, c.diffusion_resistance_ohm)
            f.inv_r[k] = 0.0 if math.isinf(r) else 1.0 / r
            f.short[k] = a.short_circuit
            f.inv_ra[k] = 1.0 / (a.resistance_factor * c.electrode_resistance_ohm)
            f.inv_rc[k] = 1.0 / c.diffusion_resistance_ohm
            if a.stuck and not f.stuck[k]:
                f.stuck_kappa[k] = self._base.polarity[k] * self._data.y[k]
                self._data.qd[k] = 0.0
            f.stuck[k] = a.stuck
            f.dehydration_rate[k] = a.dehydration_rate_per_s
        self._faults = faults

    @property
    def hydration(self) -> np.ndarray:
        """Return each strip's hydration (1 wet, as identified; falls while drying)."""
        return self._data.faults.hydration.copy()

    @property
    def time_s(self) -> float:
        """Return the simulated time (s)."""
        return float(self._data.st[0]['time_s'])

    @property
    def penetration_m(self) -> float:
        """Return the deepest penetration of any two solids now (m).

        A strip into the rotor or into another strip, on the arcs between the stations too.
        """
        return float(self._data.st[0]['penetration_m'])

    @property
    def deepest_penetration_m(self) -> float:
        """Return the deepest penetration of any two solids since reset (m); see above."""
        return float(self._data.st[0]['deepest_penetration_m'])

    @property
    def euler_load_n(self) -> float:
        """Return the strips' buckling load, clamped-free: ``pi^2 E I / (4 L^2)`` (N).

        A reference figure: the geometrically exact strip buckles at it (0.5 % below, the
        FEM's stiffness not being quite a uniform beam's) and carries loads beyond it bent
        (post-buckled, in its plane), as a real strip does.
        """
        g = self.config.actuator.geometry
        ei = self.config.mechanics.material.youngs_modulus_pa * g.width_m * g.thickness_m ** 3 / 12
        return math.pi ** 2 * ei / (4.0 * g.length_m ** 2)

    @property
    def peak_compression_n(self) -> float:
        """Return the largest axial compression of any strip by its contacts since reset (N)."""
        return float(self._data.st[0]['peak_compression_n'])

    @property
    def peak_surface_strain(self) -> float:
        """Return the largest electrode surface strain of any strip since reset.

        Half the thickness times the mid-line's largest curvature (electrical and elastic
        together), over every piece of every strip.
        """
        return float(self._data.st[0]['peak_surface_strain'])

    @property
    def surface_strain_limit(self) -> float:
        """Return the surface strain up to which the strips' model rests on measurement.

        The steady bending at the highest voltage the paper identified its strips at
        (:data:`.limits.SURFACE_STRAIN_IDENTIFIED_AT_V`): half the thickness times that
        curvature.
        """
        limit = self.__dict__.get('_strain_limit')
        if limit is None:
            a = self.config.actuator
            v = act.steady_polymer_voltage_v(SURFACE_STRAIN_IDENTIFIED_AT_V, a)
            limit = float(0.5 * a.geometry.thickness_m
                          * abs(float(act.static_curvature_1pm(v, a))))
            self.__dict__['_strain_limit'] = limit
        return limit

    @property
    def peak_stretch_m(self) -> float:
        """Return the largest axial stretch (or shortening) of any strip since reset (m).

        The tip's move along the strip under its contacts' axial loads, ``s / (E A)`` of
        the section: the mid-line itself is inextensible.
        """
        return float(self._data.st[0]['peak_stretch_m'])

    @property
    def peak_turn_rad(self) -> float:
        """Return the largest range of any strip's tangent angle, clamp to tip, since reset.

        The self-contact guard: a strip whose tangent turns less than pi cannot touch
        itself (:func:`.kinematics.tangent_turn`); from :data:`SELF_CONTACT_TURN_RAD` on it
        can, which the model does not hold (no strip-self contact is solved).
        """
        return float(self._data.st[0]['peak_turn_rad'])

    @property
    def contact_stats(self) -> dict[str, int]:
        """Return the contact counters since reset.

        Steps, contacts in force now, steps that needed Lemke's method, contact solves that
        failed, steps a strip left its contact region, steps that needed a projection.
        """
        st = self._data.st[0]
        return {f: int(st[f]) for f in ('steps', 'active_contacts', 'lemke_solves',
                                        'solver_failures', 'region_exits', 'projections')}

    def _check(self, dt_s: float, u: Any) -> tuple[float, np.ndarray]:
        try:
            dt = float(dt_s)
        except (TypeError, ValueError):
            raise SimulationError(f'dt_s = {dt_s!r} is not a number') from None
        lo, hi = TIME_STEP_RANGE_S
        if not (math.isfinite(dt) and lo <= dt <= hi):
            raise SimulationError(f'dt_s = {dt_s!r} is out of range [{lo:g}, {hi:g}] s')
        try:
            arr = np.asarray(u, dtype=np.float64)
        except (TypeError, ValueError):
            raise SimulationError(f'phase voltages {u!r} are not numbers') from None
        if arr.shape != (self.n_actuators,):
            raise SimulationError(
                f'phase voltages have shape {arr.shape}, expected ({self.n_actuators},)')
        if not np.all(np.isfinite(arr)):
            raise SimulationError(f'phase voltages must be finite, got {arr.tolist()}')
        return dt, np.array(arr, dtype=np.float64, order='C')   # own, contiguous, writable

    def step(self, dt_s: float, phase_voltages_v: Any) -> MotorState:
        """Advance one step with the phase voltages held; return the new state."""
        return self._hold(dt_s, 1, phase_voltages_v)

    def advance(self, dt_s: float, n_steps: int, phase_voltages_v: Any) -> MotorState:
        """Advance ``n_steps`` steps of ``dt_s`` with the voltages held (compiled loop)."""
        if type(n_steps) is not int:
            if isinstance(n_steps, bool) or not isinstance(n_steps, np.integer):
                raise SimulationError(f'n_steps = {n_steps!r} must be an integer >= 1')
            n_steps = int(n_steps)
        if n_steps < 1:
            raise SimulationError(f'n_steps = {n_steps!r} must be an integer >= 1')
        return self._hold(dt_s, n_steps, phase_voltages_v)

    def _hold(self, dt_s: float, n_steps: int, u: Any) -> MotorState:
        """Step ``n_steps`` with ``u`` held and return the state.

        The arguments are checked as in :meth:`_check` (a bad call changes nothing), on a
        fast path for a plain float ``dt_s`` seen before and a C-contiguous writable
        float64 array of the right shape (what the kernel is compiled for); anything else
        is checked and copied first.
        """
        model = self._models.get(dt_s) if type(dt_s) is float else None
        if (model is None or type(u) is not np.ndarray or u.dtype != _F64
                or u.shape != self._shape
                or not ((f := u.flags).c_contiguous and f.writeable)):
            dt, u = self._check(dt_s, u)
            model = self.model(dt)
        if not motor_hold(model, self._data, u, n_steps):
            raise SimulationError(f'phase voltages must be finite, got {u.tolist()}')
        return self._snapshot()

    def _snapshot(self) -> MotorState:
        st = self._data.st[0]
        phi, omega, t, torque = (float(st['phi_rad']), float(st['omega_radps']),
                                 float(st['time_s']), float(st['torque_nm']))
        rows = self._data.snap.copy()
        rows.setflags(write=False)
        return _new_state(MotorState, (t, phi, omega, torque, self._load_torque, rows))

    def run(self, phase_voltage_series_v: np.ndarray, dt_s: float | None = None
            ) -> dict[str, np.ndarray]:
        """Step through a (n_steps, N) voltage series; return every step's values.

        Keys: ``time_s``, ``rotor_angle_rad``, ``rotor_speed_radps``, ``rotor_torque_nm``,
        ``penetration_m`` (n_steps,) and the (n_steps, N) arrays of
        :data:`TRACE_ACTUATOR_FIELDS`.
        """
        dt = self.config.time_step_s if dt_s is None else float(dt_s)
        u = np.ascontiguousarray(phase_voltage_series_v, dtype=np.float64)
        if u.ndim != 2 or u.shape[1] != self.n_actuators:
            raise SimulationError(
                f'voltage series has shape {u.shape}, expected (n_steps, {self.n_actuators})')
        if not np.all(np.isfinite(u)):
            raise SimulationError('voltage series contains NaN or inf')
        self._check(dt, u[0] if len(u) else np.zeros(self.n_actuators))
        n = u.shape[0]
        rec_r = np.empty((n, 4))
        rec_a = np.empty((n, self.n_actuators, len(TRACE_ACTUATOR_FIELDS)))
        rec_p = np.empty(n)
        motor_run(self.model(dt), self._data, u, rec_r, rec_a, rec_p)
        if n:
            fill_snapshot(u[-1].copy(), self._data)
        trace = {'time_s': rec_r[:, 0], 'rotor_angle_rad': rec_r[:, 1],
                 'rotor_speed_radps': rec_r[:, 2], 'rotor_torque_nm': rec_r[:, 3],
                 'penetration_m': rec_p}
        for i, name in enumerate(TRACE_ACTUATOR_FIELDS):
            trace[name] = rec_a[:, :, i]
        return trace

    @property
    def state(self) -> MotorState:
        """Return a copy of the current state."""
        return self._snapshot()

    def energy(self) -> EnergyLedger:
        """Return the energy ledger since the last reset."""
        st = self._data.st[0]
        stored = float(np.sum(act.stored_energy_j(self._data.v, self.config.actuator)))
        summed = {f: float(st[f]) for f in (
            'electrical_input_j', 'resistive_loss_j', 'leakage_loss_j', 'contact_work_j',
            'friction_loss_j', 'load_work_j', 'strip_work_j', 'contact_loss_j')}
        return EnergyLedger(
            electrical_stored_j=stored,
            rotor_kinetic_j=0.5 * self.rotor_mass.polar_inertia_kg_m2 * st['omega_radps'] ** 2,
            **summed)

    # -- geometry ----------------------------------------------------------------------
    def tip_positions_m(self) -> np.ndarray:
        """Return the strip tip positions (N, 2) in the motor plane."""
        return self._data.pos[:, -1].copy()

    def contacts(self) -> list['Contact']:
        """Return the last step's contacts that carry force (:class:`Contact`, motor frame)."""
        d = self._data
        nt = self.config.rotor.n_teeth
        out = []
        for lst, m in ((d.contacts, int(d.n_contacts[0])),
                       (d.work.proj, int(d.st[0]['projection_contacts']))):
            for c in range(m):
                f = lst.c_f[c]
                if f[0] == 0.0 and f[1] == 0.0:
                    continue
                kind, tooth = decode_key(int(lst.c_key[c]), nt)
                out.append(Contact(strip=int(lst.c_k[c]), kind=kind, tooth=tooth,
                                   point_m=lst.c_x[c].copy(), force_n=f.copy(),
                                   normal=lst.c_n[c].copy()))
        return out

    def shape_at(self, s: np.ndarray) -> StripShape:
        """Return the :class:`.kinematics.StripShape` of stations ``s`` (m from the clamp)."""
        sm = self.strip_model
        return build_shape(s, sm.midline_rows, sm.element_edges_m,
                           sm.static_curvature_response)

    @property
    def modal_coordinates(self) -> np.ndarray:
        """Return a copy of the strips' modal coordinates q, shape (N, n_dofs)."""
        return np.array(self._data.q)

    def strip_centerlines(self, n_points: int = 13) -> np.ndarray:
        """Return the deformed strip mid-lines (N, n_points, 3) in the motor frame (m).

        ``n_points`` stations equally spaced in arc length from clamp to tip, with the
        kinematics the contact model uses (:mod:`.kinematics`); z = 0 is the mid-plane.
        """
        if isinstance(n_points, bool) or not isinstance(n_points, (int, np.integer)) \
                or not 2 <= n_points <= 100000:
            raise SimulationError(f'n_points = {n_points!r} must be an integer in [2, 1e5]')
        shape = self._centerline_shapes.get(int(n_points))
        if shape is None:
            s = np.linspace(0.0, self.config.actuator.geometry.length_m, int(n_points))
            shape = self._centerline_shapes[int(n_points)] = self.shape_at(s)
        pos, _, tau = self.midlines_at(shape)
        out = np.zeros((self.n_actuators, shape.s.size, 3))
        for k in range(self.n_actuators):
            # the axial compression under the last contact forces (tiny: s / (E A) F)
            stretch = (np.minimum.outer(shape.s, self._base.shape.s) @ self._data.axial[k]
                       / self._ea)
            out[k, :, :2] = pos[k] + stretch[:, None] * tau[k]
        return out

    def midlines_at(self, shape: StripShape) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return the strips' mid-line points, normals, tangents (N, n, 2) at ``shape``.

        The kinematics the contact model uses (:func:`.kinematics.place_strip`), at the
        stations of ``shape`` (from :meth:`shape_at`), without the axial stretch.
        """
        b = self._base
        n_act = self.n_actuators
        pos = np.empty((n_act, shape.s.size, 2))
        nu = np.empty_like(pos)
        tau = np.empty_like(pos)
        vals = np.empty(shape.lin_t.shape[1])
        ang = np.empty((n_act, 4, shape.pc.size))
        f = self._data.faults
        for k in range(n_act):
            kap = float(f.stuck_kappa[k] if f.stuck[k] else b.polarity[k] * self._data.y[k])
            place_strip(kap, self._data.q, k, shape, b.clamp, b.e_dir, b.n_dir, pos, nu, tau,
                        vals, ang)
        return pos, nu, tau

    def strip_triangles(self) -> list[np.ndarray]:
        """Return per actuator the deformed strip surface as (T, 3, 3) triangles (motor frame)."""
        from .render import strip_triangles
        return strip_triangles(self)

    def rotor_triangles(self) -> np.ndarray:
        """Return the rotor (hub and teeth) as (T, 3, 3) triangles in the ROTOR frame."""
        from .render import rotor_triangles
        return rotor_triangles(self.config)


_F64 = np.dtype(np.float64)


def simulator_started_clear(config: MotorConfig, *, max_shift_deg: int = 60,
                            strip_model: StripModel | None = None,
                            cache_dir: str | None = None) -> MotorSimulator:
    """Return a simulator of ``config`` started at the nearest clear rotor angle.

    ``config``'s own initial angle if the strips are clear of the rotor there, else the
    nearest whole-degree shift of it (+1, -1, +2, ...) up to ``max_shift_deg``; past that
    the last :class:`StartInsideRotorError`. For studies and windows over the geometry,
    where a tilt or a tooth size moves the rotor into the resting strips.
    """
    import dataclasses

    last: StartInsideRotorError | None = None
    for step in [0] + [s * k for k in range(1, max_shift_deg + 1) for s in (1, -1)]:
        dyn = dataclasses.replace(config.rotor_dynamics, initial_angle_rad=(
            config.rotor_dynamics.initial_angle_rad + math.radians(step)))
        try:
            return MotorSimulator(dataclasses.replace(config, rotor_dynamics=dyn),
                                  strip_model=strip_model, cache_dir=cache_dir)
        except StartInsideRotorError as exc:
            last = exc
    assert last is not None
    raise last

