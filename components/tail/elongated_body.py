"""Lighthill's elongated-body closed form for the tail's period means, from the joint trajectory alone
(REFERENCE A2 "Mean thrust (Lighthill, at the TE)"; Lighthill 1960/1971; slide "Hydrodynamics").

The independent reference the scenarios' thrust, power and efficiency checks compare with. It needs only the
kinematics at the trailing edge (TE, x = L) and the added mass per unit length there, m(L) = ¼ ρ π s(L)²
[kg/m] (s(L) the caudal span, :func:`~.lighthill.added_mass_per_length`):

    h(L, t)   = Σ_k (L − X_k) q_k(t)        lateral TE displacement (small angles) [m]
    h_x(L, t) = Σ_k q_k(t)                  TE slope, the caudal link's angle to the hull [rad]
    w = h_t + U h_x                         lateral velocity of the water at the TE [m/s]

    T̄ = ½ m(L) [⟨h_t²⟩ − U² ⟨h_x²⟩] = A − B U²       A = ½ m(L) ⟨h_t²⟩ [N],  B = ½ m(L) ⟨h_x²⟩ [kg/m]
    P̄ = U m(L) ⟨w h_t⟩ = U m(L) [⟨h_t²⟩ + U ⟨h_t h_x⟩]                                        [W]
    η = T̄ U / P̄;   P̄ − T̄ U = ½ U m(L) ⟨w²⟩ ≥ 0 (the kinetic energy shed into the wake)

⟨·⟩ is the mean over one period, taken here by quadrature over the steady part of the trajectory (uniform
samples, end point excluded: exact for the trigonometric polynomials of degree < n that these are). For fixed
kinematics T̄ is a quadratic in U with no linear term, falling from A at U = 0 and vanishing at U = √(A/B).

What this does **not** share with the co-simulated tail (``TailPlant`` + ``TailHydrodynamics``): no strip
integrals, no Λ/Ω/Θ, no joint loads; it evaluates the prescribed reference q_ref(t), not the plant's
response. The hydrodynamics FMU computes the thrust pointwise from the same TE formula (so on the reference
kinematics the two agree to round-off) but its power from the joint loads q̇ᵀ(Ω q̇ + Θ q), a body integral
whose period mean equals the TE form only with the concentrated corner forces −U² m_a(X_k) q_k at the joints
(README "VCUUV tail"). What separates a scenario's means from these
numbers is physical: the tracking error q − q_ref (disturbances, noise, model error), and a speed change
inside the averaging window.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from .lighthill import added_mass_per_length
from .parameters import DEFAULT_SPEED, DEFAULT_TAIL, TailParameters
from .trajectory import DEFAULT_TRAJECTORY, ReferenceTrajectory


class ClosedFormMeans(NamedTuple):
    """Period means of Lighthill's elongated-body theory at one forward speed."""

    U: float  # forward speed [m/s]
    thrust: float  # T̄ = A − B U² [N]
    power: float  # P̄ = U m(L) ⟨w h_t⟩ [W]
    efficiency: float  # η = T̄ U / P̄ [-] (nan when P̄ = 0)
    static_thrust: float  # A = ½ m(L) ⟨h_t²⟩ [N], the thrust at U = 0
    slope_coefficient: float  # B = ½ m(L) ⟨h_x²⟩ [kg/m]: T̄ = A − B U²


def trailing_edge_history(
    params: TailParameters = DEFAULT_TAIL, trajectory: ReferenceTrajectory = DEFAULT_TRAJECTORY, samples: int = 720
) -> tuple[np.ndarray, np.ndarray]:
    """(h_t(L, t) [m/s], h_x(L, t) [rad]) at ``samples`` uniform times over one steady period of ``trajectory``."""
    if samples < 2:
        raise ValueError(f"samples must be >= 2, got {samples}")
    _t, q, qd, _qdd = trajectory.steady_period(samples)
    arm = params.length - np.asarray(params.joint_positions)  # L − X_k [m]
    return qd @ arm, q.sum(axis=1)


def closed_form_means(
    U: float = DEFAULT_SPEED,
    params: TailParameters = DEFAULT_TAIL,
    trajectory: ReferenceTrajectory = DEFAULT_TRAJECTORY,
    samples: int = 720,
) -> ClosedFormMeans:
    """:class:`ClosedFormMeans` of ``trajectory`` at speed ``U`` [m/s] (module docstring for the formulas)."""
    U = float(U)
    ht, hx = trailing_edge_history(params, trajectory, samples)
    m_te = float(added_mass_per_length(params.length, params))
    a = 0.5 * m_te * float(np.mean(ht * ht))
    b = 0.5 * m_te * float(np.mean(hx * hx))
    thrust = a - b * U * U
    power = U * m_te * float(np.mean((ht + U * hx) * ht))
    eta = thrust * U / power if power != 0.0 else math.nan
    return ClosedFormMeans(U, thrust, power, eta, a, b)


def band(value: float, rel_tol: float, digits: int = 5) -> tuple[float, float]:
    """[value (1 − rel_tol), value (1 + rel_tol)] rounded to ``digits`` decimals: a scenario check's limits."""
    if not 0.0 < rel_tol < 1.0:
        raise ValueError(f"rel_tol must lie in (0, 1), got {rel_tol}")
    half = abs(value) * rel_tol
    return round(value - half, digits), round(value + half, digits)


def main(argv: Sequence[str] | None = None) -> int:
    """Command line (``tools/tail_closed_form.py``): the closed-form means at each speed, and the check bands."""
    parser = argparse.ArgumentParser(description="Lighthill closed-form mean thrust, power, efficiency")
    parser.add_argument("--speeds", type=float, nargs="+", default=[DEFAULT_SPEED], help="forward speeds U [m/s]")
    parser.add_argument("--rel-tol", type=float, default=None, help="also print thrust bands ±this (relative)")
    parser.add_argument("--efficiency-rel-tol", type=float, default=None, help="also print efficiency bands")
    parser.add_argument("--samples", type=int, default=720, help="quadrature samples per period")
    args = parser.parse_args(argv)
    print("  U [m/s]   thrust [N]     power [W]   efficiency   (A = ½ m(L)<h_t²>, B = ½ m(L)<h_x²>: T = A − B U²)")
    for speed in args.speeds:
        m = closed_form_means(speed, samples=args.samples)
        line = f"  {m.U:7.4f}  {m.thrust:11.5f}  {m.power:12.5f}  {m.efficiency:11.7f}"
        if args.rel_tol is not None:
            line += f"   thrust {list(band(m.thrust, args.rel_tol))}"
        if args.efficiency_rel_tol is not None:
            line += f"   efficiency {list(band(m.efficiency, args.efficiency_rel_tol, 8))}"
        print(line)
    m = closed_form_means(samples=args.samples)
    print(
        f"  A = {m.static_thrust:.5f} N, B = {m.slope_coefficient:.5f} kg/m, zero thrust at U = "
        f"{math.sqrt(m.static_thrust / m.slope_coefficient):.4f} m/s"
    )
    return 0
