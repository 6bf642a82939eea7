"""Pectoral fin forces of the NRL vehicle (paper sections 4.4, 6.3; REFERENCE B2/B5).

The control variable is the rib-deflection multiple δ ∈ [0, 1] (0 rigid, 1 fully flexible). Fits for
the fin **pair** (each fin gives half):

  mean thrust  F̄_T(δ) = 0.06 + 0.06 δ + 0.12 δ²  N    (estimate, REFERENCE B5)
  mean lift    F̄_L(δ) = 0.1914 + 0.2742 δ        N    (paper eq. 6.2; up = -z body)
  peak-to-peak thrust 0.3 + 0.2 δ + 0.1 δ², lift 0.4 + 0.2 δ + 0.1 δ²  N (estimate, Fig. 7b shape)

Three force modes (paper Fig. 8):
  "mean"           F = F̄(δ)
  "mean_sinusoid"  F = F̄(δ) + ½·p2p(δ)·sin(2π s + φ), s = (t - t_stroke)·f the stroke phase
  "time_history"   F = table(δ, s), one stroke per δ on a grid, linear in δ and (periodic) in s.
                   The shipped table (data/fin_force_history.csv, made by tools/nrl_make_fin_history.py)
                   is **synthetic**: no CFD is available, it is mean + first and second harmonics with
                   the fits' mean and peak-to-peak, standing in for the paper's CFD time histories.

The command δ is latched at stroke boundaries: a new δ takes effect only when a new stroke (period
1/f = 0.5 s) starts (paper section 6.4, one kinematics set per stroke). With an actuation lag τ
(``FinFits.actuation_lag``, 0 in the estimated set, identified from the paper's margins in the identified
set: :mod:`linearise`, ``PAPER_LOOP``) the fin does the previous stroke's δ for the first τ of a stroke
(servo slew of the ribs to their new deflections).

The thrust fits are REFERENCE B5's estimates times k_T (``FinFits.thrust_scale``, 1 estimated; identified
against eq. 6.3 through the trim speed it sets): mean, ripple and the time-history table's thrust alike.

Loads on the body from the two fins (paper eq. 4.8): τ = Σ_fins [f; r × f], i.e.
X = f_lx + f_rx, Y = f_ly + f_ry, Z = f_lz + f_rz, K = y_l f_lz + y_r f_rz - (z_l f_ly + z_r f_ry),
M = z_l f_lx + z_r f_rx - (x_l f_lz + x_r f_rz), N = x_l f_ly + x_r f_ry - (y_l f_lx + y_r f_rx).
Each fin's lateral (spanwise) force points outward, so the two cancel for symmetric flapping.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from biouuv.components import backend as xp

from .parameters import FinFits, NRLParameters
from .rigid_body import skew

FIN_MODES = ("mean", "mean_sinusoid", "time_history")
DEFAULT_HISTORY_CSV = Path(__file__).resolve().parent / "data" / "fin_force_history.csv"
HISTORY_COLUMNS = ("delta", "phase", "thrust_pair_N", "lift_pair_N", "lateral_fin_N")


def _poly(coeffs: tuple[float, ...], delta):
    if xp.is_symbolic(delta):  # the same operations: δ⁰ = 1, δ¹ = δ, δ² = δ·δ (numpy squares), summed from 0
        total, power = 0, 1.0
        for c in coeffs:
            total = total + c * power
            power = power * delta
        return total
    return sum(c * np.asarray(delta, dtype=float) ** k for k, c in enumerate(coeffs))


def mean_thrust(delta, fits: FinFits):
    """F̄_T(δ) of the fin pair [N]: k_T (0.06 + 0.06 δ + 0.12 δ²), k_T = ``fits.thrust_scale``."""
    return fits.thrust_scale * _poly(fits.thrust_mean, delta)


def mean_lift(delta, fits: FinFits):
    """F̄_L(δ) of the fin pair, up positive [N] (paper eq. 6.2: 0.2742 δ + 0.1914)."""
    return _poly(fits.lift_mean, delta)


def thrust_peak_to_peak(delta, fits: FinFits):
    """Peak-to-peak thrust of the pair over a stroke [N] (scaled by k_T with the mean)."""
    return fits.thrust_scale * _poly(fits.thrust_p2p, delta)


def lift_peak_to_peak(delta, fits: FinFits):
    """Peak-to-peak lift of the pair over a stroke [N]."""
    return _poly(fits.lift_p2p, delta)


def lateral_peak_to_peak(delta, fits: FinFits):
    """Peak-to-peak lateral force of **one** fin (outward positive, zero mean) [N]."""
    return _poly(fits.lateral_p2p, delta)


def lift_slope(fits: FinFits) -> float:
    """dF̄_L/dδ [N] (0.2742, paper eq. 6.2)."""
    return float(fits.lift_mean[1])


def thrust_slope(delta: float, fits: FinFits) -> float:
    """dF̄_T/dδ at δ [N]."""
    return fits.thrust_scale * float(sum(k * c * delta ** (k - 1) for k, c in enumerate(fits.thrust_mean) if k > 0))


class FinForceTable:
    """One-stroke force histories on a (δ, phase) grid, read from CSV (see module doc).

    CSV: '#' comment lines, a header line with HISTORY_COLUMNS, then rows sorted by δ then phase,
    phase in [0, 1) with the same phase grid for every δ.
    """

    def __init__(self, path: str | Path = DEFAULT_HISTORY_CSV):
        self.path = Path(path)
        lines = [ln for ln in self.path.read_text().splitlines() if ln.strip() and not ln.startswith("#")]
        names = [c.strip() for c in lines[0].split(",")]
        missing = [c for c in HISTORY_COLUMNS if c not in names]
        if missing:
            raise ValueError(f"{self.path}: missing columns {missing}; expected {HISTORY_COLUMNS}")
        values = np.loadtxt(lines[1:], delimiter=",", ndmin=2)
        data = {c: values[:, names.index(c)] for c in HISTORY_COLUMNS}
        deltas = np.unique(data["delta"])
        phases = np.unique(data["phase"])
        if deltas.size * phases.size != values.shape[0]:
            raise ValueError(f"{self.path}: rows do not form a full (delta, phase) grid")
        order = np.lexsort((data["phase"], data["delta"]))
        data = {c: v[order] for c, v in data.items()}
        shape = (deltas.size, phases.size)
        self.deltas = deltas
        self.phases = phases
        self.thrust = data["thrust_pair_N"].reshape(shape)
        self.lift = data["lift_pair_N"].reshape(shape)
        self.lateral = data["lateral_fin_N"].reshape(shape)
        self._phase_ext = np.append(phases, phases[0] + 1.0)

    def __call__(self, delta: float, phase: float) -> tuple[float, float, float]:
        """(thrust of the pair, lift of the pair, lateral force of one fin) [N] at (δ, stroke phase)."""
        if xp.is_symbolic(delta, phase):
            return self._traced(delta, phase)
        d = float(np.clip(delta, self.deltas[0], self.deltas[-1]))
        i = int(np.clip(np.searchsorted(self.deltas, d) - 1, 0, self.deltas.size - 2))
        fd = (d - self.deltas[i]) / (self.deltas[i + 1] - self.deltas[i])
        s = float(phase) % 1.0
        ph = self._phase_ext
        j = int(np.clip(np.searchsorted(ph, s, side="right") - 1, 0, self.phases.size - 1))
        fs = (s - ph[j]) / (ph[j + 1] - ph[j])
        j1 = (j + 1) % self.phases.size

        def interp(tab: np.ndarray) -> float:
            lo = (1 - fs) * tab[i, j] + fs * tab[i, j1]
            hi = (1 - fs) * tab[i + 1, j] + fs * tab[i + 1, j1]
            return float((1 - fd) * lo + fd * hi)

        return interp(self.thrust), interp(self.lift), interp(self.lateral)

    def _traced(self, delta, phase) -> tuple:
        """:meth:`__call__` on symbols: the same bilinear interpolation on the same grid (δ clipped to it, the phase
        taken modulo 1, one stroke periodic), as CasADi's linear interpolant: the generated C keeps the table as
        data and looks it up (straight-line comparisons over the 21 × 64 grid made 800 kB of code, 0.4 ms a call).
        It forms the weights in its own order, so the two flavours agree to rounding, not to the bit."""
        import casadi  # the native generator's process only (this path runs when tracing)

        d = xp.clip(delta, self.deltas[0], self.deltas[-1])
        s = phase - xp.floor(phase)  # phase % 1.0
        grid = [self.deltas.tolist(), self._phase_ext.tolist()]
        out = []
        for name, tab in (("thrust", self.thrust), ("lift", self.lift), ("lateral", self.lateral)):
            periodic = np.concatenate((tab, tab[:, :1]), axis=1)  # phase 1 = phase 0 (j1 = (j + 1) mod n)
            lookup = casadi.interpolant(f"fin_{name}", "linear", grid, periodic.ravel(order="F"))
            out.append(lookup(casadi.vertcat(d, s)))
        return tuple(out)


def fin_forces(
    delta: float, phase: float, fits: FinFits, mode: str = "mean", table: FinForceTable | None = None
) -> tuple[float, float, float]:
    """(thrust, lift, lateral) of **one** fin [N] at rib deflection δ and stroke phase s ∈ [0, 1).

    Thrust along +x, lift up (-z), lateral outward; the pair values of the fits are halved. A traced ``mode``
    (the native generator's symbolic choice) computes the three and selects.
    """
    if not isinstance(mode, str):
        return xp.choose(
            mode == "mean",
            lambda: fin_forces(delta, phase, fits, "mean", table),
            lambda: xp.choose(
                mode == "mean_sinusoid",
                lambda: fin_forces(delta, phase, fits, "mean_sinusoid", table),
                lambda: fin_forces(delta, phase, fits, "time_history", table),
            ),
        )
    if mode == "mean":
        return 0.5 * xp.scalar(mean_thrust(delta, fits)), 0.5 * xp.scalar(mean_lift(delta, fits)), 0.0
    if mode == "mean_sinusoid":
        arg = 2.0 * np.pi * phase
        t = mean_thrust(delta, fits) + 0.5 * thrust_peak_to_peak(delta, fits) * xp.sin(arg + fits.phase_thrust)
        lf = mean_lift(delta, fits) + 0.5 * lift_peak_to_peak(delta, fits) * xp.sin(arg + fits.phase_lift)
        lat = 0.5 * lateral_peak_to_peak(delta, fits) * xp.sin(arg + fits.phase_lateral)
        return 0.5 * xp.scalar(t), 0.5 * xp.scalar(lf), xp.scalar(lat)
    if mode == "time_history":
        if table is None:
            raise ValueError("fin mode 'time_history' needs a FinForceTable (table=...)")
        t, lf, lat = table(delta, phase)
        return 0.5 * fits.thrust_scale * t, 0.5 * lf, lat
    raise ValueError(f"unknown fin force mode {mode!r}; choose one of {FIN_MODES}")


def fin_body_load(f_left: np.ndarray, f_right: np.ndarray, params: NRLParameters) -> np.ndarray:
    """τ_pec = Σ [f; r × f] over the left and right fins (paper eq. 4.8) [N, N·m], body axes."""
    r_l, r_r = params.fin_positions()
    tau = xp.zeros(6, like=(r_l, f_left, f_right))
    for r, f in ((r_l, xp.asarray(f_left)), (r_r, xp.asarray(f_right))):
        tau[:3] += f
        tau[3:] += xp.dot(skew(r), f)  # r × f (np.cross is ~8× slower on 3-vectors)
    return tau


def fin_pair_forces(
    delta_left: float,
    delta_right: float,
    phase: float,
    params: NRLParameters,
    mode: str = "mean",
    table: FinForceTable | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Force vectors (3,) of the left and right fin in body axes [N] at stroke phase s, each with its own δ.

    Body components: thrust +x, lateral outward (left fin -y, right fin +y), lift up = -z.
    """
    tl, ll, sl = fin_forces(delta_left, phase, params.fins, mode, table)
    tr, lr, sr = fin_forces(delta_right, phase, params.fins, mode, table)
    return xp.array([tl, -sl, -ll]), xp.array([tr, sr, -lr])


def fin_pair_load(
    delta_left: float,
    delta_right: float,
    phase: float,
    params: NRLParameters,
    mode: str = "mean",
    table: FinForceTable | None = None,
) -> np.ndarray:
    """Body load τ_pec (6,) of both fins at stroke phase s, each with its own δ (eq. 4.8)."""
    return fin_body_load(*fin_pair_forces(delta_left, delta_right, phase, params, mode, table), params)


@dataclass(frozen=True)
class FinState:
    """Explicit state of the fin pair: the active (latched) δ per fin, the commanded δ waiting for the
    next stroke, the start time of the current stroke [s], and the previous stroke's δ (what the fin still
    does during the actuation lag at the start of a stroke)."""

    delta_left: float
    delta_right: float
    pending_left: float
    pending_right: float
    stroke_start: float = 0.0
    previous_left: float | None = None
    previous_right: float | None = None

    def latched(self, stroke_start: float, strokes: int = 1) -> FinState:
        """The state after the pending command latched at ``stroke_start``, ``strokes`` boundaries on."""
        prev = xp.choose(
            strokes == 1, lambda: (self.delta_left, self.delta_right), lambda: (self.pending_left, self.pending_right)
        )
        pl, pr = self.pending_left, self.pending_right
        return FinState(pl, pr, pl, pr, stroke_start, *prev)

    def select(self, condition, other: FinState) -> FinState:
        """This state where ``condition`` holds, else ``other`` (a symbolic condition: field by field)."""
        if not xp.is_symbolic(condition):
            return self if condition else other
        pairs = zip(dataclasses.astuple(self), dataclasses.astuple(other), strict=True)
        return FinState(*(xp.choose(condition, lambda a=a: a, lambda b=b: b) for a, b in pairs))


class PectoralFinPair:
    """The two pectoral fins with stroke-boundary latching of the command (copyable explicit state).

    Usage: ``fins.command(δ)`` at any time; ``fins.advance(t)`` moves to time t, latching the pending
    command at each stroke boundary passed; ``fins.load(t)`` gives τ_pec (6,). ``fins.state`` and
    ``PectoralFinPair(..., state=s)`` save and restore.
    """

    def __init__(
        self,
        params: NRLParameters,
        mode: str = "mean",
        delta0: float = 0.0,
        table: FinForceTable | None = None,
        state: FinState | None = None,
    ):
        if isinstance(mode, str) and mode not in FIN_MODES:  # (a traced mode is one of them)
            raise ValueError(f"unknown fin force mode {mode!r}; choose one of {FIN_MODES}")
        self.params = params
        self.mode = mode
        self.table = table if table is not None or mode != "time_history" else FinForceTable()
        d0 = self._clip(delta0)
        self.state = state if state is not None else FinState(d0, d0, d0, d0, 0.0)

    def _clip(self, delta: float) -> float:
        f = self.params.fins
        return xp.clip(delta, f.delta_min, f.delta_max)

    @property
    def period(self) -> float:
        return self.params.fins.period

    def command(self, delta_left: float, delta_right: float | None = None) -> None:
        """Set the δ to use from the next stroke on (limited to [δ_min, δ_max])."""
        dr = delta_left if delta_right is None else delta_right
        self.state = dataclasses.replace(self.state, pending_left=self._clip(delta_left), pending_right=self._clip(dr))

    def latch_now(self) -> None:
        """The pending command takes effect at once: a stroke starting now uses it (an FMU latches the
        command present at the stroke's first communication point, see pectoral_fin_fmu.py)."""
        s = self.state
        prev = (s.previous_left, s.previous_right)
        self.state = dataclasses.replace(
            s, delta_left=s.pending_left, delta_right=s.pending_right, previous_left=prev[0], previous_right=prev[1]
        )

    def advance(self, t: float) -> None:
        """Move to time t [s]: each stroke boundary ≤ t (within 1e-9 s) latches the pending command."""
        s = self.state
        n = xp.floor((t - s.stroke_start) / self.period + 1e-9)
        if xp.is_symbolic(n):
            self.state = s.latched(s.stroke_start + n * self.period, n).select(n >= 1, s)
            return
        n = int(n)
        if n >= 1:
            self.state = s.latched(s.stroke_start + n * self.period, n)

    @property
    def lag(self) -> float:
        """Actuation lag [s] (``FinFits.actuation_lag``): the ribs and the force reach a stroke's new δ this
        long after the stroke starts; before that the fin still does the previous stroke's δ."""
        return self.params.fins.actuation_lag

    def lag_end(self) -> float:
        """The time [s] the current stroke's δ takes over (= the stroke start without a lag)."""
        return self.state.stroke_start + self.lag

    def applied(self, t: float) -> tuple[float, float]:
        """(δ_left, δ_right) the fins do at time t in the current stroke (the previous stroke's during the lag)."""
        s = self.state
        if not self.lag > 0.0 or s.previous_left is None:
            return s.delta_left, s.delta_right
        return xp.choose(
            t < self.lag_end() - 1e-12,
            lambda: (s.previous_left, s.previous_right),
            lambda: (s.delta_left, s.delta_right),
        )

    def phase(self, t: float) -> float:
        """Stroke phase s = (t - t_stroke)·f ∈ [0, 1]."""
        return (t - self.state.stroke_start) / self.period

    def load(self, t: float) -> np.ndarray:
        """τ_pec(t) (6,) with the applied δ; t must lie in the current stroke (call advance first)."""
        dl, dr = self.applied(t)
        return fin_pair_load(dl, dr, self.phase(t), self.params, self.mode, self.table)

    def copy(self) -> PectoralFinPair:
        return PectoralFinPair(self.params, self.mode, table=self.table, state=self.state)
