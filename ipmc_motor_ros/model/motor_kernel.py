"""The motor's compiled step: the constant model, the changing data, and ``motor_steps``.

The constant model (:class:`MotorModel`, one per time step) is kept apart from the changing
data (:class:`MotorData`), as MuJoCo's ``step(model, data)``; both are named bundles of
arrays and scalars (the data's scalars one record of :data:`STATE_DTYPE`). One step of
length h (:func:`motor_steps`, compiled, which takes many in one call):

1. Electrochemistry and curvature lag of every actuator: Heun (``actuator.heun_one``), each
   with its injected faults (:class:`FaultData`, :mod:`.faults`).
2. Free prediction: each strip's reduced modal state advanced by backward Euler under its
   eigen-curvature with no contact force (``reduced.modal_predict``), its contact
   stations placed by the kinematics; the rotor advanced under viscous and regularised
   Coulomb friction and the load (implicit Euler).
3. Contact (:mod:`.contact`), found at the start of the step (no penetration there, every
   normal well defined; the candidates the previous step's penetration measure found at
   this configuration) and carried to its end by the free motion: every station and every
   segment of every strip, with its half-thickness, against both flanks, the top face and
   the corners of every tooth and against the hub. The end-of-step gaps and slips are
   linear in the contact forces, ``g = g0 + W f``, through each strip's one-step compliance
   *at the contact stations* (the reduced model holds the FEM's static point compliance
   there exactly), the section's axial compliance and the rotor's implicit response; the
   force acts along the contact normal of the deformed configuration and bends the strip
   through its component on the deformed strip normal. The unilateral contact with Coulomb
   friction (stick and slip) is a linear complementarity problem (:mod:`.lcp`): first the
   previous step's contact states are tried and checked (an active set), else Lemke's
   method solves it exactly (counted in ``lemke_solves``); if Lemke fails too (a secondary
   ray or the pivot limit), projected Gauss-Seidel sweeps, each round followed by the
   exact active-set solve from the states they point to (:func:`.lcp.solve_contacts`);
   a problem none of them solves is counted in ``solver_failures`` (sim_node reports it
   as WARN).
4. Commit: the rotor turns under the contact torque; the strips take the contact forces;
   the deepest penetration of the committed configuration is measured over every station
   and segment (it is reported, and the tests hold it below 1 um); where it exceeds
   :data:`PROJECTION_TOLERANCE_M`, a frictionless push-out at the committed configuration.

Every helper is inlined into the step: a compiled call costs an atomic reference count on
each array it is passed or reads from a bundle (about 10 ns each, measured).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from . import actuator as act
from .actuator import heun_one
from .contact import (
    Contacts,
    RotorOutline,
    bounding_radius,
    find_contacts,
    new_contacts,
    segment_sagitta,
)
from .kinematics import StripShape, place_strip, strip_jacobian, tangent_turn
from .lcp import (
    BY_ACTIVE_SET,
    OPEN,
    STICK,
    UNSOLVED,
    classify,
    lemke,
    solve_contacts,
)
from .motor_state import STATE_ARRAYS
from .reduced import modal_commit, modal_predict

#: Contact candidates are kept within this distance of touching (m); it bounds how far a
#: step's contact forces may move a point that was not a candidate.
CONTACT_MARGIN_M = 2.0e-4
MAX_CONTACTS = 48
MAX_PIVOTS = 2000
PGS_ROUND = 250          # Gauss-Seidel sweeps between exact solves from their states
PGS_SWEEPS = 50000
ACTIVE_SET_ITERATIONS = 12
REGULARISATION = 1e-9
#: A committed configuration that still penetrates deeper than this (m) gets a projection.
PROJECTION_TOLERANCE_M = 5.0e-8

#: The motor's changing scalars (:attr:`MotorData.st`, one record): rotor, energy ledger
#: (J, since reset), contact measures and counters.
STATE_DTYPE = np.dtype([
    ('phi_rad', 'f8'), ('omega_radps', 'f8'), ('time_s', 'f8'), ('torque_nm', 'f8'),
    ('load_torque_nm', 'f8'),
    ('electrical_input_j', 'f8'), ('resistive_loss_j', 'f8'), ('leakage_loss_j', 'f8'),
    ('contact_work_j', 'f8'), ('friction_loss_j', 'f8'), ('load_work_j', 'f8'),
    ('strip_work_j', 'f8'), ('contact_loss_j', 'f8'),
    ('penetration_m', 'f8'), ('deepest_penetration_m', 'f8'),
    ('peak_compression_n', 'f8'),     # largest axial compression of a strip by its contacts
    ('peak_surface_strain', 'f8'),    # largest electrode surface strain, h |theta'|, of a strip
    ('peak_stretch_m', 'f8'),         # largest |axial stretch| of a strip's tip by its contacts
    ('peak_turn_rad', 'f8'),          # largest range of a strip's tangent angle, end to end
    ('active_contacts', 'i8'), ('solver_failures', 'i8'), ('lemke_solves', 'i8'),
    ('region_exits', 'i8'), ('steps', 'i8'), ('projections', 'i8'),
    ('projection_contacts', 'i8')])
#: Per-actuator outputs of the last step (:attr:`MotorData.out`, one record per actuator).
OUTPUT_DTYPE = np.dtype([('current_a', 'f8'), ('tip_deflection_m', 'f8'),
                         ('tip_velocity_mps', 'f8'), ('contact_force_n', 'f8')])
#: The rows of :attr:`MotorData.snap` (:class:`.motor_state.MotorState`'s arrays).
SNAPSHOT_ROWS = len(STATE_ARRAYS)

class MotorModel(NamedTuple):
    """The constant part of a motor at one time step (arrays, SI units)."""

    h: float                  # time step (s)
    actuator: np.ndarray      # actuator coefficients (actuator.ActuatorParams.coefficients)
    polarity: np.ndarray      # (N,) mounting polarity p_k
    clamp: np.ndarray         # (N, 2) clamp points
    e_dir: np.ndarray         # (N, 2) undeformed strip axes
    n_dir: np.ndarray         # (N, 2) bending directions
    shape: StripShape         # the contact stations (arc length from the clamp) and their
    #                           mid-line quadrature (kinematics.StripShape)
    g_curv: np.ndarray        # (nr,) modal load of a unit curvature
    pq: np.ndarray            # (nr,) backward-Euler update per mode, with the next two:
    pv: np.ndarray            # (nr,)   q_next = pq q + pv q_dot + inv_s modal load
    inv_s: np.ndarray         # (nr,)   (inv_s: 1 / the mode's one-step stiffness)
    vel_a: float              # the time scheme's rates, q_dot = (vel_a (q - q_prev) / h
    vel_b: float              #   - vel_b q_dot_prev), and the share of the step's start in
    kappa0_weight: float      #   its curvature load (backward Euler 1, 0, 0; midpoint 2, 1, 1/2)
    c_ax: np.ndarray          # (Nc, Nc) axial compliance at the stations (m/N)
    geo: RotorOutline         # rotor outline and contact constants
    inertia_kg_m2: float      # rotor polar inertia
    viscous_friction_nms: float
    coulomb_friction_nm: float
    coulomb_velocity_epsilon_radps: float
    friction_coefficient: float   # strip-tooth Coulomb friction


class FaultData(NamedTuple):
    """The actuators' injected faults (:mod:`.faults`), as the step reads them."""

    inv_r: np.ndarray         # (N,) series conductance 1/(factor Ra + Rc); 0: open circuit
    short: np.ndarray         # (N,) bool: shorted (a bridge between the electrodes)
    inv_ra: np.ndarray        # (N,) the drive's conductance through the bridge, 1/(factor Ra)
    inv_rc: np.ndarray        # (N,) the polymer's discharge through the bridge, 1/Rc
    stuck: np.ndarray         # (N,) bool: the strip does not move (rigid where it stuck)
    hydration: np.ndarray     # (N,) the strip's water, 1 healthy: scales its bending
    dehydration_rate: np.ndarray   # (N,) 1/s: d hydration / dt = -rate hydration
    stuck_kappa: np.ndarray   # (N,) geometric curvature the strip stuck with


