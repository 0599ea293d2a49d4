"""The IPMC motor: four actuators, FEM-reduced strips, whole-strip contact, a rigid rotor.

Planar model in the motor frame: z is the rotor axis, the rotor centre is the origin, angles
are counter-clockwise about +z. Each strip k is clamped at radius ``clamp_radius_m`` and
angle ``theta_k``; its undeformed axis ``e_k`` points at the rotor centre, turned by the tilt
``alpha_k``; its bending direction ``n_k = R(-90 deg) e_k``. The electrical curvature
``y_k`` of eq (5) bends it by the geometric curvature ``kappa_k = p_k y_k`` towards ``n_k``
(``p_k = +-1`` the mounting polarity); :mod:`.kinematics` gives its deformed mid-line.

The constant model (:class:`MotorModel`, one per time step) is kept apart from the changing
data (:class:`MotorData`), as MuJoCo's ``step(model, data)``. One step of length h
(:func:`motor_step`, compiled):

1. Electrochemistry and curvature lag of every actuator: Heun (``actuator.heun_step``).
2. Free prediction: each strip's reduced modal state advanced by backward Euler under its
   eigen-curvature with no contact force (``reduced.modal_predict``), its contact
   stations placed by the kinematics; the rotor advanced under viscous and regularised
   Coulomb friction and the load (implicit Euler).
3. Contact (:mod:`.contact`), found at the start of the step (no penetration there, every
   normal well defined) and carried to its end by the free motion: every station and every
   segment of every strip, with its
   half-thickness, against both flanks, the top face and the corners of every tooth and
   against the hub. The end-of-step gaps and slips are linear in the contact forces,
   ``g = g0 + W f``, through each strip's one-step compliance *at the contact stations*
   (the reduced model holds the FEM's static point compliance there exactly), the
   section's axial compliance and the rotor's implicit response; the force acts along the
   contact normal of the deformed configuration and bends the strip through its
   component on the deformed strip normal. The unilateral contact with Coulomb friction
   (stick and slip) is a linear complementarity problem (:mod:`.lcp`): first the previous
   step's contact states are tried and checked, else Lemke's method solves it exactly.
4. Commit: the rotor turns under the contact torque; the strips take the contact forces;
   the deepest penetration of the committed configuration is measured over every station
   and segment (it is reported, and the tests hold it below 1 um); where it exceeds
   :data:`PROJECTION_TOLERANCE_M`, a frictionless push-out at the committed configuration.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
from numba import njit

from . import actuator as act
from .actuator import heun_step
from .contact import (
    G_HALF,
    G_HH,
    G_MARGIN,
    G_NT,
    G_PSI0,
    G_RHUB,
    G_RTIP,
    G_SIZE,
    bounding_radius,
    find_contacts,
)
from .errors import ConfigError, SimulationError
from .fem import rotor_mass_properties
from .kinematics import StripShape, build_shape, place_strip, strip_jacobian
from .lcp import (
    OPEN,
    STICK,
    active_set,
    classify,
    friction_lcp,
    lemke,
    projected_gauss_seidel,
)
from .motor_config import (  # noqa: F401  (re-exported: the motor's public names)
    ContactParams,
    DriveDefaults,
    MotorConfig,
    RotorDynamics,
    StatorGeometry,
    available_configs,
    config_from_mapping,
    load_motor_config,
    models_dir,
)
from .motor_state import EnergyLedger, MotorState, _new_state
from .reduced import StripModel, modal_commit, modal_predict

#: The invariant: no strip ever deeper than this into the rotor (m). The contact model
#: holds it (tests, benchmarks); sim_node warns and characterisation refuses beyond it.
PENETRATION_LIMIT_M = 1.0e-6
#: Contact candidates are kept within this distance of touching (m); it bounds how far a
#: step's contact forces may move a point that was not a candidate.
CONTACT_MARGIN_M = 2.0e-4
#: Largest spacing of the contact stations along the strip (m): the mid-line between two
#: stations departs from their chord by at most kappa ds^2 / 8 (0.19 um at the 9.4 1/m of
#: 1 V, 0.54 um at the 27 1/m where eq 8 ends).
STATION_SPACING_M = 4.0e-4
MAX_STATIONS = 32
MAX_CONTACTS = 48
MAX_PIVOTS = 400
PGS_SWEEPS = 500
ACTIVE_SET_ITERATIONS = 12
REGULARISATION = 1e-9
#: A committed configuration that still penetrates deeper than this (m) gets a projection.
PROJECTION_TOLERANCE_M = 5.0e-8

# scalars of MotorData.st
(S_PHI, S_OMEGA, S_TIME, S_TORQUE, S_LOAD, S_E_IN, S_E_R, S_E_Y, S_W_C, S_W_F, S_W_L,
 S_W_S, S_E_CL, S_PEN, S_PEN_MAX, S_N_CONTACT, S_FAIL, S_LEMKE, S_REGION, S_STEPS,
 S_PROJ, S_PROJ_N) = range(22)
S_SIZE = 22
# rotor vector of MotorModel.rotor
R_J, R_B, R_COUL, R_EPS, R_RES, R_MU = range(6)
R_SIZE = 6
# per-actuator outputs
O_CURRENT, O_TIP, O_TIPVEL, O_FORCE = 0, 1, 2, 3
O_SIZE = 4

TRACE_ACTUATOR_FIELDS = ('input_voltage_v', 'current_a', 'polymer_voltage_v', 'curvature_1pm',
                         'tip_deflection_m', 'contact_force_n', 'tip_velocity_mps')


class MotorModel(NamedTuple):
    """The constant part of a motor at one time step (arrays, SI units)."""

    h: float                  # time step (s)
    pa: np.ndarray            # actuator coefficients (actuator.ActuatorParams.coefficients)
    polarity: np.ndarray      # (N,) mounting polarity p_k
    clamp: np.ndarray         # (N, 2) clamp points
    e_dir: np.ndarray         # (N, 2) undeformed strip axes
    n_dir: np.ndarray         # (N, 2) bending directions
    shape: StripShape         # the contact stations (arc length from the clamp) and their
    #                           mid-line quadrature (kinematics.StripShape)
    g_curv: np.ndarray        # (nr,) modal load of a unit curvature
    pq: np.ndarray            # (nr,) backward-Euler update per mode
    pv: np.ndarray
    inv_s: np.ndarray
    c_ax: np.ndarray          # (Nc, Nc) axial compliance at the stations (m/N)
    geo: np.ndarray           # rotor outline for the contact (contact.G_*)
    rotor: np.ndarray         # rotor and contact constants (R_*)


class MotorData(NamedTuple):
    """The changing part of a motor (mutated in place by the compiled step)."""

    v: np.ndarray             # (N,) polymer voltages
    y: np.ndarray             # (N,) curvatures (eq 5)
    q: np.ndarray             # (N, nr) modal coordinates
    qd: np.ndarray            # (N, nr) modal rates
    pos: np.ndarray           # (N, Nc, 2) committed station positions
    nu: np.ndarray            # (N, Nc, 2) strip normals at the stations
    tau: np.ndarray           # (N, Nc, 2) strip tangents at the stations
    st: np.ndarray            # scalars S_*
    out: np.ndarray           # (N, O_SIZE) per-actuator outputs
    warm_key: np.ndarray      # (MAX_CONTACTS,) contact identities of the last step
    warm_status: np.ndarray   # (MAX_CONTACTS,) their states (lcp.OPEN, STICK, SLIP_*)
    n_warm: np.ndarray        # (1,) how many
    contacts: 'Contacts'      # the last step's contact candidates and their forces
    n_contacts: np.ndarray    # (1,) contacts of the last step (with or without force)
    snap: np.ndarray          # (7, N) the MotorState rows
    axial: np.ndarray         # (N, Nc) axial (tangential) contact loads of the last step (N)
    work: 'Work'              # scratch arrays of the step (no allocation per step)


class Work(NamedTuple):
    """Scratch arrays of :func:`motor_step`, allocated once per reset."""

    i_start: np.ndarray
    yv_start: np.ndarray
    kappa: np.ndarray
    q_free: np.ndarray
    pos_f: np.ndarray
    nu_f: np.ndarray
    tau_f: np.ndarray
    pos_prev: np.ndarray
    dirs: np.ndarray
    arm: np.ndarray
    has: np.ndarray
    jac: np.ndarray
    gen: np.ndarray
    axl: np.ndarray
    w: np.ndarray
    g0: np.ndarray
    s0: np.ndarray
    status: np.ndarray
    ln: np.ndarray
    lt: np.ndarray
    fmod: np.ndarray
    fx_sum: np.ndarray
    fy_sum: np.ndarray
    tip_prev: np.ndarray
    has_force: np.ndarray
    q_prev: np.ndarray
    q_base: np.ndarray
    proj: 'Contacts'


class Contacts(NamedTuple):
    """A list of contact candidates (contact.find_contacts) and their forces."""

    c_k: np.ndarray
    c_i: np.ndarray
    c_w: np.ndarray
    c_n: np.ndarray
    c_x: np.ndarray
    c_g: np.ndarray
    c_key: np.ndarray
    c_f: np.ndarray


def new_contacts(mc: int) -> Contacts:
    """Allocate a contact list of ``mc`` entries."""
    return Contacts(c_k=np.zeros(mc, dtype=np.int64), c_i=np.zeros((mc, 2), dtype=np.int64),
                    c_w=np.zeros((mc, 2)), c_n=np.zeros((mc, 2)), c_x=np.zeros((mc, 2)),
                    c_g=np.zeros(mc), c_key=np.zeros(mc, dtype=np.int64),
                    c_f=np.zeros((mc, 2)))


def new_work(n: int, n_st: int, nr: int, mc: int) -> Work:
    """Allocate the scratch arrays for n strips, n_st stations, nr modes, mc contacts."""
    return Work(
        i_start=np.zeros(n), yv_start=np.zeros(n), kappa=np.zeros(n),
        q_free=np.zeros((n, nr)), pos_f=np.zeros((n, n_st, 2)), nu_f=np.zeros((n, n_st, 2)),
        tau_f=np.zeros((n, n_st, 2)), pos_prev=np.zeros((n, n_st, 2)),
        dirs=np.zeros((2 * mc, 2)), arm=np.zeros(2 * mc), has=np.zeros(n, dtype=np.bool_),
        jac=np.zeros((n, n_st, nr, 2)), gen=np.zeros((2 * mc, nr)), axl=np.zeros((2 * mc, 2)),
        w=np.zeros((2 * mc, 2 * mc)), g0=np.zeros(mc), s0=np.zeros(mc),
        status=np.zeros(mc, dtype=np.int64), ln=np.zeros(mc), lt=np.zeros(mc),
        fmod=np.zeros((n, nr)), fx_sum=np.zeros(n),
        fy_sum=np.zeros(n), tip_prev=np.zeros(n), has_force=np.zeros(n, dtype=np.bool_),
        q_prev=np.zeros((n, nr)), q_base=np.zeros((n, nr)), proj=new_contacts(mc))


@njit(cache=True)
def _zero(a: np.ndarray) -> None:
    """Zero a C-contiguous array in place (a flat loop: no views, no reference counts)."""
    flat = a.reshape(a.size)
    for i in range(flat.size):
        flat[i] = 0.0


@njit(cache=True)
def _copy(src: np.ndarray, dst: np.ndarray) -> None:
    """Copy one C-contiguous array into another of the same size."""
    fs = src.reshape(src.size)
    fd = dst.reshape(dst.size)
    for i in range(fs.size):
        fd[i] = fs[i]


@njit(cache=True, inline='always')
def _place_strip(model: MotorModel, k: int, q: np.ndarray, kappa: float, pos: np.ndarray,
                 nu: np.ndarray, tau: np.ndarray) -> None:
    """Station positions of strip k for modal coordinates ``q`` and curvature ``kappa``."""
    place_strip(kappa, q, k, model.shape, model.clamp, model.e_dir, model.n_dir, pos, nu, tau)


@njit(cache=True, inline='always')
def _axial_stretch(c_ax: np.ndarray, axial: np.ndarray, k: int, tau: np.ndarray,
                   pos: np.ndarray) -> None:
    """Add the section's axial compliance to strip k: ``tau_i sum_j c_ij A_j``."""
    n = axial.shape[1]
    for j in range(n):
        if axial[k, j] != 0.0:
            for i in range(n):
                d = c_ax[i, j] * axial[k, j]
                pos[k, i, 0] += d * tau[k, i, 0]
                pos[k, i, 1] += d * tau[k, i, 1]


