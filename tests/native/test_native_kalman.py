"""Native JointKalmanFilter (issue 18): the extended Kalman filter compiled from its Python.

Independent references: scipy's ``expm`` for the bounded Taylor series of the transition matrices (the one
data-dependent loop of the filter, now a fixed bound with ``backend.choose``); the linearity of the inverse
dynamics in the masses, inertias and ρ (what lets the native twin take the unmodelled-load basis from the
build and still accept any ``model_error``); and the pythonfmu FMU (the numpy code the C was traced from, run
by CPython) in the same scenarios and the same master, where every recorded signal must agree to the issue's
criterion — measured: to the bit over the four kalman scenarios' whole 5 s (README "Native FMUs").

CI runs the scenarios to 0.4 s (both flavours: ~40 s for the four on the loaded 2-core machine, -n 2,
nearly all of it the pythonfmu flavour).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from support import SCENARIOS, columns_differing, native_disagreements
from test_native_fmus import Slave, run_both_flavours

from biouuv.components.tail.kalman import (
    TRANSITION_TERMS,
    TailKalmanFilter,
    load_basis,
    load_from_basis,
    transition_matrices,
    unmodelled_load,
)
from biouuv.components.tail.model import TailModel
from biouuv.components.tail.parameters import DEFAULT_TAIL
from biouuv.components.tail.trajectory import DEFAULT_TRAJECTORY

U = 8.0 * 0.3048  # the scenarios' 8 ft/s [m/s]
STOP = 0.4
KALMAN_SCENARIOS = [
    "vcuuv_kalman_noise",
    "vcuuv_kalman_noise_disturbance",
    "vcuuv_kalman_model_minus25",  # model_error 0.75: the filter's model scaled inside the generated init
    "vcuuv_kalman_model_plus25",
]


def _jacobians() -> list[np.ndarray]:
    """A = ∂f/∂x of the filter's model (±25 % and nominal) at states along the reference trajectory."""
    _, q, qd, _ = DEFAULT_TRAJECTORY.steady_period(6)
    out = []
    for factor in (0.75, 1.0, 1.25):
        kf = TailKalmanFilter(TailModel(DEFAULT_TAIL.scaled(factor)), 1e-6, 1e-4, np.ones(4))
        for k in range(len(q)):
            x = np.concatenate((q[k], qd[k], [5.0, -3.0, 2.0, 1.0]))
            out.append(kf.derivative_and_jacobian(x, np.array([10.0, -5.0, 3.0, 1.0]), U)[1])
    return out


@pytest.mark.parametrize("h", [1e-3, 5e-3, 1e-2])
def test_bounded_series_equals_expm(h: float) -> None:
    """Φ = e^{Ah} and Γ = ∫₀ʰ e^{As} ds from the bounded series (TRANSITION_TERMS) against scipy's expm (Γ as the
    top-right block of exp([[A, I], [0, 0]] h), Van Loan's construction): 1.5e-15 in the Frobenius norm
    (measured 2.6e-16 at 1 ms, 4.7e-16 at 10 ms), for steps up to 10 ms."""
    for a in _jacobians():
        phi, gamma = transition_matrices(a, h)
        block = np.zeros((24, 24))
        block[:12, :12] = a * h
        block[:12, 12:] = np.eye(12) * h
        gamma_ref = scipy.linalg.expm(block)[:12, 12:]
        phi_ref = scipy.linalg.expm(a * h)
        assert np.linalg.norm(gamma - gamma_ref) <= 1.5e-15 * np.linalg.norm(gamma_ref)
        assert np.linalg.norm(phi - phi_ref) <= 1.5e-15 * np.linalg.norm(phi_ref)


def test_bounded_series_refuses_a_step_beyond_its_bound() -> None:
    """h = 20 ms needs 17 terms, more than the bound: an error naming the step, where 60 terms converge."""
    a = _jacobians()[0]
    with pytest.raises(ValueError, match=f"did not converge in {TRANSITION_TERMS} terms"):
        transition_matrices(a, 0.02)
    transition_matrices(a, 0.02, max_terms=60)