def new_faults(n: int, inv_r: float) -> FaultData:
    """Return the fault data of n healthy actuators of series conductance ``inv_r``."""
    return FaultData(inv_r=np.full(n, inv_r), short=np.zeros(n, dtype=np.bool_),
                     inv_ra=np.zeros(n), inv_rc=np.zeros(n),
                     stuck=np.zeros(n, dtype=np.bool_), hydration=np.ones(n),
                     dehydration_rate=np.zeros(n), stuck_kappa=np.zeros(n))


class MotorData(NamedTuple):
    """The changing part of a motor (mutated in place by the compiled step)."""

    v: np.ndarray             # (N,) polymer voltages
    y: np.ndarray             # (N,) curvatures (eq 5)
    q: np.ndarray             # (N, nr) modal coordinates
    qd: np.ndarray            # (N, nr) modal rates
    pos: np.ndarray           # (N, Nc, 2) committed station positions
    nu: np.ndarray            # (N, Nc, 2) strip normals at the stations
    tau: np.ndarray           # (N, Nc, 2) strip tangents at the stations
    st: np.ndarray            # (1,) STATE_DTYPE record
    out: np.ndarray           # (N,) OUTPUT_DTYPE records
    warm_key: np.ndarray      # (MAX_CONTACTS,) contact identities of the last step
    warm_status: np.ndarray   # (MAX_CONTACTS,) their states (lcp.OPEN, STICK, SLIP_*)
    n_warm: np.ndarray        # (1,) how many
    contacts: Contacts        # the last step's contact candidates and their forces
    n_contacts: np.ndarray    # (1,) contacts of the last step (with or without force)
    ahead: Contacts           # the candidates at the committed configuration: the next
    n_ahead: np.ndarray       # (1,)  step's (found with the penetration measure)
    snap: np.ndarray          # (SNAPSHOT_ROWS, N) the MotorState rows
    axial: np.ndarray         # (N, Nc) axial (tangential) contact loads of the last step (N)
    fmod_last: np.ndarray     # (N, nr) the strips' modal contact forces of the last step:
    #                           the next step linearises the strips where they would take them
    faults: FaultData         # the injected faults (a faulted strip is a changed plant)
    work: 'Work'              # scratch arrays of the step (no allocation per step)


class Work(NamedTuple):
    """Scratch arrays of :func:`motor_steps`, allocated once per reset."""

    i_start: np.ndarray
    yv_start: np.ndarray
    kappa: np.ndarray
    q_free: np.ndarray
    pos_f: np.ndarray
    nu_f: np.ndarray
    tau_f: np.ndarray
    pos_prev: np.ndarray
    dl: 'Delassus'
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
    qd_prev: np.ndarray
    kappa0: np.ndarray        # (N,) the strips' curvatures at the start of the step
    q_base: np.ndarray
    vals: np.ndarray          # (n_lin,) the mid-line functionals (kinematics.place_strip)
    ang: np.ndarray           # (N, 4, n_p) each strip's piece angles (kinematics.place_strip)
    shift: np.ndarray         # (N, nr) the prediction's shift from the free motion
    shifted: np.ndarray       # (N,) bool: strips predicted with last step's contact forces
    jdone: np.ndarray         # (N,) bool: strips whose jacobian is at their last placement
    need: np.ndarray          # (N, n_st) bool: the stations the contacts need jacobians at
    proj: Contacts            # the projection's contacts


class Delassus(NamedTuple):
    """Scratch of the contact solve's matrix.

    The rows' directions, torque arms, modal and axial coefficients, the strips' jacobians
    and the Delassus matrix itself.
    """

    dirs: np.ndarray          # (2 mc, 2)
    arm: np.ndarray           # (2 mc,)
    gen: np.ndarray           # (2 mc, nr)
    axl: np.ndarray           # (2 mc, 2)
    gen2: np.ndarray          # (2 mc, nr) the other strip's (strip-strip contacts)
    axl2: np.ndarray          # (2 mc, 2)
    has: np.ndarray           # (N,) strips with a contact
    jac: np.ndarray           # (N, n_st, nr, 2)
    w: np.ndarray             # (2 mc, 2 mc)
    ab: np.ndarray            # (2, nr) the jacobian's integrals (kinematics.strip_jacobian)


