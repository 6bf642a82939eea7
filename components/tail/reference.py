"""Monolithic reference simulations: the yardstick for every co-simulation of the tail (towing tank) and of the
free-swimming vehicle (:func:`simulate_free_swimming`).

Integrates the combined model (REFERENCE A2/A3)

    (H(q) + Λ) q̈ + c(q, q̇) + Ω q̇ + Θ q = τ + τ_ext

with :func:`scipy.integrate.solve_ivp` at tight tolerance, piecewise between communication points
t_n = n · step. The controller is sampled at t_n with the state at t_n and its torque is **held
constant** over [t_n, t_{n+1}], exactly as a co-simulation master holds a controller FMU's output over
a macro step. The external load is by default sampled and held the same way (a ``TorqueDisturbance``
FMU is stepped at the same points); ``hold_external=False`` evaluates it continuously instead.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import solve_ivp

from .model import TailModel
from .parameters import N_LINKS
from .swimming import FreeSwimmingModel

FloatArray = NDArray[np.float64]
Controller = Callable[[float, FloatArray, FloatArray], ArrayLike]
ExternalLoad = Callable[[float, FloatArray], ArrayLike]


class MonolithicResult(NamedTuple):
    """Histories at the communication points t_n, n = 0..N (arrays (N+1,) and (N+1, 4)).

    ``tau[n]`` is the actuator torque held over [t_n, t_{n+1}] (for n = N: the controller's output at
    t_N); ``qdd[n]`` the acceleration at t_n⁺ under that torque and the external load.
    """

    t: FloatArray
    q: FloatArray
    qd: FloatArray
    qdd: FloatArray
    tau: FloatArray


def communication_times(t_stop: float, step: float) -> FloatArray:
    """t_n = n · step, n = 0..N with N · step = t_stop (t_stop must be a whole number of steps)."""
    if not step > 0.0:
        raise ValueError(f"step must be > 0, got {step}")
    if t_stop < 0.0:
        raise ValueError(f"t_stop must be >= 0, got {t_stop}")
    n = round(t_stop / step)
    if abs(n * step - t_stop) > 1e-9 * max(1.0, t_stop):
        raise ValueError(f"t_stop = {t_stop} s is not a whole number of steps of {step} s")
    return np.arange(n + 1) * step


def simulate_monolithic(
    t_stop: float,
    step: float,
    controller: Controller,
    model: TailModel,
    U: float,
    q0: ArrayLike,
    qd0: ArrayLike,
    external: ExternalLoad | None = None,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    hold_external: bool = True,
    method: str = "DOP853",
    max_angle: float = 10.0,
) -> MonolithicResult:
    """Run the plant ``model`` at speed U [m/s] under ``controller(t, q, qd) -> tau`` (held per step).

    Args:
        t_stop: end time [s], a whole number of ``step``.
        step: communication step [s].
        controller: called once per communication point with the true state (copies); wrap a sensor
            model inside it for measured feedback.
        model: the true plant (:class:`TailModel`).
        U: forward speed [m/s].
        q0, qd0: initial state [rad], [rad/s].
        external: ``external(t, q) -> tau_ext`` [N m] (e.g. :class:`.disturbance.FinDisturbance`).
        rtol, atol: ``solve_ivp`` tolerances.
        hold_external: sample ``external`` at t_n and hold it (co-simulation semantics), or evaluate it
            continuously inside each step.
        method: ``solve_ivp`` method.
        max_angle: a joint angle beyond this [rad] stops the run with ``RuntimeError`` (the closed loop
            diverged, e.g. K_D · step too large for a sampled controller).
    """
    times = communication_times(t_stop, step)
    n = N_LINKS
    x = np.concatenate((np.asarray(q0, dtype=float), np.asarray(qd0, dtype=float)))
    if x.shape != (2 * n,):
        raise ValueError(f"q0 and qd0 must each have {n} entries")
    out_q = np.empty((len(times), n))
    out_qd = np.empty((len(times), n))
    out_qdd = np.empty((len(times), n))
    out_tau = np.empty((len(times), n))
    zero = np.zeros(n)

    for i, t in enumerate(times):
        q, qd = x[:n].copy(), x[n:].copy()
        tau = np.asarray(controller(float(t), q.copy(), qd.copy()), dtype=float).reshape(n)
        ext = np.asarray(external(float(t), q.copy()), dtype=float) if external is not None else zero
        out_q[i], out_qd[i], out_tau[i] = q, qd, tau
        out_qdd[i] = model.acceleration(q, qd, tau + ext, U)
        if i == len(times) - 1:
            break

        if external is None or hold_external:
            held = tau + ext

            def rhs(_s: float, y: FloatArray, held: FloatArray = held) -> FloatArray:
                return np.concatenate((y[n:], model.acceleration(y[:n], y[n:], held, U)))
        else:

            def rhs(s: float, y: FloatArray, tau: FloatArray = tau) -> FloatArray:
                load = tau + np.asarray(external(s, y[:n]), dtype=float)
                return np.concatenate((y[n:], model.acceleration(y[:n], y[n:], load, U)))

        span = (float(t), float(times[i + 1]))
        sol = solve_ivp(rhs, span, x, method=method, rtol=rtol, atol=atol, first_step=span[1] - span[0])
        if not sol.success:
            raise RuntimeError(f"simulate_monolithic: integration failed in [{t}, {times[i + 1]}] s: {sol.message}")
        x = sol.y[:, -1]
        if not (np.all(np.isfinite(x)) and np.max(np.abs(x[:n])) <= max_angle):
            raise RuntimeError(
                f"simulate_monolithic: the run diverged at t = {times[i + 1]} s (|q| > {max_angle} rad); "
                "check the gains against the step (a sampled PD needs roughly K_D * step < 2)"
            )

    return MonolithicResult(times, out_q, out_qd, out_qdd, out_tau)


# ---- the free-swimming vehicle (README "VCUUV free swimming") -----------------------------------------------
SwimmingController = Callable[[float, FloatArray, FloatArray, FloatArray], ArrayLike]


class FreeSwimmingResult(NamedTuple):
    """Histories at the communication points: t (n,), pose (n, 3) = (x, y, ψ), nu (n, 3) = (u, v, r),
    q and qd (n, 4), tau (n, 4) (held over the following step)."""

    t: FloatArray
    pose: FloatArray
    nu: FloatArray
    q: FloatArray
    qd: FloatArray
    tau: FloatArray


def simulate_free_swimming(
    t_stop: float,
    step: float,
    controller: SwimmingController,
    model: FreeSwimmingModel | None = None,
    pose0: ArrayLike = (0.0, 0.0, 0.0),
    nu0: ArrayLike = (0.0, 0.0, 0.0),
    q0: ArrayLike = (0.0,) * N_LINKS,
    qd0: ArrayLike = (0.0,) * N_LINKS,
    rtol: float = 1e-9,
    atol: float = 1e-11,
) -> FreeSwimmingResult:
    """Integrate :class:`.swimming.FreeSwimmingModel` (DOP853) under ``controller(t, q, qd, nu) -> tau``, sampled at
    t_n = n·step with the state at t_n and held over [t_n, t_{n+1}] (co-simulation semantics)."""
    model = FreeSwimmingModel() if model is None else model
    times = communication_times(t_stop, step)
    state = np.concatenate((pose0, q0, nu0, qd0)).astype(float)
    out = {k: np.empty((len(times), n)) for k, n in (("pose", 3), ("nu", 3), ("q", 4), ("qd", 4), ("tau", 4))}
    for i, t in enumerate(times):
        q, z = state[3:7], state[7:]
        tau = np.asarray(controller(float(t), q.copy(), z[3:].copy(), z[:3].copy()), dtype=float)
        out["pose"][i], out["nu"][i], out["q"][i], out["qd"][i], out["tau"][i] = state[:3], z[:3], q, z[3:], tau
        if i == len(times) - 1:
            break
        span = (float(t), float(times[i + 1]))
        sol = solve_ivp(
            lambda _s, y, tau=tau: model.rhs(y, tau),
            span,
            state,
            method="DOP853",
            rtol=rtol,
            atol=atol,
            first_step=span[1] - span[0],
        )
        if not sol.success:
            raise RuntimeError(f"simulate_free_swimming: integration failed at t = {t} s: {sol.message}")
        state = sol.y[:, -1]
    return FreeSwimmingResult(times, out["pose"], out["nu"], out["q"], out["qd"], out["tau"])
