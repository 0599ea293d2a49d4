"""Faults to inject into the motor, the encoder and the command path (no ROS).

A drive is tested by breaking it. An IPMC strip fails in ways of its own, each modelled as
what it does to the circuit of eqs (1)-(2) and to the bending of eq (5):

* **resistance factor** (cracked electrodes): the platinum electrode cracks as the strip
  is bent again and again, and the electrode resistance Ra rises: the series resistance
  of eq (1) becomes ``factor * Ra + Rc``. The double layer charges more slowly and, with
  the leakage Y(V) drawing the same current through the larger resistance, to a lower
  voltage: less current, less and later bending.
* **open circuit** (a broken lead or a torn electrode): no current reaches the polymer:
  ``i = 0``. The double layer keeps its charge but for the leakage Y(V), through which it
  discharges; the curvature follows that voltage.
* **short circuit** (the electrodes touching through a tear): a metallic bridge between
  the two electrodes. The drive's current flows through the electrodes and the bridge,
  not through the polymer: ``U / (factor * Ra)`` (Ra is the electrodes' resistance; Rc,
  the ion diffusion resistance, is the polymer's own path). The polymer, its terminals
  bridged, discharges through its Rc into the short (``dV/dt = (-V / Rc - Y(V)) / C``) and
  then holds 0 V: a strip shorted at rest bends nothing, a bent one relaxes as it
  discharges and with the lag Tm of eq (5).
* **dehydration** (a strip out of water): the bending of an IPMC is the swelling of the
  cathode side by the hydrated cations and the water they drag there; as the strip dries
  the water per cation falls, and the bending per transported charge with it. The strip's
  hydration falls as ``exp(-rate t)`` from the moment the rate is set, and the static
  curvature of eq (5) is scaled by it (the circuit is kept: the paper's model identifies
  no dependence of Ra, Rc, C1 or Y on the water content).
* **stuck** (a strip caught against a tooth or the frame): the strip does not move. It
  keeps the shape it had when it stuck, rigid (a contact with it loads the rotor but does
  not deflect the strip); its electrical state goes on (current, voltage, the curvature
  eq (5) would give it).

For the encoder: **dropout** (no readings: :meth:`FaultyEncoder.read` returns None),
**frozen** (it repeats the count of the moment it froze, and its speed estimate decays
to 0), **extra noise** (counts, standard deviation, added to its own). For the command
path: a **delay** (:class:`CommandDelay`: a command takes effect this long after it was
sent).

:class:`Faults` bundles them; :meth:`.motor.MotorSimulator.set_faults` applies the
actuator faults to the motor, sim_node maps its ``fault.*`` parameters onto them, and
``ipmc-motor motor --fault`` parses them from :func:`parse_fault`'s text.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any, Sequence

import numpy as np

from .errors import ConfigError, excerpt

if TYPE_CHECKING:                 # (drive.py imports this module)
    from .drive import Encoder
from .limits import (
    COMMAND_DELAY_RANGE_S,
    DEHYDRATION_RATE_RANGE_PER_S,
    ENCODER_NOISE_RANGE_COUNTS,
    RESISTANCE_FACTOR_RANGE,
)


def _number(where: str, value: Any, low: float, high: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ConfigError(f'{where} = {excerpt(value)} is not a number')
    x = float(value)
    if not (math.isfinite(x) and low <= x <= high):
        raise ConfigError(f'{where} = {excerpt(value)} is out of range [{low:g}, {high:g}]')
    return x


def _flag(where: str, value: Any) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        raise ConfigError(f'{where} = {excerpt(value)} must be true or false')
    return bool(value)


@dataclass(frozen=True)
class ActuatorFault:
    """The faults of one actuator; the defaults are a healthy strip."""

    resistance_factor: float = 1.0
    open_circuit: bool = False
    short_circuit: bool = False
    dehydration_rate_per_s: float = 0.0
    stuck: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, 'resistance_factor', _number(
            'resistance_factor', self.resistance_factor, *RESISTANCE_FACTOR_RANGE))
        object.__setattr__(self, 'dehydration_rate_per_s', _number(
            'dehydration_rate_per_s', self.dehydration_rate_per_s,
            *DEHYDRATION_RATE_RANGE_PER_S))
        for name in ('open_circuit', 'short_circuit', 'stuck'):
            object.__setattr__(self, name, _flag(name, getattr(self, name)))
        if self.open_circuit and self.short_circuit:
            raise ConfigError('open_circuit and short_circuit together: a strip is one or '
                              'the other')

    @property
    def healthy(self) -> bool:
        """Return whether this is no fault at all."""
        return self == HEALTHY

    def describe(self) -> str:
        """Return the faults in words ('' when healthy)."""
        words = []
        if self.resistance_factor != 1.0:
            words.append(f'electrode resistance x{self.resistance_factor:g}')
        if self.open_circuit:
            words.append('open circuit')
        if self.short_circuit:
            words.append('short circuit')
        if self.dehydration_rate_per_s > 0.0:
            words.append(f'drying at {self.dehydration_rate_per_s:g}/s')
        if self.stuck:
            words.append('stuck')
        return ', '.join(words)


HEALTHY = ActuatorFault()


@dataclass(frozen=True)
class EncoderFault:
    """The encoder's faults; the defaults are a healthy encoder."""

    dropout: bool = False
    frozen: bool = False
    extra_noise_counts: float = 0.0

    def __post_init__(self) -> None:
        for name in ('dropout', 'frozen'):
            object.__setattr__(self, name, _flag(name, getattr(self, name)))
        object.__setattr__(self, 'extra_noise_counts', _number(
            'extra_noise_counts', self.extra_noise_counts, *ENCODER_NOISE_RANGE_COUNTS))

    def describe(self) -> str:
        """Return the faults in words ('' when healthy)."""
        words = [w for w, on in (('dropout', self.dropout), ('frozen', self.frozen)) if on]
        if self.extra_noise_counts > 0.0:
            words.append(f'+{self.extra_noise_counts:g} counts noise')
        return ', '.join(words)


