"""FMU wrapper: ``PectoralFin`` — the NRL vehicle's pectoral fin pair (``fins.PectoralFinPair``).

Per fin, at stroke phase s = (t - t_stroke)·f (paper section 6.3; REFERENCE B2/B5; pair fits halved):

- ``mean``:          F = F̄(δ)                  F̄_T = 0.06 + 0.06 δ + 0.12 δ², F̄_L = 0.1914 + 0.2742 δ  [N]
- ``mean_sinusoid``: F = F̄(δ) + ½ p2p(δ) sin(2π s + φ)
- ``time_history``:  F = table(δ, s), the bundled CSV ``data/fin_force_history.csv`` (synthetic — mean +
  first and second harmonics with the fits' means and amplitudes; no CFD is available)

``parameter_set`` gives the fits (the identified set's thrust scale k_T) and the actuation lag τ: for the first
τ of a stroke the fins still do the previous stroke's δ (identified set: τ = 0.166 s from the paper's margins;
estimated: 0). Body load of both fins at the hull's centre O (paper eq. 4.8): τ = Σ_fins [f; r × f], r the
fin roots (``fin_x``, ±``fin_y``, ``fin_z``).

**Latching** (paper section 6.4: one kinematics set per stroke): the stroke that starts at t_b uses the
commands ``delta_left``/``delta_right`` present at t_b (limited to [0, 1]), and holds them for the whole
stroke (1/f = 0.5 s); changes in between wait for the next stroke. At a stroke start the outputs
therefore depend on the inputs at the same instant (declared as feedthrough); a stroke boundary that
falls strictly inside a communication step latches the input held over that step.

State: the fin pair's (``fins.FinState``) as a tuple (the first stroke has no previous δ: a flag), and whether
a stroke starts now. Native twin: ``parameter_set`` and ``frequency`` are structural (the fits and the stroke
period are taken at build time; the native FMU refuses other values); the fin roots, the mode and the inputs
are free. The time-history table (the bundled CSV) is compiled in.
"""

from __future__ import annotations

import dataclasses

from biouuv.components import backend as xp
from biouuv.components.nrl.fins import (
    FIN_MODES,
    FinForceTable,
    FinState,
    PectoralFinPair,
    fin_body_load,
    fin_pair_forces,
)
from biouuv.components.nrl.fins import mean_lift as fit_mean_lift
from biouuv.components.nrl.fins import mean_thrust as fit_mean_thrust
from biouuv.components.nrl.fmu_variables import DEFAULTS, PARAMETER_SET, parameters_of, tau_variables
from biouuv.components.nrl.trim import hover_bias
from biouuv.slave import BiouuvSlave, ComponentError, Var

HISTORY_CSV = "data/fin_force_history.csv"
_HOVER = hover_bias(DEFAULTS)
_INPUTS = ("delta_left", "delta_right")