@njit(cache=True, inline='always')
def _deepest(pos: np.ndarray, phi: float, model: MotorModel, data: MotorData) -> float:
    """Deepest penetration of a configuration (records no contact)."""
    c = data.contacts
    _, deepest = find_contacts(pos, phi, model.geo, 0, c.c_k, c.c_i, c.c_w, c.c_n, c.c_x,
                               c.c_g, c.c_key)
    return deepest


@njit(cache=True, inline='always')
def _assemble(model: MotorModel, wk: 'Work', m: int, n_dirs: int, c_k: np.ndarray,
              c_i: np.ndarray, c_w: np.ndarray, c_n: np.ndarray, c_x: np.ndarray,
              kappa: np.ndarray, nu: np.ndarray, tau: np.ndarray, beta: float) -> None:
    """Fill ``wk.dirs``, ``wk.arm``, ``wk.gen``, ``wk.axl`` and the Delassus matrix ``wk.w``.

    Rows 0..m-1 are the contact normals, rows m..2m-1 (``n_dirs = 2``) the tangents; ``gen``
    holds each row's modal coefficients ``d . dp/dq`` at the contact point, ``axl`` its
    share along the strip's tangent per station weight.
    """
    # tuple fields read once (each read in a loop would cost reference counts)
    M_c_ax = model.c_ax
    M_e_dir = model.e_dir
    M_g_curv = model.g_curv
    M_inv_s = model.inv_s
    M_n_dir = model.n_dir
    M_shape = model.shape
    W_arm = wk.arm
    W_axl = wk.axl
    W_dirs = wk.dirs
    W_gen = wk.gen
    W_has = wk.has
    W_jac = wk.jac
    W_w = wk.w
    n_act = kappa.size
    nr = M_g_curv.size
    dirs, arm, gen, axl, has, jac = W_dirs, W_arm, W_gen, W_axl, W_has, W_jac
    nrow = n_dirs * m
    for r in range(m):
        dirs[r, 0] = c_n[r, 0]
        dirs[r, 1] = c_n[r, 1]
        dirs[m + r, 0] = -c_n[r, 1]
        dirs[m + r, 1] = c_n[r, 0]
    for r in range(nrow):
        c = r if r < m else r - m
        arm[r] = c_x[c, 0] * dirs[r, 1] - c_x[c, 1] * dirs[r, 0]
    has[:] = False
    for c in range(m):
        has[c_k[c]] = True
    for k in range(n_act):
        if has[k]:
            strip_jacobian(kappa[k], k, M_shape, M_e_dir, M_n_dir, nu, jac)
    gen[:nrow] = 0.0
    axl[:nrow] = 0.0
    for r in range(nrow):
        c = r if r < m else r - m
        k = c_k[c]
        for a in range(2):
            i = c_i[c, a]
            wa = c_w[c, a]
            if wa == 0.0:
                continue
            for mm in range(nr):
                gen[r, mm] += wa * (dirs[r, 0] * jac[k, i, mm, 0] + dirs[r, 1] * jac[k, i, mm, 1])
            axl[r, a] = wa * (dirs[r, 0] * tau[k, i, 0] + dirs[r, 1] * tau[k, i, 1])
    w = W_w
    for r in range(nrow):
        cr = r if r < m else r - m
        for s in range(r, nrow):
            cs = s if s < m else s - m
            acc = beta * arm[r] * arm[s]
            if c_k[cr] == c_k[cs]:
                for mm in range(nr):
                    acc += gen[r, mm] * gen[s, mm] * M_inv_s[mm]
                for a in range(2):
                    i = c_i[cr, a]
                    for b in range(2):
                        acc += axl[r, a] * axl[s, b] * M_c_ax[i, c_i[cs, b]]
            w[r, s] = acc
            w[s, r] = acc
    # a contact compliance far below the strips' and the rotor's: two nearly coincident
    # contacts (a station on a flank beside the corner that touches the next segment) keep
    # the problem positive definite, at a cost of REGULARISATION * |W| * force (< 1e-12 m)
    dmax = 0.0
    for r in range(nrow):
        dmax = max(dmax, w[r, r])
    for r in range(nrow):
        w[r, r] += REGULARISATION * dmax