@dataclass(frozen=True)
class Faults:
    """Every injected fault: per actuator (``()``: none), the encoder, the command delay."""

    actuators: tuple[ActuatorFault, ...] = ()
    encoder: EncoderFault = field(default_factory=EncoderFault)
    command_delay_s: float = 0.0

    def __post_init__(self) -> None:
        acts = tuple(self.actuators)
        for k, a in enumerate(acts):
            if not isinstance(a, ActuatorFault):
                raise ConfigError(f'actuator fault {k + 1}: {excerpt(a)} is not an '
                                  'ActuatorFault')
        object.__setattr__(self, 'actuators', acts)
        object.__setattr__(self, 'command_delay_s', _number(
            'command_delay_s', self.command_delay_s, *COMMAND_DELAY_RANGE_S))

    def actuator(self, k: int) -> ActuatorFault:
        """Return actuator k's faults (0-based; healthy beyond the tuple)."""
        return self.actuators[k] if k < len(self.actuators) else HEALTHY

    def for_actuators(self, n: int) -> tuple[ActuatorFault, ...]:
        """Return one fault per actuator of an n-actuator motor; ConfigError if more given."""
        if len(self.actuators) > n:
            raise ConfigError(f'faults for {len(self.actuators)} actuators, the motor has {n}')
        return tuple(self.actuator(k) for k in range(n))

    def with_actuator(self, k: int, **changes: Any) -> 'Faults':
        """Return these faults with actuator k's changed (0-based)."""
        acts = list(self.actuators) + [HEALTHY] * max(0, k + 1 - len(self.actuators))
        acts[k] = replace(acts[k], **changes)
        return replace(self, actuators=tuple(acts))

    def describe(self, names: Sequence[str] | None = None) -> str:
        """Return the faults in words ('' when there are none)."""
        parts = []
        for k, a in enumerate(self.actuators):
            if not a.healthy:
                name = names[k] if names is not None and k < len(names) else f'actuator {k + 1}'
                parts.append(f'{name}: {a.describe()}')
        if self.encoder.describe():
            parts.append(f'encoder: {self.encoder.describe()}')
        if self.command_delay_s > 0.0:
            parts.append(f'commands delayed {self.command_delay_s:g} s')
        return '; '.join(parts)


def series_resistance_ohm(fault: ActuatorFault, electrode_ohm: float,
                          diffusion_ohm: float) -> float:
    """Return the series resistance of eq (1) with ``fault`` (inf for an open circuit)."""
    if fault.open_circuit:
        return math.inf
    return fault.resistance_factor * electrode_ohm + diffusion_ohm


