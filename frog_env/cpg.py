"""Coupled Hopf-oscillator central pattern generator (paper eqs 1-4), pure numpy.

One oscillator per leg; the state is a float array of shape ``(4, 2)`` whose row ``i`` is
``(x_i, y_i)`` of leg ``LEGS[i]`` (``("LF", "RF", "LH", "RH")``). Signals are dimensionless and
normalised (``mu = 1``): amplitudes come from the motion-amplitude stage (eqs 5-8).

Phase convention, used by every function here: ``(x, y) = r (cos phi, sin phi)`` and the
oscillator turns counter-clockwise (``dphi/dt = omega > 0``).

* ``y > 0``: stance. ``x`` runs from +1 to -1, the hip sweeps back and pushes the trunk on.
* ``y < 0``: swing. ``x`` runs from -1 to +1, the leg swings forward.
* ``phi = 0``  (``x = +1``): touchdown, start of stance, anterior extreme position (AEP).
* ``phi = pi`` (``x = -1``): lift-off, start of swing, posterior extreme position (PEP).

Gaits are phase offsets ``o_i`` in cycles (:data:`GAIT_OFFSETS`): leg ``i`` does everything
``o_i`` of a cycle *later* than a leg with offset 0, so its phase is *smaller* by
``2 pi o_i``. The coupling of eqs 1-2 pulls ``(x_i, y_i)`` towards ``R(theta_ij) (x_j, y_j)``
with ``theta_ij = 2 pi (o_j - o_i)`` (:func:`phase_differences`).

Because ``omega_stance != omega_swing`` (eq 4), a constant phase *angle* difference is not a
constant *time* offset: two legs a quarter cycle apart in time are ``pi/2`` apart in phase
only while both are in the same half of the cycle. The coupling acts on the angles
``theta_ij``, so at the lock the instantaneous phase differences vary within each cycle
instead of staying at ``theta_ij``. The touchdown *times* still settle at the commanded fractions
of the period for all four gaits: each offset pattern maps onto itself under a time shift
(half a period for trot, pace and bound, a quarter for walk) combined with a relabelling of
the legs, and the equal-gain all-to-all coupling respects that symmetry.

The coupling also adds to the amplitude: at a perfect lock the radial part of the coupling
is ``3 K r`` and the limit cycle radius becomes ``sqrt(mu + 3 K / alpha)`` instead of
``sqrt(mu)`` (:func:`locked_radius`). The defaults keep ``3 K / alpha`` small (3 %, radius
1.015); :func:`normalised` removes the remainder by projecting onto the unit circle.
The finite switch sharpness ``b`` and the coupling also shorten the period slightly (about
1.3 % with the defaults; the shortening grows with ``K T``, so scale ``coupling`` with the
frequency, ``K T`` about 0.4, when slowing the gait).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
from numpy.typing import ArrayLike, NDArray

from frog_env import libm
from frog_env.checks import check_fields
from frog_env.constants import LEGS, N_LEGS

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

GAIT_OFFSETS: Mapping[str, tuple[float, float, float, float]] = MappingProxyType(
    {
        # Paper, sec. IV: walk RF -> LH -> RH -> LF at 0, 1/4, 1/2, 3/4 of a cycle.
        "walk": (0.75, 0.0, 0.25, 0.5),
        # Extension: the lateral-sequence walk (crawl) RF -> LH -> LF -> RH. Unlike the
        # paper's diagonal sequence it lets the trunk stay inside the support triangle
        # while moving forward only (see frog_env.sequencer).
        "crawl": (0.5, 0.0, 0.25, 0.75),
        # Paper, sec. IV: trot RF+LH -> RH+LF.
        "trot": (0.5, 0.0, 0.0, 0.5),
        # Usual pairs: pace = left pair then right pair; bound = fore pair then hind pair.
        "pace": (0.0, 0.5, 0.0, 0.5),
        "bound": (0.0, 0.0, 0.5, 0.5),
    }
)
"""Phase offsets (cycles, ``LEGS`` order) of each gait; a larger offset means a later leg."""


def _check_positive(name: str, value: float) -> None:
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be finite and > 0, got {value!r}")


@dataclass(frozen=True)
class CPGConfig:
    """Parameters of eqs 1-4. Defaults: period 0.8 s, duty factor 0.75."""

    alpha: float = 50.0
    """Convergence rate to the limit cycle (1/s), eqs 1-2."""
    mu: float = 1.0
    """Squared limit-cycle amplitude (dimensionless); 1 = normalised output, eqs 1-2."""
    b: float = 50.0
    """Sharpness of the stance/swing frequency switch (1/unit of y), eq 4."""
    omega_stance: float = math.pi / 0.6
    """Angular frequency in stance, y > 0 (rad/s), eq 4. Default: 0.6 s stance."""
    omega_swing: float = math.pi / 0.2
    """Angular frequency in swing, y < 0 (rad/s), eq 4. Default: 0.2 s swing."""
    coupling: float = 0.5
    """Coupling gain K^x_ij = K^y_ij for every j != i (1/s), eqs 1-2."""

    def __post_init__(self) -> None:
        check_fields(self)
        for name in ("alpha", "mu", "b", "omega_stance", "omega_swing", "coupling"):
            _check_positive(name, getattr(self, name))

    @property
    def period(self) -> float:
        """Oscillation period T = pi/omega_swing + pi/omega_stance (s), paper sec. II-A."""
        return math.pi / self.omega_swing + math.pi / self.omega_stance

    @property
    def duty_factor(self) -> float:
        """Fraction of the period spent in stance, (pi/omega_stance) / T."""
        return (math.pi / self.omega_stance) / self.period

    @classmethod
    def from_timing(cls, period: float, duty_factor: float, **kwargs: float) -> CPGConfig:
        """Config with the given period (s) and duty factor (0 < beta < 1), inverting T."""
        _check_positive("period", period)
        if not (math.isfinite(duty_factor) and 0.0 < duty_factor < 1.0):
            raise ValueError(f"duty_factor must be in (0, 1), got {duty_factor!r}")
        return cls(
            omega_stance=math.pi / (duty_factor * period),
            omega_swing=math.pi / ((1.0 - duty_factor) * period),
            **kwargs,
        )


def gait_offsets(gait: str) -> tuple[float, float, float, float]:
    """Offsets (cycles) of a named gait; ValueError listing the known names otherwise."""
    try:
        return GAIT_OFFSETS[gait]
    except KeyError:
        raise ValueError(f"unknown gait {gait!r}; expected one of {sorted(GAIT_OFFSETS)}") from None


def phase_differences(offsets: ArrayLike) -> FloatArray:
    """theta_ij = 2 pi (o_j - o_i) (rad), shape (4, 4): the phase differences of eqs 1-2.

    At the lock ``phi_i = phi_j + theta_ij``, i.e. ``(x_i, y_i) = R(theta_ij) (x_j, y_j)``.
    """
    o = np.asarray(offsets, dtype=np.float64)
    if o.shape != (N_LEGS,) or not np.all(np.isfinite(o)):
        raise ValueError(f"offsets must be 4 finite numbers, got {o.tolist()}")
    return 2.0 * np.pi * (o[None, :] - o[:, None])


def frequency(y: ArrayLike, cfg: CPGConfig | _Rows) -> FloatArray:
    """omega_i (rad/s) of eq 4: omega_stance/(exp(-b y)+1) + omega_swing/(exp(b y)+1).

    The logistic is evaluated as ``(1 + tanh(b y / 2)) / 2``, which never overflows.
    """
    stance = 0.5 * (1.0 + np.tanh(0.5 * cfg.b * np.asarray(y, dtype=np.float64)))
    return cfg.omega_stance * stance + cfg.omega_swing * (1.0 - stance)


def radius(state: ArrayLike) -> FloatArray:
    """r_i = sqrt(x_i^2 + y_i^2) of eq 3, shape (4,) (or (..., 4) for a batch of states)."""
    s = np.asarray(state, dtype=np.float64)
    return np.hypot(s[..., 0], s[..., 1])


def derivative(state: ArrayLike, theta: ArrayLike, cfg: CPGConfig) -> FloatArray:
    """d(x_i, y_i)/dt of eqs 1-2 for all legs at once, shape (4, 2) (1/s).

    ``theta`` is the (4, 4) matrix of :func:`phase_differences`; the coupling sums
    ``K (R(theta_ij) (x_j, y_j))`` over ``j != i`` with ``K = cfg.coupling``.
    """
    s = np.asarray(state, dtype=np.float64)
    return _derivative(s[None], _Coupling.of(theta, cfg, len(s)), cfg)[0]


@dataclass(frozen=True, eq=False)
class _Coupling:
    """The parts of eqs 1-2 that depend only on theta_ij and K, computed once per step
    instead of in every RK4 stage, laid out so that one product and one sum over ``j`` give
    the coupling of every (leg, equation): row ``2 i + k`` of ``rot_x`` and ``rot_y`` holds
    row ``k`` of R(theta_ij) over ``j`` (k = 0: the x equation, 1: y), of ``gain`` K_ij
    (zero on the diagonal). (8, 4) arrays shared by a batch, or (k, 8, 4): one per CPG."""

    rot_x: FloatArray
    rot_y: FloatArray
    gain: FloatArray

    @classmethod
    def of(cls, theta: ArrayLike, cfg: CPGConfig, n: int = N_LEGS) -> _Coupling:
        th = np.asarray(theta, dtype=np.float64)
        cos, sin = np.cos(th), np.sin(th)

        def rows(k0: FloatArray, k1: FloatArray) -> FloatArray:
            return np.stack([k0, k1], axis=1).reshape(2 * n, n)  # [2 i + k, j]

        gain = cfg.coupling * (1.0 - np.eye(n))
        return cls(rows(cos, sin), rows(-sin, cos), rows(gain, gain))


_SWAP_SIGN = np.array([-1.0, 1.0])
"""(-omega y, +omega x) from omega (y, x): the rotation term of eqs 1-2."""


def _derivative(s: FloatArray, c: _Coupling, cfg: CPGConfig | _Rows) -> FloatArray:
    """:func:`derivative` of a float64 batch of states, shape (k, n, 2): k CPGs with shared
    or per-CPG (stacked) coupling terms and parameters, in one set of numpy calls.

    Both equations at once; every element is computed with the same floating-point
    operations as writing eqs 1 and 2 out separately for one CPG (negation is exact), so a
    CPG's result does not depend on the batch it is in."""
    x, y = s[:, :, 0], s[:, :, 1]
    growth = cfg.alpha * (cfg.mu - (x * x + y * y))  # eqs 1-3: alpha (mu - r^2)
    omega = frequency(y, cfg)  # eq 4
    # sum_j K_ij R(theta_ij) (x_j, y_j): rows cos x_j - sin y_j and sin x_j + cos y_j
    terms = c.gain * (c.rot_x * x[:, None, :] + c.rot_y * y[:, None, :])
    couple = terms.sum(axis=2).reshape(s.shape)
    # eq 1: alpha (mu - r^2) x - omega y + coupling; eq 2: ... y + omega x + coupling
    return growth[:, :, None] * s + omega[:, :, None] * s[:, :, ::-1] * _SWAP_SIGN + couple