def test_traced_series_takes_the_numbers_operations() -> None:
    """transition_matrices on CasADi symbols (A and h), evaluated at the numbers, gives the numeric path's bits
    (both add the same terms: the symbols keep the sum once converged); beyond the bound Γ's diagonal is NaN."""
    import casadi as ca

    import biouuv.native.trace  # noqa: F401  (registers the symbols with the backend)

    a_sym, h_sym = ca.SX.sym("a", 12, 12), ca.SX.sym("h")
    entries = np.array([[a_sym[i, j] for j in range(12)] for i in range(12)], dtype=object)
    phi, gamma = transition_matrices(entries, h_sym)
    flat = ca.vertcat(*[ca.SX(e) for e in np.concatenate((phi.ravel(), gamma.ravel()))])
    f = ca.Function("transition", [a_sym, h_sym], [flat])
    a = _jacobians()[3]
    for h in (1e-3, 4e-3):
        phi_n, gamma_n = transition_matrices(a, h)
        traced = np.array(f(a, h)).ravel()
        assert np.array_equal(traced, np.concatenate((phi_n.ravel(), gamma_n.ravel())))
    beyond = np.array(f(a, 0.02)).ravel()
    gamma_beyond = beyond[144:].reshape(12, 12)
    assert np.isnan(np.diag(gamma_beyond)).all()  # so every x + Γ f is NaN: the native step is discarded
    assert np.isnan(gamma_beyond @ np.linspace(-1.0, 1.0, 12)).all()


def test_unmodelled_load_scales_with_the_model_error() -> None:
    """The inverse dynamics is linear in every mass, inertia and ρ (H, c, Λ, Ω₁, Θ₂ scale with them), so the
    loads of the model scaled by f are f × the nominal model's: the native twin's init takes the nominal basis
    from the build and multiplies. Checked against the scaled model's own loads (1e-13 relative)."""
    nominal = load_from_basis(load_basis(TailModel()), U, 0.25)
    for factor in (0.75, 1.25):
        own = unmodelled_load(TailModel(DEFAULT_TAIL.scaled(factor)), U, 0.25)
        scaled = load_from_basis(load_basis(TailModel()), U, 0.25, factor)
        assert scaled.amplitude == pytest.approx(own.amplitude, rel=1e-13)
        assert scaled.rate == pytest.approx(own.rate, rel=1e-13)
        assert scaled.rate == pytest.approx(factor * nominal.rate, rel=1e-15)


def test_speed_parts_sum_to_the_inverse_dynamics() -> None:
    """τ₀ + U τ₁ + U² τ₂ (the basis's parts) equals the model's inverse dynamics at every U (1e-13 of |τ|)."""
    model = TailModel()
    _, q, qd, qdd = DEFAULT_TRAJECTORY.steady_period(5)
    for speed in (0.0, 1.1, U):
        for k in range(len(q)):
            parts = model.inverse_dynamics_by_speed(q[k], qd[k], qdd[k])
            tau = model.inverse_dynamics(q[k], qd[k], qdd[k], speed)
            total = parts[0] + speed * parts[1] + speed * speed * parts[2]
            assert np.abs(total - tau).max() <= 1e-13 * np.abs(tau).max()


@pytest.mark.parametrize("name", KALMAN_SCENARIOS)
def test_kalman_scenario_native_equals_pythonfmu(
    name: str, fmu_dir: Path, native_fmus: dict[str, Path], tmp_path: Path
) -> None:
    """The kalman scenario in both flavours to 0.4 s: every recorded signal agrees to the criterion and to the bit."""
    header, py, c = run_both_flavours(SCENARIOS / f"{name}.yaml", STOP, fmu_dir, tmp_path)
    assert py.shape[0] == round(STOP / 1e-3) + 1
    assert not native_disagreements(header, py, c)
    assert not columns_differing(header, py, c), "native and pythonfmu differ in the last bits"
    moving = [h for h, column in zip(header, py.T, strict=True) if h.startswith("kf.") and np.ptp(column) > 0.0]
    assert len(moving) >= 20, "the filter's outputs did not move: the comparison would say nothing"


def _drive_filter(path: Path, tmp: Path, start: dict[str, float], steps: int) -> np.ndarray:
    """JointKalmanFilter alone: measurements and torques a fixed function of time, read twice per step (after
    the step, and after the new measurement is set: the posterior the next step predicts from)."""
    kf = Slave(path, tmp, start)
    rows, t, h = [], 0.0, 1e-3
    for k in range(steps):
        for i in range(4):
            kf.set(f"q_meas[{i + 1}]", 0.2 * math.sin(6.0 * t + i) + 1e-3 * math.cos(97.0 * k + i))
            kf.set(f"qd_meas[{i + 1}]", 1.2 * math.cos(6.0 * t + i) + 1e-2 * math.sin(89.0 * k + i))
            kf.set(f"tau[{i + 1}]", 20.0 * math.sin(6.0 * t - i))
        rows.append(kf.read())
        kf.fmu.doStep(t, h)
        t += h
        rows.append(kf.read())
    kf.close()
    return np.array(rows)


