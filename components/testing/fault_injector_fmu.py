"""FMU wrapper: ``FaultInjector`` — a pass-through that fails on purpose, to test how a master copes.

y = gain·u (direct feedthrough) and a step counter. From ``fail_time`` on, the chosen ``fault`` happens:
``none``; ``raise`` (a Python exception inside do_step — the base class turns it into fmi2Discard with
the traceback logged); ``nan`` (y becomes NaN); ``inf``; ``hang`` (do_step sleeps ``hang_seconds``,
default practically forever); ``discard_once`` (the first step that reaches fail_time is discarded,
later ones succeed, so a master that retries with a smaller step recovers). The one-off discard is a
transient failure, not model state: its flag is kept out of the FMU state, so a master that restores the
state saved before the step and retries does not see the discard again.
"""

from __future__ import annotations

import time

from biouuv.slave import BiouuvSlave, Var

FAULTS = ("none", "raise", "nan", "inf", "hang", "discard_once")


class FaultInjector(BiouuvSlave):
    """Pass-through y = gain·u that fails on purpose at fail_time (raise, nan, inf, hang, discard_once)."""

    VARIABLES = (
        Var(
            "fault",
            "parameter",
            "none",
            description="none | raise | nan | inf | hang | discard_once",
            choices=FAULTS,
        ),
        Var("fail_time", "parameter", 1.0, "s", "time from which the fault happens"),
        Var("hang_seconds", "parameter", 1e9, "s", "how long 'hang' sleeps", min=0.0),
        Var("gain", "parameter", 1.0, "1", "y = gain·u", variability="tunable"),
        Var("u", "input", 0.0, "1", "input"),
        Var("y", "output", 0.0, "1", "gain·u (NaN/Inf after a nan/inf fault)", depends=("u",)),
        Var("steps", "output", 0, description="number of completed steps"),
    )

    STATIC_ATTRIBUTES = ("discarded",)  # the one-off discard survives a state restore (see the docstring)

    def setup(self) -> None:
        self.faulty = False
        self.completed = 0
        self.discarded = False

    def step(self, t: float, h: float) -> None:
        fault = self.get("fault")
        if t + h >= self.get("fail_time") - 1e-12 and fault != "none":
            if fault == "raise":
                raise RuntimeError(f"injected fault at t={t + h:g}")
            if fault == "hang":
                time.sleep(self.get("hang_seconds"))
            if fault == "discard_once" and not self.discarded and h > 1e-12:
                self.discarded = True
                raise RuntimeError(f"injected one-off discard of the step to t={t + h:g}")
            self.faulty = fault in ("nan", "inf")
        self.completed += 1

    def compute_outputs(self, t: float) -> None:
        if self.faulty:
            self.set("y", float("nan") if self.get("fault") == "nan" else float("inf"))
        else:
            self.set("y", self.get("gain") * self.get("u"))
        self.set("steps", self.completed)