def rk4_step(state: ArrayLike, theta: ArrayLike, cfg: CPGConfig, dt: float) -> FloatArray:
    """One classical Runge-Kutta step of eqs 1-2 over ``dt`` (s).

    Stable for ``dt`` up to about 0.01 s with the defaults (the stiffest terms are the radial
    rate ``2 alpha mu`` and the eq 4 switch, about ``b |omega_swing - omega_stance| / 4``).
    """
    s = np.asarray(state, dtype=np.float64)
    return _rk4_step(s[None], _Coupling.of(theta, cfg, len(s)), cfg, dt)[0]


def _rk4_step(s: FloatArray, c: _Coupling, cfg: CPGConfig | _Rows, dt: float) -> FloatArray:
    """:func:`rk4_step` of a (k, n, 2) batch (elementwise: any batch size, same bits)."""
    k1 = _derivative(s, c, cfg)
    k2 = _derivative(s + 0.5 * dt * k1, c, cfg)
    k3 = _derivative(s + 0.5 * dt * k2, c, cfg)
    k4 = _derivative(s + dt * k3, c, cfg)
    return s + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def integrate(
    state: ArrayLike, theta: ArrayLike, cfg: CPGConfig, dt: float, substeps: int = 1
) -> FloatArray:
    """Advance eqs 1-2 by ``dt`` (s) with ``substeps`` equal RK4 steps."""
    if substeps < 1:
        raise ValueError(f"substeps must be >= 1, got {substeps}")
    s = np.asarray(state, dtype=np.float64)
    h = dt / substeps
    c = _Coupling.of(theta, cfg, len(s))
    s = s[None]
    for _ in range(substeps):
        s = _rk4_step(s, c, cfg, h)
    return s[0]


