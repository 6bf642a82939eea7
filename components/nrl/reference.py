"""Monolithic reference simulations of the NRL vehicle (scipy solve_ivp), open and closed loop.

The fins latch δ per stroke (0.5 s), so the run is integrated stroke by stroke; within a stroke the fin
force is a smooth function of time. Plants:
  "dive"    nonlinear dive-plane model (paper eq. 5.1), state [x, z, θ, u, w, q]
  "6dof"    nonlinear 6-DOF model, state [η; ν] (12)
  "linear"  the dive-plane linearisation ẋ = A(x - x0) + B_F (F - F0) + E with the fin pair forces F
The state is augmented with ∫z dt and ∫q dt so the controller gets exact sample averages
(``depth_control.SampleSchedule``; or the values at the sample with ``sampling`` "instant"). The fins' actuation
lag (``FinFits.actuation_lag``) splits each stroke where the applied δ changes.
"""

from __future__ import annotations

import itertools

import numpy as np
from scipy.integrate import solve_ivp

from biouuv.step_response import step_metrics

from .depth_control import DepthController, DepthControllerConfig, SampleSchedule
from .fins import PectoralFinPair, fin_forces
from .parameters import NRLParameters, parameter_set
from .trim import find_trim, linearise_dive_plane
from .vehicle import VehicleModel

PLANTS = ("dive", "6dof", "linear")


class _Plant:
    def __init__(self, kind: str, params: NRLParameters, lin: dict | None = None):
        if kind not in PLANTS:
            raise ValueError(f"unknown plant {kind!r}; choose one of {PLANTS}")
        self.kind = kind
        self.params = params
        self.model = VehicleModel(params)
        self.lin = lin
        if kind == "linear":
            if lin is None:
                self.lin = linearise_dive_plane(params)
            d0 = self.lin["delta0"]
            th, li, _ = fin_forces(d0, 0.0, params.fins, "mean")
            self.F0 = np.array([2 * th, 2 * li])

    def n(self) -> int:
        return 12 if self.kind == "6dof" else 6

    def iz(self) -> tuple[int, int, int]:
        """Indices of depth, pitch angle, pitch rate."""
        return (2, 4, 10) if self.kind == "6dof" else (1, 2, 5)

    def rhs(self, t: float, x: np.ndarray, fins: PectoralFinPair) -> np.ndarray:
        if self.kind == "6dof":
            return self.model.state_derivative(x, fins.load(t))
        if self.kind == "dive":
            return self.model.dive_plane_derivative(x, fins.load(t)[[0, 2, 4]])
        dl, dr = fins.applied(t)
        tl, ll, _ = fin_forces(dl, fins.phase(t), self.params.fins, fins.mode, fins.table)
        tr, lr, _ = fin_forces(dr, fins.phase(t), self.params.fins, fins.mode, fins.table)
        F = np.array([tl + tr, ll + lr])
        L = self.lin
        return L["A"] @ (x - L["x0"]) + L["B_forces"] @ (F - self.F0) + L["E"]