class PectoralFin(BiouuvSlave):
    """NRL pectoral fin pair: body load τ (eq. 4.8) from the rib deflections δ, latched per stroke."""

    VARIABLES = (
        PARAMETER_SET,
        Var(
            "mode",
            "parameter",
            "mean_sinusoid",
            description="time_history (bundled CSV) | mean_sinusoid | mean (paper Fig. 8)",
            choices=FIN_MODES,
        ),
        Var("frequency", "parameter", DEFAULTS.fins.frequency, "Hz", "flapping frequency (paper: 2 Hz)", min=0.01),
        Var(
            "fin_x",
            "parameter",
            DEFAULTS.fin_x,
            "m",
            "fin roots, x (ahead of the hull's centre; estimate, REFERENCE B5)",
            min=-0.2,
            max=0.2,
        ),
        Var("fin_y", "parameter", DEFAULTS.fin_y, "m", "fin roots, ±y (left at -y; estimate)", min=0.0, max=0.3),
        Var("fin_z", "parameter", DEFAULTS.fin_z, "m", "fin roots, z (estimate)", min=-0.05, max=0.05),
        Var("delta_left", "input", _HOVER, "1", "rib-deflection multiple command, left fin", min=0.0, max=1.0),
        Var("delta_right", "input", _HOVER, "1", "rib-deflection multiple command, right fin", min=0.0, max=1.0),
        *tau_variables("output", " from both fins (eq. 4.8)", depends=_INPUTS),
        Var("delta_left_latched", "output", 0.0, "1", "δ of the current stroke, left", depends=_INPUTS),
        Var("delta_right_latched", "output", 0.0, "1", "δ of the current stroke, right", depends=_INPUTS),
        Var("delta_left_applied", "output", 0.0, "1", "δ the left fin does now (lagged)", depends=_INPUTS),
        Var("delta_right_applied", "output", 0.0, "1", "δ the right fin does now (lagged)", depends=_INPUTS),
        Var("thrust", "output", 0.0, "N", "thrust of the pair now (+x)", depends=_INPUTS),
        Var("lift", "output", 0.0, "N", "lift of the pair now (up = -z)", depends=_INPUTS),
        Var("thrust_mean", "output", 0.0, "N", "mean thrust of the pair at the applied δ, F̄_T(δ)", depends=_INPUTS),
        Var("lift_mean", "output", 0.0, "N", "mean lift of the pair at the applied δ, F̄_L(δ)", depends=_INPUTS),
        Var("phase", "output", 0.0, "1", "stroke phase s in [0, 1)"),
    )
    RESOURCES = (HISTORY_CSV,)
    DEFAULT_EXPERIMENT = (0.0, 10.0, 0.01)
    STATIC_ATTRIBUTES = ("params", "mode", "table")
    #: the fits (parameter set) and the stroke period are taken at build time by the native twin
    NATIVE_STRUCTURAL = ("parameter_set", "frequency")

    def setup(self) -> None:
        g = self.get
        base = parameters_of(self)
        try:
            fits = dataclasses.replace(base.fins, frequency=float(g("frequency")))
        except ValueError as exc:  # the actuation lag must be shorter than a stroke
            raise ComponentError(str(exc)) from None
        self.params = dataclasses.replace(base, fin_x=g("fin_x"), fin_y=g("fin_y"), fin_z=g("fin_z"), fins=fits)
        self.mode = g("mode")
        # bundled beside the wrapper in this instance's own resources folder (RESOURCES)
        traced = not isinstance(self.mode, str)  # the native generator's symbolic choice: every mode is traced
        bundled = traced or self.mode == "time_history"
        self.table = FinForceTable(self.resource_path(HISTORY_CSV)) if bundled else None
        pair = self._pair()
        pair.state = dataclasses.replace(pair.state, stroke_start=self.time)
        self.fin_state = _pack(pair.state, 0.0)
        self.at_stroke_start = True  # the first stroke starts now: it takes the inputs of this instant

    def _pair(self, state: FinState | None = None) -> PectoralFinPair:
        return PectoralFinPair(self.params, self.mode, table=self.table, state=state)

    def _latched(self) -> PectoralFinPair:
        """The pair as the outputs see it: at a stroke start, with the current inputs latched."""
        pair = self._pair(_unpack(self.fin_state))
        latched = pair.copy()
        latched.command(self.get("delta_left"), self.get("delta_right"))
        latched.latch_now()
        pair.state = latched.state.select(self.at_stroke_start, pair.state)
        return pair

    def step(self, t: float, h: float) -> None:
        pair = self._latched()
        pair.command(self.get("delta_left"), self.get("delta_right"))
        start = pair.state.stroke_start
        pair.advance(t + h)  # latches the held command at each stroke boundary in (t, t + h]
        # a previous stroke's δ exists once a stroke boundary has passed
        has_previous = xp.choose(pair.state.stroke_start > start, lambda: 1.0, lambda: self.fin_state[-1])
        self.fin_state = _pack(pair.state, has_previous)
        self.at_stroke_start = abs(t + h - pair.state.stroke_start) <= 1e-9 * pair.period

    def compute_outputs(self, t: float) -> None:
        pair = self._latched()
        s = pair.state
        dl, dr = xp.choose(self.fin_state[-1], lambda: pair.applied(t), lambda: (s.delta_left, s.delta_right))
        f_left, f_right = fin_pair_forces(dl, dr, pair.phase(t), self.params, self.mode, self.table)
        self.set("tau", fin_body_load(f_left, f_right, self.params))
        self.set("delta_left_latched", s.delta_left)
        self.set("delta_right_latched", s.delta_right)
        self.set("delta_left_applied", dl)
        self.set("delta_right_applied", dr)
        self.set("thrust", xp.scalar(f_left[0] + f_right[0]))
        self.set("lift", xp.scalar(-(f_left[2] + f_right[2])))
        fits = self.params.fins
        self.set("thrust_mean", 0.5 * xp.scalar(fit_mean_thrust(dl, fits) + fit_mean_thrust(dr, fits)))
        self.set("lift_mean", 0.5 * xp.scalar(fit_mean_lift(dl, fits) + fit_mean_lift(dr, fits)))
        phase = pair.phase(t)
        self.set("phase", xp.scalar(phase - xp.floor(phase)))  # s mod 1 (exact: the same bits as np.mod)


def _pack(state: FinState, has_previous) -> tuple:
    """The fin state as numbers: its fields (no previous δ: 0.0) and a flag, 1.0 once a previous stroke exists."""
    prev = (0.0, 0.0) if state.previous_left is None else (state.previous_left, state.previous_right)
    fields = (state.delta_left, state.delta_right, state.pending_left, state.pending_right, state.stroke_start)
    return (*fields, *prev, has_previous)


def _unpack(packed: tuple) -> FinState:
    """:func:`_pack`'s inverse (a traced flag keeps the previous δ, which the outputs then select by the flag)."""
    *fields, prev_left, prev_right, has_previous = packed
    if not xp.is_symbolic(has_previous) and not has_previous:
        return FinState(*fields)
    return FinState(*fields, prev_left, prev_right)