def _read_only(a: FloatArray) -> FloatArray:
    a.setflags(write=False)
    return a


def limit_cycle_state(offsets: ArrayLike, phase0: float = 0.0) -> FloatArray:
    """Unit-circle state with phi_i = phase0 - 2 pi o_i (rad), shape (4, 2).

    ``phase0 = 0`` puts the offset-0 legs at touchdown (AEP, stance start).
    """
    o = np.asarray(offsets, dtype=np.float64)
    if o.shape != (N_LEGS,):
        raise ValueError(f"offsets must have shape (4,), got {o.shape}")
    phi = phase0 - 2.0 * np.pi * o
    return np.column_stack([np.cos(phi), np.sin(phi)])


def phases(state: ArrayLike) -> FloatArray:
    """phi_i = atan2(y_i, x_i) wrapped to [0, 2 pi) (rad), shape (4,)."""
    s = np.asarray(state, dtype=np.float64)
    return np.mod(libm.atan2(s[:, 1], s[:, 0]), 2.0 * np.pi)


def normalised(state: ArrayLike) -> FloatArray:
    """The state projected onto the unit circle, (cos phi_i, sin phi_i): amplitude exactly 1
    (elementwise: a (4, 2) state or a (..., 4, 2) batch)."""
    s = np.asarray(state, dtype=np.float64)
    r = radius(s)
    return s / np.where(r > 0.0, r, 1.0)[..., None]