def new_work(n: int, n_st: int, nr: int, mc: int, n_lin: int, n_teeth: int) -> Work:
    """Allocate the scratch arrays for n strips, n_st stations, nr modes, mc contacts.

    ``n_lin``: the shape's angle functionals (``2 n_p``, two per piece).
    """
    return Work(
        i_start=np.zeros(n), yv_start=np.zeros(n), kappa=np.zeros(n),
        q_free=np.zeros((n, nr)), pos_f=np.zeros((n, n_st, 2)), nu_f=np.zeros((n, n_st, 2)),
        tau_f=np.zeros((n, n_st, 2)), pos_prev=np.zeros((n, n_st, 2)),
        dl=Delassus(dirs=np.zeros((2 * mc, 2)), arm=np.zeros(2 * mc), gen=np.zeros((2 * mc, nr)),
                    axl=np.zeros((2 * mc, 2)), gen2=np.zeros((2 * mc, nr)),
                    axl2=np.zeros((2 * mc, 2)), has=np.zeros(n, dtype=np.bool_),
                    jac=np.zeros((n, n_st, nr, 2)), w=np.zeros((2 * mc, 2 * mc)),
                    ab=np.zeros((2, nr))),
        g0=np.zeros(mc), s0=np.zeros(mc),
        status=np.zeros(mc, dtype=np.int64), ln=np.zeros(mc), lt=np.zeros(mc),
        fmod=np.zeros((n, nr)), fx_sum=np.zeros(n),
        fy_sum=np.zeros(n), tip_prev=np.zeros(n), has_force=np.zeros(n, dtype=np.bool_),
        q_prev=np.zeros((n, nr)), qd_prev=np.zeros((n, nr)), kappa0=np.zeros(n),
        q_base=np.zeros((n, nr)), vals=np.zeros(n_lin),
        ang=np.zeros((n, 4, n_lin // 2)), shift=np.zeros((n, nr)),
        shifted=np.zeros(n, dtype=np.bool_),
        jdone=np.zeros(n, dtype=np.bool_), need=np.zeros((n, n_st), dtype=np.bool_),
        proj=new_contacts(mc, n_teeth, n_st, n))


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
def measure_contacts(pos: np.ndarray, phi: float, geo: RotorOutline, ahead: Contacts,
                     n_ahead: np.ndarray, e_dir: np.ndarray, n_dir: np.ndarray) -> float:
    """Return the deepest penetration of a configuration; its candidates into ``ahead``.

    The next step starts from them (the configuration it starts from), so the contact
    geometry is evaluated once per step. (Every helper of the step takes just the arrays it
    uses: handing an inlined helper a whole bundle costs a reference count per array in it,
    about 1 us per call for :class:`MotorData`, measured.)
    """
    m, deepest = find_contacts(pos, phi, geo, MAX_CONTACTS, ahead, e_dir, n_dir)
    n_ahead[0] = m
    return deepest


@njit(cache=True, inline='always')
def _copy_contacts(a: Contacts, b: Contacts, m: int) -> None:
    """Copy the first ``m`` candidates of ``a`` into ``b`` (not the forces)."""
    a_k, a_i, a_w, a_n, a_x, a_g, a_key = a.c_k, a.c_i, a.c_w, a.c_n, a.c_x, a.c_g, a.c_key
    b_k, b_i, b_w, b_n, b_x, b_g, b_key = b.c_k, b.c_i, b.c_w, b.c_n, b.c_x, b.c_g, b.c_key
    a_l, a_j, a_v = a.c_l, a.c_j, a.c_v
    b_l, b_j, b_v = b.c_l, b.c_j, b.c_v
    for c in range(m):
        b_k[c] = a_k[c]
        b_g[c] = a_g[c]
        b_key[c] = a_key[c]
        b_l[c] = a_l[c]
        for r in range(2):
            b_i[c, r] = a_i[c, r]
            b_w[c, r] = a_w[c, r]
            b_n[c, r] = a_n[c, r]
            b_x[c, r] = a_x[c, r]
            b_j[c, r] = a_j[c, r]
            b_v[c, r] = a_v[c, r]


# (one compiled loop nest: split, it would lose numba's inlining; C901 allowed)
@njit(cache=True, inline='always')
def _assemble(c_ax: np.ndarray, e_dir: np.ndarray, n_dir: np.ndarray, inv_s: np.ndarray,  # noqa: C901
              shape: StripShape, dl: Delassus, m: int, n_dirs: int, c_k: np.ndarray,
              c_i: np.ndarray, c_w: np.ndarray, c_n: np.ndarray, c_x: np.ndarray,
              c_l: np.ndarray, c_j: np.ndarray, c_v: np.ndarray,
              kappa: np.ndarray, ang: np.ndarray, tau: np.ndarray, beta: float,
              stuck: np.ndarray, jdone: np.ndarray, need: np.ndarray) -> None:
    """Fill ``dl.dirs``, ``dl.arm``, ``dl.gen``, ``dl.axl`` and the Delassus matrix ``dl.w``.

    Rows 0..m-1 are the contact normals, rows m..2m-1 (``n_dirs = 2``) the tangents; ``gen``
    holds each row's modal coefficients ``d . dp/dq`` at the contact point of strip ``c_k``,
    ``axl`` its share along the strip's tangent per station weight; ``gen2`` and ``axl2``
    the same, negated, for the other strip of a strip-strip contact (which has no torque
    arm). A stuck strip is rigid: its rows have no modal or axial part. The strips'
    jacobians at their last placement (``ang``), those not ``jdone`` already.
    """
    dirs, arm, gen, axl, has, jac, w, ab = (dl.dirs, dl.arm, dl.gen, dl.axl, dl.has, dl.jac,
                                            dl.w, dl.ab)
    gen2, axl2 = dl.gen2, dl.axl2
    n_act = kappa.size
    nr = inv_s.size
    nrow = n_dirs * m
    for r in range(m):
        dirs[r, 0] = c_n[r, 0]
        dirs[r, 1] = c_n[r, 1]
        dirs[m + r, 0] = -c_n[r, 1]
        dirs[m + r, 1] = c_n[r, 0]
    for r in range(nrow):
        c = r if r < m else r - m
        if c_l[c] >= 0:
            arm[r] = 0.0
        else:
            arm[r] = c_x[c, 0] * dirs[r, 1] - c_x[c, 1] * dirs[r, 0]
    has[:] = False
    for c in range(m):
        has[c_k[c]] = True
        if c_l[c] >= 0:
            has[c_l[c]] = True
    _mark_need(m, c_k, c_i, c_l, c_j, jdone, need)
    for k in range(n_act):
        if has[k] and not stuck[k] and not jdone[k]:
            strip_jacobian(k, shape, e_dir, n_dir, ang, jac, ab, need)
            jdone[k] = True
    gen[:nrow] = 0.0
    axl[:nrow] = 0.0
    gen2[:nrow] = 0.0
    axl2[:nrow] = 0.0
    for r in range(nrow):
        c = r if r < m else r - m
        for body in range(2):
            k = c_k[c] if body == 0 else c_l[c]
            if k < 0 or stuck[k]:
                continue
            sign = 1.0 if body == 0 else -1.0
            for a in range(2):
                i = c_i[c, a] if body == 0 else c_j[c, a]
                wa = sign * (c_w[c, a] if body == 0 else c_v[c, a])
                if wa == 0.0:
                    continue
                g_row = 0.0
                for mm in range(nr):
                    g_row = wa * (dirs[r, 0] * jac[k, i, mm, 0] + dirs[r, 1] * jac[k, i, mm, 1])
                    if body == 0:
                        gen[r, mm] += g_row
                    else:
                        gen2[r, mm] += g_row
                t_share = wa * (dirs[r, 0] * tau[k, i, 0] + dirs[r, 1] * tau[k, i, 1])
                if body == 0:
                    axl[r, a] = t_share
                else:
                    axl2[r, a] = t_share
    for r in range(nrow):
        cr = r if r < m else r - m
        for s in range(r, nrow):
            cs = s if s < m else s - m
            acc = beta * arm[r] * arm[s]
            for br in range(2):
                kr = c_k[cr] if br == 0 else c_l[cr]
                if kr < 0:
                    continue
                for bs in range(2):
                    ks = c_k[cs] if bs == 0 else c_l[cs]
                    if ks != kr:
                        continue
                    gr = gen if br == 0 else gen2
                    gs = gen if bs == 0 else gen2
                    for mm in range(nr):
                        acc += gr[r, mm] * gs[s, mm] * inv_s[mm]
                    ar = axl if br == 0 else axl2
                    as_ = axl if bs == 0 else axl2
                    for a in range(2):
                        i = c_i[cr, a] if br == 0 else c_j[cr, a]
                        for b in range(2):
                            j = c_i[cs, b] if bs == 0 else c_j[cs, b]
                            acc += ar[r, a] * as_[s, b] * c_ax[i, j]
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
def _mark_need(m: int, c_k: np.ndarray, c_i: np.ndarray, c_l: np.ndarray, c_j: np.ndarray,
               jdone: np.ndarray, need: np.ndarray) -> None:
    """Mark the stations of the first ``m`` contacts in ``need`` (strips not ``jdone``)."""
    for k in range(need.shape[0]):
        if not jdone[k]:
            for i in range(need.shape[1]):
                need[k, i] = False
    for c in range(m):
        for a in range(2):
            if not jdone[c_k[c]]:
                need[c_k[c], c_i[c, a]] = True
            if c_l[c] >= 0 and not jdone[c_l[c]]:
                need[c_l[c], c_j[c, a]] = True


@njit(cache=True, inline='always')
def _apply(dl: Delassus, axial: np.ndarray, fmod: np.ndarray, fx_sum: np.ndarray,
           fy_sum: np.ndarray, has_force: np.ndarray, m: int, n_dirs: int,
           ln: np.ndarray, lt: np.ndarray, c_k: np.ndarray, c_i: np.ndarray,
           c_w: np.ndarray, c_l: np.ndarray, c_j: np.ndarray, c_v: np.ndarray,
           tau: np.ndarray, c_f: np.ndarray) -> float:
    """Add contact forces to the strips; return their torque on the rotor.

    ``ln`` (normal) and ``lt`` (tangential) go into the strips' modal forces ``fmod``,
    axial loads ``axial`` and resultants ``fx_sum``, ``fy_sum`` (the other strip of a
    strip-strip contact takes the opposite force); ``c_f`` receives each contact's force
    on strip ``c_k``.
    """
    dirs, arm, gen, gen2 = dl.dirs, dl.arm, dl.gen, dl.gen2
    nr = fmod.shape[1]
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
        for body in range(2):
            kb = k if body == 0 else c_l[c]
            if kb < 0:
                continue
            sign = 1.0 if body == 0 else -1.0
            g = gen if body == 0 else gen2
            fx_sum[kb] += sign * fx
            fy_sum[kb] += sign * fy
            has_force[kb] = True
            for a in range(2):
                i = c_i[c, a] if body == 0 else c_j[c, a]
                wa = c_w[c, a] if body == 0 else c_v[c, a]
                axial[kb, i] += sign * wa * (fx * tau[kb, i, 0] + fy * tau[kb, i, 1])
            for mm in range(nr):
                fmod[kb, mm] += ln[c] * g[c, mm]
                if n_dirs == 2:
                    fmod[kb, mm] += t_share * g[m + c, mm]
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
def _relative_displacement(c: int, c_k: np.ndarray, c_i: np.ndarray, c_w: np.ndarray,
                           c_l: np.ndarray, c_j: np.ndarray, c_v: np.ndarray,
                           c_x: np.ndarray, pos_a: np.ndarray, pos_b: np.ndarray,
                           dphi: float) -> tuple[float, float]:
    """Move of contact c's strip point less that of the other body's point, a to b.

    The other body: the other strip's point, or the rotor's (``dphi`` z x ``c_x``).
    """
    dx, dy = _contact_displacement(c, c_k[c], c_i, c_w, pos_a, pos_b)
    if c_l[c] >= 0:
        ox, oy = _contact_displacement(c, c_l[c], c_j, c_v, pos_a, pos_b)
        return dx - ox, dy - oy
    return dx + dphi * c_x[c, 1], dy - dphi * c_x[c, 0]


@njit(cache=True, inline='always')
def _contact_work(pos: np.ndarray, m: int, c_k: np.ndarray, c_i: np.ndarray,
                  c_w: np.ndarray, c_l: np.ndarray, c_j: np.ndarray, c_v: np.ndarray,
                  c_x: np.ndarray, c_f: np.ndarray, pos_prev: np.ndarray,
                  dphi: float) -> tuple[float, float]:
    """Return the strips' work at the contacts and the contacts' loss over the step.

    The work the strips deliver to the rotor (at a strip-strip contact, what each delivers
    to the other: their sum is the contact's loss).
    """
    work = 0.0
    loss = 0.0
    for c in range(m):
        fx = c_f[c, 0]
        fy = c_f[c, 1]
        if fx == 0.0 and fy == 0.0:
            continue
        rx, ry = _relative_displacement(c, c_k, c_i, c_w, c_l, c_j, c_v, c_x, pos_prev, pos,
                                        dphi)
        if c_l[c] >= 0:
            work -= fx * rx + fy * ry
        else:
            dx, dy = _contact_displacement(c, c_k[c], c_i, c_w, pos_prev, pos)
            work -= fx * dx + fy * dy
        loss -= fx * rx + fy * ry
    return work, loss


@njit(cache=True, inline='always')
def _commit_strips(inv_s: np.ndarray, c_ax: np.ndarray, h: float, q_base: np.ndarray,
                   q_prev: np.ndarray, qd_prev: np.ndarray, vel_a: float, vel_b: float,
                   fmod: np.ndarray, has_force: np.ndarray,
                   pos_f: np.ndarray, nu_f: np.ndarray, tau_f: np.ndarray, q: np.ndarray,
                   qd: np.ndarray, pos: np.ndarray, nu: np.ndarray, tau: np.ndarray,
                   axial: np.ndarray, kappa: np.ndarray, only_forced: bool,
                   stuck: np.ndarray, shape: StripShape, clamp: np.ndarray, e_dir: np.ndarray,
                   n_dir: np.ndarray, vals: np.ndarray, ang: np.ndarray,
                   moved: np.ndarray) -> None:
    """Strip states ``q``, ``qd`` from ``q_base`` and the modal forces; move the strips.

    A strip with contact force, or one ``moved`` (placed elsewhere than ``q_base`` for the
    contact solve's linearisation), is placed anew at its committed modal coordinates (the
    exact kinematics), plus its axial stretch; any other keeps the placement ``pos_f`` of
    ``q_base``. A stuck strip stays where it is, at rest.
    """
    n_st = pos.shape[1]
    nr = q.shape[1]
    for k in range(kappa.size):
        if stuck[k]:
            for mm in range(nr):
                qd[k, mm] = 0.0
            continue
        if only_forced and not has_force[k]:
            continue
        modal_commit(inv_s, q_base, fmod, q_prev, qd_prev, k, h, vel_a, vel_b, q, qd)
        if has_force[k] or (moved[k] and not only_forced):
            place_strip(kappa[k], q, k, shape, clamp, e_dir, n_dir, pos, nu, tau, vals, ang)
            if has_force[k]:
                _axial_stretch(c_ax, axial, k, tau, pos)
            continue
        for i in range(n_st):
            for a in range(2):
                pos[k, i, a] = pos_f[k, i, a]
                nu[k, i, a] = nu_f[k, i, a]
                tau[k, i, a] = tau_f[k, i, a]


# (one compiled loop nest: split, it would lose numba's inlining; C901 allowed)
@njit(cache=True)
def motor_steps(model: MotorModel, data: MotorData, u_series: np.ndarray, n_steps: int,  # noqa: C901
                rec_rotor: np.ndarray, rec_act: np.ndarray, rec_pen: np.ndarray) -> None:
    """Advance the whole motor ``n_steps`` steps (each as in the module docstring).

    ``u_series`` (n_u, N): the phase voltages of every step (n_u = n_steps), or one row held
    (n_u = 1). With ``rec_rotor`` (n_steps, 4), ``rec_act`` (n_steps, N, 7) and
    ``rec_pen`` (n_steps,) not empty, every step is recorded (rotor: time, angle, speed,
    torque; actuators: :data:`.motor_state.STATE_ARRAYS`, the snapshot's order; the
    penetration). The bundles'
    fields are read once, before the loop: each read costs a reference count.
    """
    wk = data.work
    # the bundles' fields, once per call (D_ data, M_ model, W_ work)
    D_ahead = data.ahead
    D_n_ahead = data.n_ahead
    D_contacts = data.contacts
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
    F = data.faults
    F_inv_r = F.inv_r
    F_short = F.short
    F_inv_ra = F.inv_ra
    F_inv_rc = F.inv_rc
    F_stuck = F.stuck
    F_hydration = F.hydration
    F_rate = F.dehydration_rate
    F_kappa = F.stuck_kappa
    M_clamp = model.clamp
    M_c_ax = model.c_ax
    M_e_dir = model.e_dir
    W_vals = wk.vals
    W_ang = wk.ang
    W_dl = wk.dl
    M_g_curv = model.g_curv
    M_geo = model.geo
    M_h = model.h
    M_inv_s = model.inv_s
    M_n_dir = model.n_dir
    M_actuator = model.actuator
    M_polarity = model.polarity
    M_pq = model.pq
    M_pv = model.pv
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
    W_qd_prev = wk.qd_prev
    W_kappa0 = wk.kappa0
    M_vel_a = model.vel_a
    M_vel_b = model.vel_b
    k0w = model.kappa0_weight
    W_shift = wk.shift
    W_shifted = wk.shifted
    W_jdone = wk.jdone
    W_need = wk.need
    D_fmod_last = data.fmod_last
    D_ahead_c_k = data.ahead.c_k
    D_ahead_c_l = data.ahead.c_l
    D_ahead_c_i = data.ahead.c_i
    D_ahead_c_j = data.ahead.c_j
    D_ahead_sag = data.ahead.sag
    D_ahead_arc = data.ahead.arc_deepest
    D_c_l = data.contacts.c_l
    D_c_j = data.contacts.c_j
    D_c_v = data.contacts.c_v
    W_q_free = wk.q_free
    W_q_prev = wk.q_prev
    W_s0 = wk.s0
    W_status = wk.status
    W_tau_f = wk.tau_f
    W_tip_prev = wk.tip_prev
    W_w = W_dl.w
    W_yv_start = wk.yv_start
    h = M_h
    coef = M_actuator
    st = D_st[0]
    v = D_v
    y = D_y
    n_act = v.shape[0]
    n_st = M_shape.s.size
    held = u_series.shape[0] == 1
    record = rec_rotor.shape[0] > 0
    tip = n_st - 1
    region_inner_m = bounding_radius(M_geo) - M_geo.margin_m   # the contact region's inner edge
    n_p = M_shape.pc.size
    M_s = M_shape.s
    M_pend = M_shape.pend
    hh = M_geo.half_thickness_m
    for s_i in range(n_steps):
        u_in = u_series[0 if held else s_i]
        # 1. electrical (current at both ends of the step for the energy ledger), each
        # actuator with its faults: its series conductance (0: open), its hydration
        # scaling its bending (and drying); a short is a bridge between the electrodes:
        # the drive's current U / (factor Ra) flows through it, and the polymer discharges
        # into it through its own Rc
        for k in range(n_act):
            W_kappa0[k] = M_polarity[k] * y[k]
            W_yv_start[k] = act.leakage_kernel(v[k], coef) * v[k]
            if F_short[k]:
                g = F_inv_rc[k]
                ip0 = -v[k] * g
                v[k], y[k] = heun_one(v[k], y[k], 0.0, h, coef, g, F_hydration[k])
                ip1 = -v[k] * g
                i_end = u_in[k] * F_inv_ra[k]
                st.electrical_input_j += h * u_in[k] * i_end
                st.resistive_loss_j += h * u_in[k] * i_end + 0.5 * h / g * (ip0 * ip0
                                                                           + ip1 * ip1)
            else:
                inv_r = F_inv_r[k]
                W_i_start[k] = (u_in[k] - v[k]) * inv_r
                v[k], y[k] = heun_one(v[k], y[k], u_in[k], h, coef, inv_r, F_hydration[k])
                i_end = (u_in[k] - v[k]) * inv_r
                st.electrical_input_j += 0.5 * h * u_in[k] * (W_i_start[k] + i_end)
                if inv_r > 0.0:
                    st.resistive_loss_j += 0.5 * h / inv_r * (W_i_start[k] ** 2 + i_end ** 2)
            D_out[k].current_a = i_end
            if F_rate[k] > 0.0:
                F_hydration[k] *= math.exp(-F_rate[k] * h)
            st.leakage_loss_j += 0.5 * h * (W_yv_start[k] + act.leakage_kernel(v[k], coef) * v[k])
        # 2. free prediction: strips ...
        kappa, q_free, pos_f, nu_f, tau_f = W_kappa, W_q_free, W_pos_f, W_nu_f, W_tau_f
        m = D_n_ahead[0]
        for k in range(n_act):
            W_shifted[k] = False
            W_jdone[k] = False
        for c in range(m):                  # a strip with contact candidates ...
            W_shifted[D_ahead_c_k[c]] = True
            if D_ahead_c_l[c] >= 0:
                W_shifted[D_ahead_c_l[c]] = True
        _mark_need(m, D_ahead_c_k, D_ahead_c_i, D_ahead_c_l, D_ahead_c_j, W_jdone, W_need)
        for k in range(n_act):              # ... that took contact forces last step
            if W_shifted[k]:
                pushed = False
                for mm in range(D_fmod_last.shape[1]):
                    if D_fmod_last[k, mm] != 0.0:
                        pushed = True
                        break
                W_shifted[k] = pushed
        for k in range(n_act):
            if F_stuck[k]:                  # where it is, as it is
                W_shifted[k] = False
                kappa[k] = F_kappa[k]
                for mm in range(q_free.shape[1]):
                    q_free[k, mm] = D_q[k, mm]
                for i in range(n_st):
                    for a in range(2):
                        pos_f[k, i, a] = D_pos[k, i, a]
                        nu_f[k, i, a] = D_nu[k, i, a]
                        tau_f[k, i, a] = D_tau[k, i, a]
                continue
            kappa[k] = M_polarity[k] * y[k]
            modal_predict(M_pq, M_pv, M_inv_s, M_g_curv, D_q, D_qd, k,
                          kappa[k] + k0w * (W_kappa0[k] - kappa[k]), q_free)
            if not W_shifted[k]:
                place_strip(kappa[k], q_free, k, M_shape, M_clamp, M_e_dir, M_n_dir, pos_f,
                            nu_f, tau_f, W_vals, W_ang)
                continue
            # ... is linearised where last step's contact forces would hold it (so that a
            # strip at rest against the rotor is linearised where it is: no error of the
            # linearisation at equilibrium); the free motion is that point less the
            # linearised shift
            for mm in range(q_free.shape[1]):
                W_shift[k, mm] = M_inv_s[mm] * D_fmod_last[k, mm]
                W_q_base[k, mm] = q_free[k, mm] + W_shift[k, mm]
            place_strip(kappa[k], W_q_base, k, M_shape, M_clamp, M_e_dir, M_n_dir, pos_f,
                        nu_f, tau_f, W_vals, W_ang)
            strip_jacobian(k, M_shape, M_e_dir, M_n_dir, W_ang, W_dl.jac, W_dl.ab, W_need)
            W_jdone[k] = True
        # ... and the rotor (implicit viscous + regularised Coulomb, load)
        omega = st.omega_radps
        b_eff = model.viscous_friction_nms + model.coulomb_friction_nm / max(
            abs(omega), model.coulomb_velocity_epsilon_radps)
        j_eff = model.inertia_kg_m2 + h * b_eff
        load = st.load_torque_nm
        omega_free = (model.inertia_kg_m2 * omega - h * load) / j_eff
        phi0 = st.phi_rad
        dphi_free = h * omega_free
        beta = h * h / j_eff
        # 3. contact candidates at the start of the step (a configuration without penetration,
        # so that every normal is well defined), their gaps and slips carried to the end of the
        # step by the free motion of the strip point less that of the tooth point
        c_k, c_i, c_w, c_n, c_x = D_c_k, D_c_i, D_c_w, D_c_n, D_c_x
        c_l, c_j, c_v = D_c_l, D_c_j, D_c_v
        _copy_contacts(D_ahead, D_contacts, m)
        D_n_contacts[0] = m
        mu = model.friction_coefficient
        g0 = W_g0[:m]
        s0 = W_s0[:m]
        closing = False                     # none closing: no force, no solve
        for c in range(m):
            # the strip point's free motion less the other body's (the tooth point's, dphi
            # z x x, or the other strip's point's), each strip's less its linearised shift
            dx, dy = _relative_displacement(c, c_k, c_i, c_w, c_l, c_j, c_v, c_x, D_pos, pos_f,
                                            dphi_free)
            for body in range(2):
                kb = c_k[c] if body == 0 else c_l[c]
                if kb < 0 or not W_shifted[kb]:
                    continue
                for a in range(2):
                    i = c_i[c, a] if body == 0 else c_j[c, a]
                    wa = c_w[c, a] if body == 0 else -c_v[c, a]
                    for mm in range(W_shift.shape[1]):
                        dx -= wa * W_dl.jac[kb, i, mm, 0] * W_shift[kb, mm]
                        dy -= wa * W_dl.jac[kb, i, mm, 1] * W_shift[kb, mm]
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
            _assemble(M_c_ax, M_e_dir, M_n_dir, M_inv_s, M_shape, W_dl, m, 2, c_k, c_i, c_w,
                      c_n, c_x, c_l, c_j, c_v, kappa, W_ang, tau_f, beta, F_stuck, W_jdone,
                      W_need)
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
            sol_n, sol_t, path = solve_contacts(w, g0, s0, mu, m, status, ACTIVE_SET_ITERATIONS,
                                                MAX_PIVOTS, PGS_ROUND, PGS_SWEEPS, 1e-9)
            if path != BY_ACTIVE_SET:
                st.lemke_solves += 1
            if path == UNSOLVED:
                st.solver_failures += 1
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
        st.active_contacts = active
        # 4. commit: forces onto the strips and the rotor
        _zero(W_fmod)
        _zero(D_axial)
        for k in range(n_act):
            W_fx_sum[k] = 0.0
            W_fy_sum[k] = 0.0
            W_has_force[k] = False
        torque = _apply(W_dl, D_axial, W_fmod, W_fx_sum, W_fy_sum, W_has_force, m, 2, ln, lt, c_k,
                        c_i, c_w, c_l, c_j, c_v, tau_f, D_c_f)
        _copy(D_pos, W_pos_prev)
        _copy(D_q, W_q_prev)
        _copy(D_qd, W_qd_prev)
        for k in range(n_act):
            W_tip_prev[k] = D_out[k].tip_deflection_m
        _commit_strips(M_inv_s, M_c_ax, h, q_free, W_q_prev, W_qd_prev, M_vel_a, M_vel_b,
                       W_fmod, W_has_force, pos_f, nu_f,
                       tau_f, D_q, D_qd, D_pos, D_nu, D_tau, D_axial, kappa, False, F_stuck,
                       M_shape, M_clamp, M_e_dir, M_n_dir, W_vals, W_ang, W_shifted)
        _copy(W_fmod, D_fmod_last)
        omega_new = omega_free + h / j_eff * torque
        phi_new = phi0 + h * omega_new
        # 5. projection: where the committed configuration still penetrates (the linearised
        # gaps of a large correction), a frictionless push-out at the committed configuration
        # (the deepest penetration over every station and segment of every strip)
        p = W_proj
        segment_sagitta(M_s, M_pend, M_shape.pl, W_ang, F_stuck, D_ahead_sag)
        pen = measure_contacts(D_pos, phi_new, M_geo, D_ahead, D_n_ahead, M_e_dir, M_n_dir)
        n_proj = 0
        if pen > PROJECTION_TOLERANCE_M:
            n_proj = D_n_ahead[0]
            _copy_contacts(D_ahead, p, n_proj)
            if n_proj > 0:
                st.projections += 1
                for k in range(n_act):      # (the jacobians at the committed configuration)
                    W_jdone[k] = False
                _assemble(M_c_ax, M_e_dir, M_n_dir, M_inv_s, M_shape, W_dl, n_proj, 1, p.c_k,
                          p.c_i, p.c_w, p.c_n, p.c_x, p.c_l, p.c_j, p.c_v, kappa, W_ang, D_tau,
                          beta, F_stuck, W_jdone, W_need)
                z, ok = lemke(W_w[:n_proj, :n_proj].copy(), p.c_g[:n_proj].copy(), MAX_PIVOTS)
                if ok:
                    _zero(W_fmod)
                    for k in range(n_act):
                        W_has_force[k] = False
                    torque2 = _apply(W_dl, D_axial, W_fmod, W_fx_sum, W_fy_sum, W_has_force,
                                     n_proj, 1, z, z, p.c_k, p.c_i, p.c_w, p.c_l, p.c_j,
                                     p.c_v, D_tau, p.c_f)
                    torque += torque2
                    omega_new += h / j_eff * torque2
                    phi_new = phi0 + h * omega_new
                    _copy(D_q, W_q_base)
                    _commit_strips(M_inv_s, M_c_ax, h, W_q_base, W_q_prev, W_qd_prev, M_vel_a,
                                   M_vel_b, W_fmod, W_has_force,
                                   pos_f, nu_f, tau_f, D_q, D_qd, D_pos, D_nu, D_tau, D_axial,
                                   kappa, True, F_stuck, M_shape, M_clamp, M_e_dir, M_n_dir,
                                   W_vals, W_ang, W_shifted)
                    for k in range(n_act):
                        for mm in range(W_fmod.shape[1]):
                            D_fmod_last[k, mm] += W_fmod[k, mm]
                    segment_sagitta(M_s, M_pend, M_shape.pl, W_ang, F_stuck, D_ahead_sag)
                    pen = measure_contacts(D_pos, phi_new, M_geo, D_ahead, D_n_ahead, M_e_dir,
                                           M_n_dir)
                else:
                    n_proj = 0
        st.projection_contacts = n_proj
        dphi = phi_new - phi0
        st.omega_radps = omega_new
        st.phi_rad = phi_new
        st.torque_nm = torque
        st.contact_work_j += torque * dphi
        st.friction_loss_j += h * b_eff * omega_new * omega_new
        st.load_work_j += h * load * omega_new
        st.time_s += h
        work, loss = _contact_work(D_pos, m, c_k, c_i, c_w, c_l, c_j, c_v, c_x, D_c_f,
                                   W_pos_prev, dphi)
        if n_proj > 0:
            p = W_proj
            work2, loss2 = _contact_work(D_pos, n_proj, p.c_k, p.c_i, p.c_w, p.c_l, p.c_j,
                                         p.c_v, p.c_x, p.c_f, W_pos_prev, dphi)
            work += work2
            loss += loss2
        st.strip_work_j += work
        st.contact_loss_j += loss
        # outputs
        for k in range(n_act):
            d = ((D_pos[k, tip, 0] - M_clamp[k, 0]) * M_n_dir[k, 0]
                 + (D_pos[k, tip, 1] - M_clamp[k, 1]) * M_n_dir[k, 1])
            D_out[k].tip_deflection_m = d
            D_out[k].tip_velocity_mps = (d - W_tip_prev[k]) / h
            D_out[k].contact_force_n = math.sqrt(W_fx_sum[k] ** 2 + W_fy_sum[k] ** 2)
        for k in range(n_act):
            if D_pos[k, 0, 0] ** 2 + D_pos[k, 0, 1] ** 2 <= region_inner_m * region_inner_m:
                st.region_exits += 1          # the strip left its contact region (see reset)
        # (reported: the arcs between the stations too; the push-out acts on what the
        # contacts hold, the stations and chords)
        shown = max(pen, D_ahead_arc[0])
        st.penetration_m = shown
        if shown > st.deepest_penetration_m:
            st.deepest_penetration_m = shown
        for k in range(n_act):
            if W_has_force[k]:          # the contacts' loads along the strip, toward the clamp
                comp = 0.0
                for i in range(n_st):
                    comp -= D_axial[k, i]
                if comp > st.peak_compression_n:
                    st.peak_compression_n = comp
                stretch = 0.0               # the tip's move along the strip (+: stretched)
                for i in range(n_st):
                    stretch += M_c_ax[tip, i] * D_axial[k, i]
                if abs(stretch) > st.peak_stretch_m:
                    st.peak_stretch_m = abs(stretch)
        for k in range(n_act):              # the electrodes' strain: h times the curvature
            if F_stuck[k]:
                continue
            bend = 0.0
            for j in range(n_p):
                bend = max(bend, abs(W_ang[k, 2, j]))
            if bend * hh > st.peak_surface_strain:
                st.peak_surface_strain = bend * hh
            turn = tangent_turn(W_ang, k, M_shape.pl)
            if turn > st.peak_turn_rad:
                st.peak_turn_rad = turn
        st.steps += 1
        if record:
            rec_rotor[s_i, 0] = st.time_s
            rec_rotor[s_i, 1] = st.phi_rad
            rec_rotor[s_i, 2] = st.omega_radps
            rec_rotor[s_i, 3] = st.torque_nm
            rec_pen[s_i] = st.penetration_m
            for k in range(n_act):
                rec_act[s_i, k, 0] = u_in[k]
                rec_act[s_i, k, 1] = D_out[k].current_a
                rec_act[s_i, k, 2] = v[k]
                rec_act[s_i, k, 3] = y[k]
                rec_act[s_i, k, 4] = D_out[k].tip_deflection_m
                rec_act[s_i, k, 5] = D_out[k].tip_velocity_mps
                rec_act[s_i, k, 6] = D_out[k].contact_force_n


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
        snap[1, k] = D_out[k].current_a
        snap[2, k] = D_v[k]
        snap[3, k] = D_y[k]
        snap[4, k] = D_out[k].tip_deflection_m
        snap[5, k] = D_out[k].tip_velocity_mps
        snap[6, k] = D_out[k].contact_force_n


@njit(cache=True)
def motor_hold(model: MotorModel, data: MotorData, u: np.ndarray, n_steps: int) -> bool:
    """Step ``n_steps`` with ``u`` held; fill the snapshot.

    False (and nothing done) if ``u`` is not finite.
    """
    for k in range(u.shape[0]):
        if not math.isfinite(u[k]):
            return False
    none = np.empty((0, 4))
    motor_steps(model, data, u.reshape((1, u.shape[0])), n_steps, none,
                np.empty((0, u.shape[0], 7)), np.empty(0))
    fill_snapshot(u, data)
    return True


@njit(cache=True)
def motor_run(model: MotorModel, data: MotorData, u_series: np.ndarray,
              rec_rotor: np.ndarray, rec_act: np.ndarray, rec_pen: np.ndarray) -> None:
    """Step through ``u_series`` (n_steps, N) and record every step (see motor_steps)."""
    motor_steps(model, data, u_series, u_series.shape[0], rec_rotor, rec_act, rec_pen)