def simulate(
    params: NRLParameters | None = None,
    *,
    plant: str = "dive",
    t_final: float = 60.0,
    x0: np.ndarray | None = None,
    delta: float = 0.5,
    fin_mode: str = "mean",
    controller: DepthController | None = None,
    depth_ref=None,
    lin: dict | None = None,
    rtol: float = 1e-6,
    atol: float = 1e-9,
    samples_per_stroke: int = 10,
) -> dict:
    """Run the vehicle with the fins (open loop at constant ``delta``, or under ``controller``).

    depth_ref: a number or a function of t (only with a controller). Returns a dict with t, x (states
    as rows), delta (latched δ per stroke start), the controller samples and the plant kind.
    """
    params = params or parameter_set()
    pl = _Plant(plant, params, lin)
    n = pl.n()
    x = np.zeros(n) if x0 is None else np.asarray(x0, dtype=float).copy()
    fins = PectoralFinPair(params, fin_mode, delta0=delta if controller is None else controller.state.delta)
    T = fins.period
    ref = depth_ref if callable(depth_ref) else (lambda _t, r=depth_ref: r)
    iz, _, iq = pl.iz()
    schedule = SampleSchedule(controller.config.ts, T) if controller is not None else None
    n_strokes = round(t_final / T)
    ts_out, xs_out = [0.0], [x.copy()]
    deltas, ctrl_t, ctrl_delta = [], [], []
    y = np.concatenate([x, [0.0, 0.0]])  # + ∫z dt, ∫q dt
    window_start = y.copy()

    def rhs(t, yy):
        d = pl.rhs(t, yy[:n], fins)
        return np.concatenate([d, [yy[iz], yy[iq]]])

    max_step = np.inf if fin_mode == "mean" else T / 10
    lag = params.fins.actuation_lag
    for k in range(n_strokes):
        t0 = k * T
        if schedule is not None and schedule.due_at_stroke(k):
            if controller.config.sampling == "mean":
                z_s = (y[n] - window_start[n]) / schedule.ts
                q_s = (y[n + 1] - window_start[n + 1]) / schedule.ts
            else:
                z_s, q_s = y[iz], y[iq]
            d = controller.step(z_s, q_s, float(ref(t0)))
            fins.command(d)
            ctrl_t.append(t0)
            ctrl_delta.append(d)
            window_start = y.copy()
        fins.advance(t0 + 1e-12)
        deltas.append(fins.state.delta_left)
        t_eval = t0 + T * np.arange(1, samples_per_stroke + 1) / samples_per_stroke
        # the fins' force changes where the actuation lag ends: integrate the stroke in pieces
        edges = [t0, t0 + lag, t0 + T] if lag > 0.0 else [t0, t0 + T]
        for a, b in itertools.pairwise(edges):
            wanted = t_eval[(t_eval > a + 1e-12) & (t_eval <= b + 1e-12)]
            points = np.unique(np.append(wanted, b))
            sol = solve_ivp(rhs, (a, b), y, rtol=rtol, atol=atol, t_eval=points, max_step=max_step)
            if not sol.success:
                raise RuntimeError(f"integration failed at t = {a}: {sol.message}")
            y = sol.y[:, -1].copy()
            keep = np.isin(sol.t, wanted)
            ts_out.extend(sol.t[keep])
            xs_out.extend(sol.y[:n, keep].T)
    return {
        "t": np.array(ts_out),
        "x": np.array(xs_out),
        "stroke_delta": np.array(deltas),
        "control_t": np.array(ctrl_t),
        "control_delta": np.array(ctrl_delta),
        "plant": plant,
        "depth_index": iz,
    }


def open_loop_speed(
    params: NRLParameters | None = None,
    delta: float = 0.0,
    plant: str = "dive",
    t_final: float = 60.0,
    fin_mode: str = "mean",
) -> dict:
    """Steady forward speed from rest at a fixed δ: mean u over the last 10 s [m/s], plus the run."""
    params = params or parameter_set()
    run = simulate(params, plant=plant, t_final=t_final, delta=delta, fin_mode=fin_mode)
    iu = 6 if plant == "6dof" else 3
    last = run["t"] >= t_final - 10.0
    return {"u": float(run["x"][last, iu].mean()), "run": run}


def depth_step(
    params: NRLParameters | None = None,
    *,
    step: float = 1.0,
    plant: str = "dive",
    t_final: float = 100.0,
    config: DepthControllerConfig | None = None,
    fin_mode: str = "mean",
    lin: dict | None = None,
    rtol: float = 1e-6,
) -> dict:
    """Closed-loop depth change by ``step`` [m] from level-flight trim (controller started bumpless).

    Returns the run plus overshoot [%] and 5 cm settling time [s] (:func:`biouuv.step_response.step_metrics`:
    the last sample with |z - z_ref| > 5 cm).
    """
    params = params or parameter_set()
    trim = find_trim(params)
    config = config or DepthControllerConfig.for_vehicle(params)
    ctrl = DepthController(config)
    ctrl.initialise(0.0, trim["delta"])
    if plant == "6dof":
        x0 = np.zeros(12)
        x0[4], x0[6], x0[8] = trim["theta"], trim["u"], trim["w"]
    else:
        x0 = np.asarray(trim["x"], float).copy()
    run = simulate(
        params,
        plant=plant,
        t_final=t_final,
        x0=x0,
        controller=ctrl,
        depth_ref=lambda t: step,
        fin_mode=fin_mode,
        lin=lin,
        rtol=rtol,
    )
    z = run["x"][:, run["depth_index"]]
    m = step_metrics(run["t"], z, step, 0.05, initial=0.0)
    run.update({"overshoot_pct": 100.0 * m["overshoot"], "settling_s": m["settling_time"], "trim": trim, "z": z})
    return run