def rotate(state: ArrayLike, angle: ArrayLike) -> FloatArray:
    """Each oscillator's state rotated counter-clockwise by ``angle[..., i]`` (rad), shape
    (..., 4, 2): one CPG's (4, 2) state or a batch of them."""
    s = np.asarray(state, dtype=np.float64)
    a = np.asarray(angle, dtype=np.float64)
    c, sn = np.cos(a), np.sin(a)
    x, y = s[..., 0], s[..., 1]
    return np.stack([c * x - sn * y, sn * x + c * y], axis=-1)


def uniform_phase(phi: ArrayLike, duty_factor: float) -> FloatArray:
    """Phase in cycles [0, 1) that grows linearly in time on the eq. 4 limit cycle.

    Stance (phi in [0, pi)) takes the fraction ``duty_factor`` of the cycle, swing the rest,
    so ``uniform_phase`` differences are time offsets in periods, the quantity the gait
    offsets of :data:`GAIT_OFFSETS` prescribe.
    """
    p = np.mod(np.asarray(phi, dtype=np.float64), 2.0 * np.pi)
    return np.where(
        p < np.pi,
        duty_factor * p / np.pi,
        duty_factor + (1.0 - duty_factor) * (p - np.pi) / np.pi,
    )


def locked_radius(cfg: CPGConfig, n_legs: int = N_LEGS) -> float:
    """Radius sqrt(mu + (n-1) K / alpha) of the limit cycle at a perfect phase lock."""
    return math.sqrt(cfg.mu + (n_legs - 1) * cfg.coupling / cfg.alpha)


def crossings(before: ArrayLike, after: ArrayLike) -> tuple[BoolArray, BoolArray]:
    """Legs that crossed phi = 0 (stance start) and phi = pi (swing start) between two states.

    Stance start: ``y`` goes from < 0 to >= 0 with ``x > 0``. Swing start: ``y`` goes from
    > 0 to <= 0 with ``x < 0``. Valid while a step turns each oscillator by less than pi.
    States are (4, 2), or (k, 4, 2) for a batch (then the flags are (k, 4)).
    """
    b = np.asarray(before, dtype=np.float64)
    a = np.asarray(after, dtype=np.float64)
    if b.ndim == 2:
        stance, swing = _crossings(b[None], a[None])
        return stance[0], swing[0]
    return _crossings(b, a)