@njit(cache=True, inline='always')
def _apply(model: MotorModel, data: MotorData, wk: 'Work', m: int, n_dirs: int,
           ln: np.ndarray, lt: np.ndarray, c_k: np.ndarray, c_i: np.ndarray,
           c_w: np.ndarray, tau: np.ndarray, c_f: np.ndarray) -> float:
    """Add contact forces to the strips; return their torque on the rotor.

    ``ln`` (normal) and ``lt`` (tangential) go into the strips' modal forces ``wk.fmod``,
    axial loads ``data.axial`` and resultants; ``c_f`` receives each contact's force on the
    strip.
    """
    # tuple fields read once (each read in a loop would cost reference counts)
    D_axial = data.axial
    M_g_curv = model.g_curv
    W_arm = wk.arm
    W_dirs = wk.dirs
    W_fmod = wk.fmod
    W_fx_sum = wk.fx_sum
    W_fy_sum = wk.fy_sum
    W_gen = wk.gen
    W_has_force = wk.has_force
    nr = M_g_curv.size
    dirs, arm, gen = W_dirs, W_arm, W_gen
    torque = 0.0
    for c in range(m):
        k = c_k[c]
        t_share = lt[c] if n_dirs == 2 else 0.0
        fx = ln[c] * dirs[c, 0] + t_share * dirs[m + c, 0]
        fy = ln[c] * dirs[c, 1] + t_share * dirs[m + c, 1]
        c_f[c, 0] = fx
        c_f[c, 1] = fy
        if fx == 0.0 and fy == 0.0:
            continue
        torque -= ln[c] * arm[c] + t_share * arm[m + c]
        W_fx_sum[k] += fx
        W_fy_sum[k] += fy
        W_has_force[k] = True
        for a in range(2):
            i = c_i[c, a]
            D_axial[k, i] += c_w[c, a] * (fx * tau[k, i, 0] + fy * tau[k, i, 1])
        for mm in range(nr):
            W_fmod[k, mm] += ln[c] * gen[c, mm]
            if n_dirs == 2:
                W_fmod[k, mm] += t_share * gen[m + c, mm]
    return torque