class FaultyEncoder:
    """An :class:`.drive.Encoder` with its faults: ``read`` returns None in a dropout."""

    def __init__(self, encoder: Encoder, fault: EncoderFault | None = None, seed: int = 0):
        """Wrap ``encoder``; ``seed``: of the extra noise (not the encoder's own seed)."""
        self.encoder = encoder
        self.fault = fault or EncoderFault()
        self._rng = np.random.default_rng(seed)
        self._seed = seed
        self._frozen_count: int | None = None

    def reset(self) -> None:
        """Forget the history (the encoder's and the frozen count)."""
        self.encoder.reset()
        self._rng = np.random.default_rng(self._seed)
        self._frozen_count = None

    def set_fault(self, fault: EncoderFault) -> None:
        """Take new faults (a newly frozen encoder keeps its next count)."""
        if not fault.frozen:
            self._frozen_count = None
        self.fault = fault

    def read(self, angle_rad: float, t_s: float) -> tuple[float, float] | None:
        """Return (angle rad, speed estimate rad/s), or None while the encoder drops out."""
        if self.fault.dropout:
            return None
        enc = self.encoder
        extra = self.fault.extra_noise_counts
        if extra > 0.0:
            angle_rad = angle_rad + self._rng.normal(0.0, extra) * enc.resolution_rad
        if self.fault.frozen:            # the same count, no noise on it: it is not read
            if self._frozen_count is None:
                self._frozen_count = enc.count(angle_rad)
            return enc.read_count(self._frozen_count, t_s)
        return enc.read(angle_rad, t_s)


class CommandDelay:
    """A command path that delivers each command ``delay_s`` after it was sent."""

    def __init__(self, delay_s: float, initial: Any):
        self.delay_s = _number('command_delay_s', delay_s, *COMMAND_DELAY_RANGE_S)
        self._current = initial
        self._queue: deque[tuple[float, Any]] = deque()

    def set_delay(self, delay_s: float) -> None:
        """Change the delay (the commands in flight keep their send times)."""
        self.delay_s = _number('command_delay_s', delay_s, *COMMAND_DELAY_RANGE_S)

    def send(self, t_s: float, command: Any) -> None:
        """Send ``command`` at time ``t_s``."""
        if self.delay_s <= 0.0 and not self._queue:
            self._current = command
            return
        self._queue.append((float(t_s), command))

    def at(self, t_s: float) -> Any:
        """Return the command in effect at ``t_s``: the last one sent by ``t_s - delay``."""
        due = float(t_s) - self.delay_s
        q = self._queue
        while q and q[0][0] <= due + 1e-12:
            self._current = q.popleft()[1]
        return self._current

    @property
    def in_flight(self) -> int:
        """Return how many commands are sent and not yet in effect."""
        return len(self._queue)


#: ``--fault`` words of an actuator and what they set.
_ACTUATOR_WORDS = {'resistance': 'resistance_factor', 'open': 'open_circuit',
                   'short': 'short_circuit', 'dehydration': 'dehydration_rate_per_s',
                   'stuck': 'stuck'}
_ENCODER_WORDS = {'dropout': 'dropout', 'frozen': 'frozen', 'noise': 'extra_noise_counts'}


@dataclass(frozen=True)
class TimedFault:
    """One parsed ``--fault``: what to change, and from when (s)."""

    target: str                 # 'actuator', 'encoder' or 'command'
    index: int                  # the actuator (0-based), else -1
    name: str                   # the field of ActuatorFault / EncoderFault, or 'delay'
    value: Any
    at_s: float = 0.0

    def apply(self, faults: Faults) -> Faults:
        """Return ``faults`` with this one set."""
        if self.target == 'actuator':
            return faults.with_actuator(self.index, **{self.name: self.value})
        if self.target == 'encoder':
            return replace(faults, encoder=replace(faults.encoder, **{self.name: self.value}))
        return replace(faults, command_delay_s=self.value)