def _crossings(b: FloatArray, a: FloatArray) -> tuple[BoolArray, BoolArray]:
    """:func:`crossings` of (k, 4, 2) batches."""
    yb, ya, xa = b[:, :, 1], a[:, :, 1], a[:, :, 0]
    stance = (yb < 0.0) & (ya >= 0.0) & (xa > 0.0)
    swing = (yb > 0.0) & (ya <= 0.0) & (xa < 0.0)
    return stance, swing


class CPG:
    """Stateful four-leg CPG: gait switching, config changes and phase events.

    ``set_gait`` changes only ``theta_ij``; the eq 1-2 coupling then moves the oscillators
    smoothly to the new offsets. ``step`` integrates and records in ``last_events`` which legs
    started stance (crossed phi = 0, touchdown) and swing (crossed phi = pi, lift-off).
    """

    def __init__(self, cfg: CPGConfig | None = None, gait: str = "trot", phase0: float = 0.0):
        self.cfg: CPGConfig = CPGConfig() if cfg is None else cfg
        self.gait: str = gait
        self.theta: FloatArray = _read_only(phase_differences(gait_offsets(gait)))
        self.state: FloatArray = limit_cycle_state(gait_offsets(gait), phase0)
        self.time: float = 0.0
        self.phase_rate: FloatArray = np.zeros(N_LEGS)
        """Extra phase velocity (rad/s) per leg, added as a rotation of the state in every
        substep (extension: explicit phase control at gait switches; 0 = the paper's CPG)."""
        none = np.zeros(N_LEGS, dtype=bool)
        self.last_events: tuple[BoolArray, BoolArray] = (none, none.copy())
        self._coupling_cache: tuple[FloatArray, CPGConfig, _Coupling] | None = None

    def set_gait(self, gait: str) -> None:
        """Command a new gait: new theta_ij (eqs 1-2), state untouched."""
        self.theta = _read_only(phase_differences(gait_offsets(gait)))
        self.gait = gait

    def set_config(self, cfg: CPGConfig) -> None:
        """Replace the parameters (e.g. frequencies of eq 4) from the next step on."""
        self.cfg = cfg

    def step(self, dt: float, substeps: int = 1) -> FloatArray:
        """Advance by ``dt`` (s) in ``substeps`` RK4 steps; returns the new state (4, 2).

        ``last_events = (stance_started, swing_started)``, bool arrays in ``LEGS`` order,
        flags the crossings found in any substep. The same code as :func:`step_together`
        (a batch of one).
        """
        step_together((self,), dt, substeps)
        return self.state

    def peek(self, dt: float) -> FloatArray:
        """The state one RK4 step of ``dt`` (s) ahead, without the ``phase_rate`` rotation
        and without changing the CPG (a look-ahead, e.g. for the feed-forward)."""
        return peek_together((self,), dt)[0]

    def batch_key(self) -> tuple[str, CPGConfig]:
        """CPGs with equal keys share ``theta`` and ``cfg``: one batch of eqs 1-4."""
        return self.gait, self.cfg

    def _coupling(self) -> _Coupling:
        """The coupling terms of the current ``theta`` and ``cfg``, recomputed only when
        either object is replaced (``theta`` is read-only, so it cannot change in place)."""
        cache = self._coupling_cache
        if cache is None or cache[0] is not self.theta or cache[1] is not self.cfg:
            cache = (self.theta, self.cfg, _Coupling.of(self.theta, self.cfg))
            self._coupling_cache = cache
        return cache[2]

    def phases(self) -> FloatArray:
        """Current phase of each leg (rad, [0, 2 pi)), ``LEGS`` order."""
        return phases(self.state)

    def __repr__(self) -> str:
        phi = ", ".join(f"{leg}={p:.2f}" for leg, p in zip(LEGS, self.phases(), strict=True))
        return f"CPG(gait={self.gait!r}, t={self.time:.3f}, phases=({phi}))"