@njit(cache=True, inline='always')
def _contact_displacement(c: int, k: int, c_i: np.ndarray, c_w: np.ndarray, pos_a: np.ndarray,
                          pos_b: np.ndarray) -> tuple[float, float]:
    """Displacement of contact c's point on strip k from configuration a to b."""
    dx = 0.0
    dy = 0.0
    for a in range(2):
        i = c_i[c, a]
        dx += c_w[c, a] * (pos_b[k, i, 0] - pos_a[k, i, 0])
        dy += c_w[c, a] * (pos_b[k, i, 1] - pos_a[k, i, 1])
    return dx, dy


@njit(cache=True, inline='always')
def _contact_work(data: MotorData, m: int, c_k: np.ndarray, c_i: np.ndarray,
                  c_w: np.ndarray, c_x: np.ndarray, c_f: np.ndarray, pos_prev: np.ndarray,
                  dphi: float) -> None:
    """Add the strips' work at the contacts and the contacts' loss over the step."""
    # tuple fields read once (each read in a loop would cost reference counts)
    D_pos = data.pos
    D_st = data.st
    st = D_st
    for c in range(m):
        fx = c_f[c, 0]
        fy = c_f[c, 1]
        if fx == 0.0 and fy == 0.0:
            continue
        dx, dy = _contact_displacement(c, c_k[c], c_i, c_w, pos_prev, D_pos)
        st[S_W_S] -= fx * dx + fy * dy
        # relative displacement, strip point less tooth point (dphi z x x)
        st[S_E_CL] -= fx * (dx + dphi * c_x[c, 1]) + fy * (dy - dphi * c_x[c, 0])


@njit(cache=True, inline='always')
def _commit_strips(model: MotorModel, data: MotorData, wk: 'Work', q_base: np.ndarray,
                   q_prev: np.ndarray, kappa: np.ndarray, only_forced: bool) -> None:
    """Strip states from ``q_base`` and the modal forces; place the strips with forces."""
    # tuple fields read once (each read in a loop would cost reference counts)
    D_axial = data.axial
    D_nu = data.nu
    D_pos = data.pos
    D_q = data.q
    D_qd = data.qd
    D_tau = data.tau
    M_c_ax = model.c_ax
    M_h = model.h
    M_inv_s = model.inv_s
    W_fmod = wk.fmod
    W_has_force = wk.has_force
    W_nu_f = wk.nu_f
    W_pos_f = wk.pos_f
    W_tau_f = wk.tau_f
    h = M_h
    for k in range(kappa.size):
        if only_forced and not W_has_force[k]:
            continue
        modal_commit(M_inv_s, q_base, W_fmod, q_prev, k, h, D_q, D_qd)
        if W_has_force[k]:
            _place_strip(model, k, D_q, kappa[k], D_pos, D_nu, D_tau)
            _axial_stretch(M_c_ax, D_axial, k, D_tau, D_pos)
        else:       # no contact force: the free prediction is the step
            for i in range(D_pos.shape[1]):
                for a in range(2):
                    D_pos[k, i, a] = W_pos_f[k, i, a]
                    D_nu[k, i, a] = W_nu_f[k, i, a]
                    D_tau[k, i, a] = W_tau_f[k, i, a]


