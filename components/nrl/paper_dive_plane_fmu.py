"""FMU wrapper: ``PaperDivePlane`` — the paper's own discrete plant, eq. 6.3 (``paper_plant.PaperPlant``), so
the paper's loop can be run as a scenario beside our vehicle.

    Y(z)/U(z) = 0.0595 (z + 1.153)(z − 0.761)(z − 0.536)(z + 0.0119)
                / ((z − 1)(z − 0.768)(z − 0.761)(z − 0.368)(z − 0.121))

Ts = 1 s (eq. 6.3 holds for that sample time only), the pitch-rate loop K_q = 0.2 is inside, so its input is the
command δ (e.g. a ``DepthController`` with ``kq = 0``) and its output the depth. u_k = δ0 − (mean of the applied
δ over the sample), the applied δ being the input delayed by the ``parameter_set``'s actuation lag τ (the fins
the plant stands for; identified: 0.166 s, estimated: 0), δ0 the parameter set's hover bias. The depth output
is y_k from each sample instant k·Ts to the next (``depth0`` deeper). Not a mode of ``LinearDivePlane``: that
one takes the fins' body load τ, this one the command δ.

Communication steps must divide Ts (a step that would cross a sample instant is refused).

State: eq. 6.3's and its input's delay line (``paper_plant.PlantState``, a fixed number of records). Native twin:
``parameter_set`` is structural (the hover bias and the lag at build time); a refused step (one crossing a sample
instant, a delay line overflowing) is a non-finite state there, reported as a discarded step.
"""

from __future__ import annotations

import dataclasses

from biouuv.components import backend as xp
from biouuv.components.nrl.fmu_variables import PARAMETER_SET, parameters_of
from biouuv.components.nrl.paper_plant import PaperPlant, PlantState
from biouuv.components.nrl.trim import hover_bias
from biouuv.slave import BiouuvSlave, ComponentError, Var

_FIELDS = tuple(f.name for f in dataclasses.fields(PlantState))


class PaperDivePlane(BiouuvSlave):
    """The paper's eq. 6.3 (Ts = 1 s, K_q loop inside) driven by the rib-deflection command δ."""

    VARIABLES = (
        PARAMETER_SET,
        Var("depth0", "parameter", 0.0, "m", "initial depth"),
        Var("delta", "input", 0.5, "1", "rib-deflection command δ (the K_q loop is inside eq. 6.3)"),
        Var("depth", "output", 0.0, "m", "depth y_k, held from each sample instant to the next"),
        Var("u", "output", 0.0, "1", "u_k = δ0 - mean applied δ over the last sample (eq. 6.3's input)"),
    )
    DEFAULT_EXPERIMENT = (0.0, 60.0, 0.01)
    STATIC_ATTRIBUTES = ("plant",)
    #: the native twin takes the parameter set's hover bias and actuation lag at build time
    NATIVE_STRUCTURAL = ("parameter_set",)

    def setup(self) -> None:
        params = parameters_of(self)
        self.plant = PaperPlant(delta0=hover_bias(params), lag=params.fins.actuation_lag, start=self.time)
        self._store(self.plant.initial())

    def _state(self) -> PlantState:
        return PlantState(*(getattr(self, f"plant_{name}") for name in _FIELDS))

    def _store(self, state: PlantState) -> None:
        for name in _FIELDS:
            setattr(self, f"plant_{name}", getattr(state, name))

    def step(self, t: float, h: float) -> None:
        try:
            self._store(self.plant.advance(self._state(), t, h, xp.scalar(self.get("delta"))))
        except ValueError as exc:
            raise ComponentError(f"{exc}: eq. 6.3 holds at its 1 s samples, use steps that divide them") from None

    def compute_outputs(self, t: float) -> None:
        state = self._state()
        self.set("depth", self.get("depth0") + self.plant.depth(state))
        self.set("u", state.last_u)