def _check_step(dt: float, substeps: int) -> None:
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be finite and > 0, got {dt!r}")
    if substeps < 1:
        raise ValueError(f"substeps must be >= 1, got {substeps}")


@dataclass(frozen=True, eq=False)
class _Rows:
    """The parameters of eqs 1-4 for a batch of CPGs with different configs, one row each
    ((k, 1) arrays, read where :func:`_derivative` reads a :class:`CPGConfig`): the same
    operations per element as a CPG's own config, so the same bits."""

    alpha: FloatArray
    mu: FloatArray
    b: FloatArray
    omega_stance: FloatArray
    omega_swing: FloatArray

    @classmethod
    def of(cls, cfgs: Sequence[CPGConfig]) -> _Rows:
        rows = np.array([[c.alpha, c.mu, c.b, c.omega_stance, c.omega_swing] for c in cfgs])
        return cls(*(rows[:, j : j + 1] for j in range(5)))


def _batch(cpgs: Sequence[CPG]) -> tuple[_Coupling, CPGConfig | _Rows]:
    """The coupling terms and parameters of ``cpgs`` integrated as one (k, 4, 2) batch:
    shared when every CPG has the same gait and config (:meth:`CPG.batch_key`), else
    stacked per CPG ((k, 8, 4) coupling rows, :class:`_Rows`)."""
    first = cpgs[0]
    key = first.batch_key()
    if len(cpgs) == 1 or all(c.batch_key() == key for c in cpgs):
        return first._coupling(), first.cfg
    shared: dict[tuple[str, CPGConfig], _Coupling] = {}
    per = [shared.setdefault(c.batch_key(), c._coupling()) for c in cpgs]
    coupling = _Coupling(
        np.array([c.rot_x for c in per]),
        np.array([c.rot_y for c in per]),
        np.array([c.gain for c in per]),
    )
    return coupling, _Rows.of([c.cfg for c in cpgs])


def _stacked(cpgs: Sequence[CPG]) -> FloatArray:
    if len(cpgs) == 1:
        return np.asarray(cpgs[0].state, dtype=np.float64)[None]
    return np.array([cpg.state for cpg in cpgs]).astype(np.float64, copy=False)


def step_together(cpgs: Sequence[CPG], dt: float, substeps: int = 1) -> None:
    """:meth:`CPG.step` of every CPG in ``cpgs``, integrated as one (k, 4, 2) batch (their
    coupling terms and parameters stacked when gaits or configs differ), so the numpy calls
    per step do not grow with k.

    Each CPG ends in exactly the state (bit for bit) and with the events it would have had
    stepped alone: the operations on its elements are the same, only the batch is wider.
    """
    _check_step(dt, substeps)
    if not cpgs:
        return
    h = dt / substeps
    coupling, cfg = _batch(cpgs)
    s = _stacked(cpgs)
    if len(cpgs) == 1:
        rate = np.asarray(cpgs[0].phase_rate, dtype=np.float64)[None]
    else:
        rate = np.array([cpg.phase_rate for cpg in cpgs])
    rotating = rate != 0.0
    some = bool(rotating.any())
    rotating = rotating.any(axis=1) if some else rotating[:, 0]
    every = some and bool(rotating.all())
    stance = np.zeros(s.shape[:2], dtype=bool)
    swing = np.zeros(s.shape[:2], dtype=bool)
    for _ in range(substeps):
        new = _rk4_step(s, coupling, cfg, h)
        if every:
            new = rotate(new, rate * h)
        elif some:
            new[rotating] = rotate(new[rotating], rate[rotating] * h)
        st, sw = _crossings(s, new)
        stance |= st
        swing |= sw
        s = new
    for k, cpg in enumerate(cpgs):
        cpg.state = s[k]
        cpg.time += dt
        cpg.last_events = (stance[k], swing[k])


def peek_together(cpgs: Sequence[CPG], dt: float) -> list[FloatArray]:
    """:meth:`CPG.peek` of every CPG in ``cpgs`` (batched as :func:`step_together`)."""
    if not cpgs:
        return []
    coupling, cfg = _batch(cpgs)
    return list(_rk4_step(_stacked(cpgs), coupling, cfg, dt))