@njit(cache=True)
def motor_step(model: MotorModel, data: MotorData, u_in: np.ndarray) -> None:
    """Advance the whole motor one step (see the module docstring)."""
    wk = data.work
    # tuple fields read once (each read in a loop would cost reference counts)
    D_axial = data.axial
    D_c_f = data.contacts.c_f
    D_c_g = data.contacts.c_g
    D_c_i = data.contacts.c_i
    D_c_k = data.contacts.c_k
    D_c_key = data.contacts.c_key
    D_c_n = data.contacts.c_n
    D_c_w = data.contacts.c_w
    D_c_x = data.contacts.c_x
    D_n_contacts = data.n_contacts
    D_n_warm = data.n_warm
    D_nu = data.nu
    D_out = data.out
    D_pos = data.pos
    D_q = data.q
    D_qd = data.qd
    D_st = data.st
    D_tau = data.tau
    D_v = data.v
    D_warm_key = data.warm_key
    D_warm_status = data.warm_status
    D_y = data.y
    M_clamp = model.clamp
    M_g_curv = model.g_curv
    M_geo = model.geo
    M_h = model.h
    M_inv_s = model.inv_s
    M_n_dir = model.n_dir
    M_pa = model.pa
    M_polarity = model.polarity
    M_pq = model.pq
    M_pv = model.pv
    M_rotor = model.rotor
    M_shape = model.shape
    W_fmod = wk.fmod
    W_fx_sum = wk.fx_sum
    W_fy_sum = wk.fy_sum
    W_g0 = wk.g0
    W_has_force = wk.has_force
    W_i_start = wk.i_start
    W_kappa = wk.kappa
    W_ln = wk.ln
    W_lt = wk.lt
    W_nu_f = wk.nu_f
    W_pos_f = wk.pos_f
    W_pos_prev = wk.pos_prev
    W_proj = wk.proj
    W_q_base = wk.q_base
    W_q_free = wk.q_free
    W_q_prev = wk.q_prev
    W_s0 = wk.s0
    W_status = wk.status
    W_tau_f = wk.tau_f
    W_tip_prev = wk.tip_prev
    W_w = wk.w
    W_yv_start = wk.yv_start
    h = M_h
    pa = M_pa
    rp = M_rotor
    st = D_st
    v = D_v
    y = D_y
    n_act = v.shape[0]
    n_st = M_shape.s.size
    res = rp[R_RES]
    inv_r = 1.0 / res
    # 1. electrical (current at both ends of the step for the energy ledger)
    for k in range(n_act):
        W_i_start[k] = (u_in[k] - v[k]) * inv_r
        W_yv_start[k] = act._leakage(v[k], pa) * v[k]
    heun_step(v, y, u_in, h, pa)
    for k in range(n_act):
        i_end = (u_in[k] - v[k]) * inv_r
        D_out[k, O_CURRENT] = i_end
        st[S_E_IN] += 0.5 * h * u_in[k] * (W_i_start[k] + i_end)
        st[S_E_R] += 0.5 * h * res * (W_i_start[k] ** 2 + i_end ** 2)
        st[S_E_Y] += 0.5 * h * (W_yv_start[k] + act._leakage(v[k], pa) * v[k])
    # 2. free prediction: strips ...
    kappa, q_free, pos_f, nu_f, tau_f = W_kappa, W_q_free, W_pos_f, W_nu_f, W_tau_f
    for k in range(n_act):
        kappa[k] = M_polarity[k] * y[k]
        modal_predict(M_pq, M_pv, M_inv_s, M_g_curv, D_q, D_qd, k,
                      kappa[k], q_free)
        _place_strip(model, k, q_free, kappa[k], pos_f, nu_f, tau_f)
    # ... and the rotor (implicit viscous + regularised Coulomb, load)
    omega = st[S_OMEGA]
    b_eff = rp[R_B] + rp[R_COUL] / max(abs(omega), rp[R_EPS])
    j_eff = rp[R_J] + h * b_eff
    load = st[S_LOAD]
    omega_free = (rp[R_J] * omega - h * load) / j_eff
    phi0 = st[S_PHI]
    dphi_free = h * omega_free
    beta = h * h / j_eff
    # 3. contact candidates at the start of the step (a configuration without penetration,
    # so that every normal is well defined), their gaps and slips carried to the end of the
    # step by the free motion of the strip point less that of the tooth point
    c_k, c_i, c_w, c_n, c_x = D_c_k, D_c_i, D_c_w, D_c_n, D_c_x
    m, _ = find_contacts(D_pos, phi0, M_geo, MAX_CONTACTS, c_k, c_i, c_w, c_n, c_x, D_c_g,
                         D_c_key)
    D_n_contacts[0] = m
    mu = rp[R_MU]
    g0 = W_g0[:m]
    s0 = W_s0[:m]
    closing = False                     # none closing: no force, no solve
    for c in range(m):
        dx, dy = _contact_displacement(c, c_k[c], c_i, c_w, D_pos, pos_f)
        dx += dphi_free * c_x[c, 1]     # less the tooth point's free motion, dphi (z x x)
        dy -= dphi_free * c_x[c, 0]
        g0[c] = D_c_g[c] + dx * c_n[c, 0] + dy * c_n[c, 1]
        s0[c] = -dx * c_n[c, 1] + dy * c_n[c, 0]
        if g0[c] < 0.0:
            closing = True
    status = W_status[:m]
    ln = W_ln[:m]
    lt = W_lt[:m]
    ln[:] = 0.0
    lt[:] = 0.0
    status[:] = OPEN
    if closing:
        _assemble(model, wk, m, 2, c_k, c_i, c_w, c_n, c_x, kappa, nu_f, tau_f, beta)
        w = W_w[:2 * m, :2 * m]
        # solve: the last step's contact states first, else Lemke, else Gauss-Seidel
        n_warm = D_n_warm[0]
        for c in range(m):
            guess = OPEN if g0[c] > 0.0 else STICK
            for r in range(n_warm):
                if D_warm_key[r] == D_c_key[c]:
                    guess = D_warm_status[r]
                    break
            status[c] = guess
        sol_n, sol_t, ok = active_set(w, g0, s0, mu, m, status, 1e-12, ACTIVE_SET_ITERATIONS)
        if not ok:
            st[S_LEMKE] += 1.0
            sol_n, sol_t, ok = friction_lcp(w, g0, s0, mu, m, MAX_PIVOTS)
            if not ok:
                sol_n[:] = 0.0
                sol_t[:] = 0.0
                if projected_gauss_seidel(w, g0, s0, mu, m, sol_n, sol_t, PGS_SWEEPS) > 1e-9:
                    st[S_FAIL] += 1.0
        classify(w, g0, s0, mu, m, sol_n, sol_t, status)
        ln[:] = sol_n
        lt[:] = sol_t
    active = 0
    for c in range(m):
        D_warm_key[c] = D_c_key[c]
        D_warm_status[c] = status[c]
        if ln[c] > 0.0:
            active += 1
    D_n_warm[0] = m
    st[S_N_CONTACT] = active
    # 4. commit: forces onto the strips and the rotor
    _zero(W_fmod)
    _zero(D_axial)
    for k in range(n_act):
        W_fx_sum[k] = 0.0
        W_fy_sum[k] = 0.0
        W_has_force[k] = False
    torque = _apply(model, data, wk, m, 2, ln, lt, c_k, c_i, c_w, tau_f, D_c_f)
    _copy(D_pos, W_pos_prev)
    _copy(D_q, W_q_prev)
    for k in range(n_act):
        W_tip_prev[k] = D_out[k, O_TIP]
    _commit_strips(model, data, wk, q_free, W_q_prev, kappa, False)
    omega_new = omega_free + h / j_eff * torque
    phi_new = phi0 + h * omega_new
    # 5. projection: where the committed configuration still penetrates (the linearised
    # gaps of a large correction), a frictionless push-out at the committed configuration
    # (the deepest penetration over every station and segment of every strip)
    p = W_proj
    _, pen = find_contacts(D_pos, phi_new, M_geo, 0, p.c_k, p.c_i, p.c_w, p.c_n, p.c_x,
                           p.c_g, p.c_key)
    m2 = 0
    if pen > PROJECTION_TOLERANCE_M:
        m2, _ = find_contacts(D_pos, phi_new, M_geo, MAX_CONTACTS, p.c_k, p.c_i,
                              p.c_w, p.c_n, p.c_x, p.c_g, p.c_key)
        if m2 > 0:
            st[S_PROJ] += 1.0
            _assemble(model, wk, m2, 1, p.c_k, p.c_i, p.c_w, p.c_n, p.c_x, kappa, D_nu,
                      D_tau, beta)
            z, ok = lemke(W_w[:m2, :m2].copy(), p.c_g[:m2].copy(), MAX_PIVOTS)
            if ok:
                _zero(W_fmod)
                for k in range(n_act):
                    W_has_force[k] = False
                torque2 = _apply(model, data, wk, m2, 1, z, z, p.c_k, p.c_i, p.c_w,
                                 D_tau, p.c_f)
                torque += torque2
                omega_new += h / j_eff * torque2
                phi_new = phi0 + h * omega_new
                _copy(D_q, W_q_base)
                _commit_strips(model, data, wk, W_q_base, W_q_prev, kappa, True)
                pen = _deepest(D_pos, phi_new, model, data)
            else:
                m2 = 0
    st[S_PROJ_N] = m2
    dphi = phi_new - phi0
    st[S_OMEGA] = omega_new
    st[S_PHI] = phi_new
    st[S_TORQUE] = torque
    st[S_W_C] += torque * dphi
    st[S_W_F] += h * b_eff * omega_new * omega_new
    st[S_W_L] += h * load * omega_new
    st[S_TIME] += h
    _contact_work(data, m, c_k, c_i, c_w, c_x, D_c_f, W_pos_prev, dphi)
    if m2 > 0:
        p = W_proj
        _contact_work(data, m2, p.c_k, p.c_i, p.c_w, p.c_x, p.c_f, W_pos_prev, dphi)
    # outputs
    tip = n_st - 1
    for k in range(n_act):
        d = ((D_pos[k, tip, 0] - M_clamp[k, 0]) * M_n_dir[k, 0]
             + (D_pos[k, tip, 1] - M_clamp[k, 1]) * M_n_dir[k, 1])
        D_out[k, O_TIP] = d
        D_out[k, O_TIPVEL] = (d - W_tip_prev[k]) / h
        D_out[k, O_FORCE] = math.sqrt(W_fx_sum[k] ** 2 + W_fy_sum[k] ** 2)
    rb = bounding_radius(M_geo) - M_geo[G_MARGIN]
    for k in range(n_act):
        if D_pos[k, 0, 0] ** 2 + D_pos[k, 0, 1] ** 2 <= rb * rb:
            st[S_REGION] += 1.0          # the strip left its contact region (see reset)
    st[S_PEN] = pen
    if pen > st[S_PEN_MAX]:
        st[S_PEN_MAX] = pen
    st[S_STEPS] += 1.0