def test_changed_parameters_agree(fmu_dir: Path, native_fmus: dict[str, Path], tmp_path: Path) -> None:
    """The filter alone with its free parameters away from their defaults (model error, ε, the converters'
    ranges and noise levels, the initial guess, the start speed): both flavours give the same bits, and the
    changes did change the native filter."""
    start = {
        "model_error": 0.8,
        "model_perturbation": 0.4,
        "full_scale": 0.35,
        "noise_levels": 12.0,
        "rate_full_scale": 5.0,
        "rate_noise_levels": 6.0,
        "q0[2]": 0.05,
        "qd0[4]": -0.3,
        "U": 1.7,
    }
    py = _drive_filter(fmu_dir / "JointKalmanFilter.fmu", tmp_path / "py", start, 300)
    c = _drive_filter(native_fmus["JointKalmanFilter"], tmp_path / "c", start, 300)
    default = _drive_filter(native_fmus["JointKalmanFilter"], tmp_path / "c0", {}, 20)
    assert np.array_equal(py, c)
    assert not np.allclose(default, c[:40])


@pytest.mark.parametrize(("name", "value", "built"), [("link_mass[2]", 3.0, None), ("linear", True, "0")])
def test_structural_parameters_refused(
    name: str,
    value: object,
    built: str | None,
    native_fmus: dict[str, Path],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    """The tail parameters and ``linear`` (the load basis is taken at build time) are refused at initialisation,
    by name (fmpy's default logger prints the FMU's log)."""
    path = native_fmus["JointKalmanFilter"]
    md = read_model_description(str(path))
    var = next(v for v in md.modelVariables if v.name == name)
    fmu = FMU2Slave(
        guid=md.guid, unzipDirectory=extract(str(path), str(tmp_path)), modelIdentifier=md.coSimulation.modelIdentifier
    )
    fmu.instantiate(loggingOn=True)
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    if var.type == "Boolean":
        fmu.setBoolean([var.valueReference], [bool(value)])
    else:
        fmu.setReal([var.valueReference], [float(value)])
    with pytest.raises(FMICallException):
        fmu.exitInitializationMode()
    fmu.freeInstance()
    out = capsys.readouterr().out
    assert f"parameter {name} = " in out and f"the native FMU was generated for {name} = " in out
    if built is not None:
        assert f"generated for {name} = {built}" in out


def test_fmu_state_round_trip_keeps_the_latched_posterior(native_fmus: dict[str, Path], tmp_path: Path) -> None:
    """The posterior the outputs latched is state: after serialising the FMU state and restoring it, stepping
    on with the same inputs repeats the same bits (and a fresh instance at the same inputs does not, so the
    restored state carried something)."""
    kf = Slave(native_fmus["JointKalmanFilter"], tmp_path / "kf")

    def advance(kf: Slave, k0: int, steps: int) -> np.ndarray:
        rows = []
        for k in range(k0, k0 + steps):
            t = k * 1e-3
            for i in range(4):
                kf.set(f"q_meas[{i + 1}]", 0.2 * math.sin(6.0 * t + i))
                kf.set(f"qd_meas[{i + 1}]", 1.2 * math.cos(6.0 * t + i))
                kf.set(f"tau[{i + 1}]", 20.0 * math.sin(6.0 * t - i))
            rows.append(kf.read())
            kf.fmu.doStep(t, 1e-3)
        return np.array(rows)

    advance(kf, 0, 50)
    saved = kf.fmu.serializeFMUstate(kf.fmu.getFMUstate())
    first = advance(kf, 50, 30)
    kf.fmu.setFMUstate(kf.fmu.deSerializeFMUstate(saved))
    again = advance(kf, 50, 30)
    kf.close()
    assert np.array_equal(first, again)
    fresh = Slave(native_fmus["JointKalmanFilter"], tmp_path / "fresh")
    assert not np.array_equal(advance(fresh, 50, 30), first)
    fresh.close()