def parse_fault(text: str, n_actuators: int) -> TimedFault:
    """Parse ``TARGET:WORD[=VALUE][@T]``; ConfigError naming the problem.

    TARGET is an actuator number (1-based), ``encoder`` or ``command``. Actuator words:
    ``resistance=F``, ``open``, ``short``, ``dehydration=RATE``, ``stuck``; encoder:
    ``dropout``, ``frozen``, ``noise=COUNTS``; command: ``delay=S``. ``@T``: from
    simulated time T s (default 0).
    """
    body, at, when = text.partition('@')
    at_s = 0.0
    if at:
        try:
            at_s = float(when)
        except ValueError:
            raise ConfigError(f'fault {excerpt(text)}: @{excerpt(when)} is not a time') from None
        if not (math.isfinite(at_s) and at_s >= 0.0):
            raise ConfigError(f'fault {excerpt(text)}: @{when} must be a time >= 0 s')
    target, colon, rest = body.partition(':')
    word, eq, value_text = rest.partition('=')
    target, word = target.strip(), word.strip()
    if not colon or not word:
        raise ConfigError(f'fault {excerpt(text)}: expected TARGET:WORD[=VALUE][@T], e.g. '
                          '2:open, 1:resistance=5@10, encoder:frozen, command:delay=0.5')
    if target == 'encoder':
        words, kind, index = _ENCODER_WORDS, 'encoder', -1
    elif target == 'command':
        words, kind, index = {'delay': 'delay'}, 'command', -1
    else:
        try:
            index = int(target) - 1
        except ValueError:
            raise ConfigError(f'fault {excerpt(text)}: {excerpt(target)} is not an actuator '
                              f'number (1-{n_actuators}), encoder or command') from None
        if not 0 <= index < n_actuators:
            raise ConfigError(f'fault {excerpt(text)}: actuator {index + 1} is not in the '
                              f'motor (1-{n_actuators})')
        words, kind = _ACTUATOR_WORDS, 'actuator'
    if word not in words:
        raise ConfigError(f'fault {excerpt(text)}: {excerpt(word)} is not a {kind} fault; '
                          f'one of {sorted(words)}')
    name = words[word]
    default = {'actuator': HEALTHY, 'encoder': EncoderFault()}.get(kind)
    numeric = default is None or not isinstance(getattr(default, name), bool)  # (delay: s)
    if numeric:
        if not eq:
            raise ConfigError(f'fault {excerpt(text)}: {word} needs a value ({word}=...)')
        try:
            value: Any = float(value_text)
        except ValueError:
            raise ConfigError(f'fault {excerpt(text)}: {excerpt(value_text)} is not a '
                              'number') from None
    else:
        if eq and value_text.strip() not in ('true', 'false'):
            raise ConfigError(f'fault {excerpt(text)}: {word} is on or off ({word}, '
                              f'{word}=false)')
        value = not eq or value_text.strip() == 'true'
    parsed = TimedFault(kind, index, name, value, at_s)
    try:
        parsed.apply(Faults())          # checks the value
    except ConfigError as exc:
        raise ConfigError(f'fault {excerpt(text)}: {exc}') from None
    return parsed


def run_with_faults(sim: Any, u_series: np.ndarray, dt_s: float,
                    timed: Sequence[TimedFault], encoder: Any = None) -> dict[str, np.ndarray]:
    """Run ``sim`` through ``u_series`` (commands, one row per step) with timed faults.

    Each :class:`TimedFault` takes effect at the first step starting at or after its
    time (on top of ``sim.faults``); row i is the command sent at ``i dt``, applied as the
    command path's delay says (:class:`CommandDelay`). Returns ``sim.run``'s trace with
    the voltages applied and, given an :class:`.drive.Encoder`, ``encoder_angle_rad``
    (read at every step's end through :class:`FaultyEncoder`; NaN in a dropout).
    """
    u_series = np.asarray(u_series, dtype=float)
    n = u_series.shape[0]
    events = sorted(timed, key=lambda f: f.at_s)
    starts = [min(n, int(math.ceil(f.at_s / dt_s - 1e-9))) for f in events]
    # the faults in force over each stretch of steps between the faults' times
    edges = sorted({0, n, *starts})
    segments = []
    state, e = sim.faults, 0
    for a, b in zip(edges[:-1], edges[1:]):
        while e < len(events) and starts[e] <= a:
            state = events[e].apply(state)
            e += 1
        segments.append((a, b, state))
    # the command path: which row is in effect at each step (the delay may change)
    path = CommandDelay(0.0, -1)
    applied = np.empty(n, dtype=int)
    for a, b, state in segments:
        path.set_delay(state.command_delay_s)
        for i in range(a, b):
            path.send(i * dt_s, i)
            applied[i] = path.at(i * dt_s)
    u = np.where(applied[:, None] >= 0, u_series[np.maximum(applied, 0)], 0.0)
    # the physics, segment by segment
    parts = []
    for a, b, state in segments:
        sim.set_faults(state)
        parts.append(sim.run(u[a:b], dt_s))
    trace = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]} if parts else {}
    if encoder is not None and parts:
        reader = FaultyEncoder(encoder, seed=encoder.seed + 1)
        angles = np.empty(n)
        for a, b, state in segments:
            reader.set_fault(state.encoder)
            for i in range(a, b):
                got = reader.read(trace['rotor_angle_rad'][i], trace['time_s'][i])
                angles[i] = math.nan if got is None else got[0]
        trace['encoder_angle_rad'] = angles
    return trace