@njit(cache=True)
def fill_snapshot(u: np.ndarray, data: MotorData) -> None:
    """Fill the MotorState rows from the data."""
    # tuple fields read once (each read in a loop would cost reference counts)
    D_out = data.out
    D_snap = data.snap
    D_v = data.v
    D_y = data.y
    snap = D_snap
    for k in range(u.shape[0]):
        snap[0, k] = u[k]
        snap[1, k] = D_out[k, O_CURRENT]
        snap[2, k] = D_v[k]
        snap[3, k] = D_y[k]
        snap[4, k] = D_out[k, O_TIP]
        snap[5, k] = D_out[k, O_TIPVEL]
        snap[6, k] = D_out[k, O_FORCE]


@njit(cache=True)
def motor_hold(model: MotorModel, data: MotorData, u: np.ndarray, n_steps: int) -> bool:
    """Step ``n_steps`` with ``u`` held; fill the snapshot.

    False (and nothing done) if ``u`` is not finite.
    """
    for k in range(u.shape[0]):
        if not math.isfinite(u[k]):
            return False
    for _ in range(n_steps):
        motor_step(model, data, u)
    fill_snapshot(u, data)
    return True


@njit(cache=True)
def motor_run(model: MotorModel, data: MotorData, u_series: np.ndarray,
              rec_rotor: np.ndarray, rec_act: np.ndarray, rec_pen: np.ndarray) -> None:
    """Step through ``u_series`` (n_steps, N) and record every step."""
    # tuple fields read once (each read in a loop would cost reference counts)
    D_out = data.out
    D_st = data.st
    D_v = data.v
    D_y = data.y
    st = D_st
    for s in range(u_series.shape[0]):
        motor_step(model, data, u_series[s])
        rec_rotor[s, 0] = st[S_TIME]
        rec_rotor[s, 1] = st[S_PHI]
        rec_rotor[s, 2] = st[S_OMEGA]
        rec_rotor[s, 3] = st[S_TORQUE]
        rec_pen[s] = st[S_PEN]
        for k in range(D_v.shape[0]):
            rec_act[s, k, 0] = u_series[s, k]
            rec_act[s, k, 1] = D_out[k, O_CURRENT]
            rec_act[s, k, 2] = D_v[k]
            rec_act[s, k, 3] = D_y[k]
            rec_act[s, k, 4] = D_out[k, O_TIP]
            rec_act[s, k, 5] = D_out[k, O_FORCE]
            rec_act[s, k, 6] = D_out[k, O_TIPVEL]


# ---------------------------------------------------------------------------------------
# Simulator
# ---------------------------------------------------------------------------------------

#: The contact stations reach this far (m) beyond what the rotor outline, the strip's
#: half-thickness and the candidate margin need: a strip point at arc length s is never
#: nearer the rotor centre than ``|clamp| - s`` less its elastic stretch, far below this.
REGION_MARGIN_M = 5.0e-4


def contact_stations(config: MotorConfig) -> np.ndarray:
    """Return the contact stations (m from the clamp) of ``config``'s strips.

    Only the part of a strip that can come within reach of the rotor needs them: from
    ``s_min = |clamp| - (outline radius + half-thickness + margins)`` to the tip, at most
    :data:`STATION_SPACING_M` apart (at least 4, at most :data:`MAX_STATIONS`). The last
    station is the tip.
    """
    length = config.actuator.geometry.length_m
    reach = (math.hypot(config.rotor.tooth_tip_radius_m, 0.5 * config.rotor.tooth_length_m)
             + 0.5 * config.actuator.geometry.thickness_m + CONTACT_MARGIN_M + REGION_MARGIN_M)
    # (a strip that cannot reach the rotor at all still gets the stations of its tip end)
    s_min = max(0.0, min(config.stator.clamp_radius_m - reach, length - 3 * STATION_SPACING_M))
    span = length - s_min
    n = max(math.ceil(span / STATION_SPACING_M) + 1, 4)
    if n > MAX_STATIONS:
        raise ConfigError(
            f'{config.name}: {span * 1e3:.1f} mm of each strip can reach the rotor, more than '
            f'{MAX_STATIONS} contact stations {STATION_SPACING_M * 1e3:g} mm apart cover')
    s = np.linspace(s_min, length, n)
    if s[0] <= 0.0:
        s = np.linspace(length / n, length, n)
    return s


class Contact(NamedTuple):
    """A contact carrying force.

    ``strip`` (0-based); ``kind``: ``'tooth'`` (a station on a flank or the top face),
    ``'corner'`` (a tooth's top corner on the strip between two stations) or ``'hub'``;
    ``tooth`` (0-based, -1 for the hub); the point on the rotor surface and the force on
    the strip (motor frame, m and N).
    """

    strip: int
    kind: str
    tooth: int
    point_m: np.ndarray
    force_n: np.ndarray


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
        stations = tuple(float(x) for x in self.contact_stations_m)
        if strip_model is not None and strip_model.load_stations_m != stations:
            cache_dir = cache_dir or str(strip_model.cache_dir)
            strip_model = None
        self.strip_model = strip_model or StripModel.from_params(
            config.strip_geometry, config.mechanics, load_stations_m=stations,
            **({'cache_dir': cache_dir} if cache_dir else {}))
        sm = self.strip_model
        self.rotor_mass = rotor_mass_properties(config.rotor)
        n = self.n_actuators
        clamp = np.empty((n, 2))
        e_dir = np.empty((n, 2))
        n_dir = np.empty((n, 2))
        rc = config.stator.clamp_radius_m
        for k, (theta, tilt) in enumerate(zip(config.stator.actuator_angles_rad,
                                              config.stator.tilt_rad)):
            clamp[k] = rc * math.cos(theta), rc * math.sin(theta)
            ang = theta + math.pi + tilt
            e_dir[k] = math.cos(ang), math.sin(ang)
            n_dir[k] = e_dir[k, 1], -e_dir[k, 0]
        geom = config.actuator.geometry
        r = config.rotor
        geo = np.zeros(G_SIZE)
        geo[G_RHUB] = r.outer_radius_m
        geo[G_RTIP] = r.tooth_tip_radius_m
        geo[G_HALF] = 0.5 * r.tooth_length_m
        geo[G_NT] = r.n_teeth
        geo[G_PSI0] = config.rotor_dynamics.initial_angle_rad
        geo[G_HH] = 0.5 * geom.thickness_m
        geo[G_MARGIN] = CONTACT_MARGIN_M
        s = self.contact_stations_m
        ea = config.mechanics.material.youngs_modulus_pa * geom.width_m * geom.thickness_m
        self._ea = ea
        self._const = dict(
            pa=config.actuator.coefficients(),
            polarity=np.array(config.stator.polarity, dtype=np.float64),
            clamp=clamp, e_dir=e_dir, n_dir=n_dir,
            shape=build_shape(s, sm.midline_rows, sm.element_edges_m,
                              sm.static_curvature_response, points=1, split_elements=False),
            g_curv=np.ascontiguousarray(sm.curvature_load),
            c_ax=np.minimum.outer(s, s) / ea, geo=geo)
        self._models: dict[float, MotorModel] = {}
        self._load_torque = config.rotor_dynamics.load_torque_nm
        self._centerline_shapes: dict[int, StripShape] = {}
        self.reset()

    # -- parameters --------------------------------------------------------------------
    @property
    def load_torque_nm(self) -> float:
        """Return the external load torque (N m; positive resists positive rotation)."""
        return self._load_torque

    @load_torque_nm.setter
    def load_torque_nm(self, value: float) -> None:
        x = float(value)
        if not math.isfinite(x):
            raise SimulationError(f'load torque must be finite, got {value!r}')
        self._load_torque = x
        self._data.st[S_LOAD] = x

    def model(self, dt_s: float) -> MotorModel:
        """Return the constant model at step ``dt_s`` (built once per dt)."""
        dt = float(dt_s)
        entry = self._models.get(dt)
        if entry is None:
            c = self.config
            pq, pv, inv_s = self.strip_model.modal_step(dt)
            rotor = np.zeros(R_SIZE)
            rotor[R_J] = self.rotor_mass.polar_inertia_kg_m2
            rotor[R_B] = c.rotor_dynamics.viscous_friction_nms
            rotor[R_COUL] = c.rotor_dynamics.coulomb_friction_nm
            rotor[R_EPS] = c.rotor_dynamics.coulomb_velocity_epsilon_radps
            rotor[R_RES] = c.actuator.resistance_ohm
            rotor[R_MU] = c.contact.friction_coefficient
            entry = MotorModel(h=dt, pq=pq, pv=pv, inv_s=inv_s,
                               rotor=rotor, **self._const)
            self._models[dt] = entry
        return entry

    # -- state -------------------------------------------------------------------------
    def reset(self) -> None:
        """Return to the initial state: rest, no charge, rotor at its initial angle."""
        n = self.n_actuators
        nr = self.strip_model.n_dofs
        n_st = self.contact_stations_m.size
        mc = MAX_CONTACTS
        self._data = MotorData(
            v=np.zeros(n), y=np.zeros(n), q=np.zeros((n, nr)), qd=np.zeros((n, nr)),
            pos=np.zeros((n, n_st, 2)), nu=np.zeros((n, n_st, 2)), tau=np.zeros((n, n_st, 2)),
            st=np.zeros(S_SIZE), out=np.zeros((n, O_SIZE)),
            warm_key=np.zeros(mc, dtype=np.int64), warm_status=np.zeros(mc, dtype=np.int64),
            n_warm=np.zeros(1, dtype=np.int64), contacts=new_contacts(mc),
            n_contacts=np.zeros(1, dtype=np.int64), snap=np.zeros((7, n)),
            axial=np.zeros((n, n_st)), work=new_work(n, n_st, nr, mc))
        d = self._data
        d.st[S_LOAD] = self._load_torque
        model = self.model(self.config.time_step_s)
        for k in range(n):
            _place_strip(model, k, d.q, 0.0, d.pos, d.nu, d.tau)
        pen = _deepest(d.pos, 0.0, model, d)
        if pen > 0.0:
            raise ConfigError(
                f'{self.config.name}: at rest the strips reach {pen * 1e6:.1f} um into the '
                'rotor; change rotor.initial_angle_deg or the stator layout')
        self._u = d.snap[0]                # the applied voltages (row 0 of the snapshot)
        self._shape = (n,)
        self._kargs: dict[float, MotorModel] = {}
        fill_snapshot(self._u, d)

    @property
    def time_s(self) -> float:
        """Return the simulated time (s)."""
        return float(self._data.st[S_TIME])

    @property
    def penetration_m(self) -> float:
        """Return the deepest penetration of any strip into the rotor now (m)."""
        return float(self._data.st[S_PEN])

    @property
    def deepest_penetration_m(self) -> float:
        """Return the deepest penetration of any strip into the rotor since reset (m)."""
        return float(self._data.st[S_PEN_MAX])

    @property
    def contact_stats(self) -> dict[str, int]:
        """Return the contact counters since reset.

        Steps, contacts in force now, steps that needed Lemke's method, contact solves that
        failed, steps a strip left its contact region, steps that needed a projection.
        """
        st = self._data.st
        return {'steps': int(st[S_STEPS]), 'active_contacts': int(st[S_N_CONTACT]),
                'lemke_solves': int(st[S_LEMKE]), 'solver_failures': int(st[S_FAIL]),
                'region_exits': int(st[S_REGION]), 'projections': int(st[S_PROJ])}

    def _check(self, dt_s: float, u: Any) -> tuple[float, np.ndarray]:
        try:
            dt = float(dt_s)
        except (TypeError, ValueError):
            raise SimulationError(f'dt_s = {dt_s!r} is not a number') from None
        if not (math.isfinite(dt) and 0.0 < dt <= 0.01):
            raise SimulationError(f'dt_s = {dt_s!r} is out of range (0, 0.01] s')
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
        model = self._kargs.get(dt_s) if type(dt_s) is float else None
        if (model is None or type(u) is not np.ndarray or u.dtype != _F64
                or u.shape != self._shape
                or not ((f := u.flags).c_contiguous and f.writeable)):
            dt, u = self._check(dt_s, u)
            model = self._kargs.get(dt)
            if model is None:
                model = self._kargs[dt] = self.model(dt)
        if not motor_hold(model, self._data, u, n_steps):
            raise SimulationError(f'phase voltages must be finite, got {u.tolist()}')
        return self._snapshot()

    def _snapshot(self) -> MotorState:
        phi, omega, t, torque = self._data.st[:4].tolist()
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
        st = self._data.st
        stored = float(np.sum(act.stored_energy_j(self._data.v, self.config.actuator)))
        return EnergyLedger(
            electrical_input_j=float(st[S_E_IN]), electrical_stored_j=stored,
            resistive_loss_j=float(st[S_E_R]), leakage_loss_j=float(st[S_E_Y]),
            contact_work_j=float(st[S_W_C]),
            rotor_kinetic_j=0.5 * self.rotor_mass.polar_inertia_kg_m2 * st[S_OMEGA] ** 2,
            friction_loss_j=float(st[S_W_F]), load_work_j=float(st[S_W_L]),
            strip_work_j=float(st[S_W_S]), contact_loss_j=float(st[S_E_CL]))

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
                       (d.work.proj, int(d.st[S_PROJ_N]))):
            for c in range(m):
                f = lst.c_f[c]
                if f[0] == 0.0 and f[1] == 0.0:
                    continue
                key = int(lst.c_key[c])
                if key >= 1 << 40:
                    kind, shape = 'corner', ((key - (1 << 40)) // 8) % 128   # see contact
                else:
                    shape = (key // 4) % 128
                    kind = 'hub' if shape == nt else 'tooth'
                out.append(Contact(strip=int(lst.c_k[c]), kind=kind,
                                   tooth=shape if shape < nt else -1,
                                   point_m=lst.c_x[c].copy(), force_n=f.copy()))
        return out

    def _shape_at(self, s: np.ndarray) -> StripShape:
        sm = self.strip_model
        return build_shape(s, sm.midline_rows, sm.element_edges_m,
                           sm.static_curvature_response)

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
            shape = self._centerline_shapes[int(n_points)] = self._shape_at(s)
        c = self._const
        n = shape.s.size
        out = np.zeros((self.n_actuators, n, 3))
        n_act = self.n_actuators
        pos = np.empty((n_act, n, 2))
        nu = np.empty((n_act, n, 2))
        tau = np.empty((n_act, n, 2))
        for k in range(n_act):
            kap = float(c['polarity'][k] * self._data.y[k])
            place_strip(kap, self._data.q, k, shape, c['clamp'], c['e_dir'], c['n_dir'],
                        pos, nu, tau)
            # the axial compression under the last contact forces (tiny: s / (E A) F)
            stretch = np.minimum.outer(shape.s, c['shape'].s) @ self._data.axial[k] / self._ea
            out[k, :, :2] = pos[k] + stretch[:, None] * tau[k]
        return out

    def strip_triangles(self) -> list[np.ndarray]:
        """Return per actuator the deformed strip surface as (T, 3, 3) triangles (motor frame)."""
        from .render import strip_triangles
        return strip_triangles(self)

    def rotor_triangles(self) -> np.ndarray:
        """Return the rotor (hub and teeth) as (T, 3, 3) triangles in the ROTOR frame."""
        from .render import rotor_triangles
        return rotor_triangles(self.config)


_F64 = np.dtype(np.float64)
