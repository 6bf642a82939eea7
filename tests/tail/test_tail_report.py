"""The report's numbers (REFERENCE A2–A5, the results users check) and its consistency."""

from __future__ import annotations

import numpy as np
import pytest

from biouuv.components.tail.report import EXPECTED, format_report, main, tail_report


@pytest.fixture(scope="module")
def report():
    return tail_report(samples=360)


def test_torque_amplitudes_reference_a4(report):
    # measured 2306.7, 1824.4, 1107.2, 445.1 in-lbf; REFERENCE A4 ≈ 2300, 1820, 1110, 445
    assert report["torque_amplitude_inlbf"] == pytest.approx(EXPECTED["torque_amplitude_inlbf"], rel=0.01)
    assert np.allclose(np.array(report["torque_amplitude"]) / 0.1129848, report["torque_amplitude_inlbf"], rtol=1e-5)
    # "about 90 % hydrodynamic": measured 0.904 at joint 1, rising to 0.98 at the fin
    assert report["hydro_share"][0] == pytest.approx(0.90, abs=0.01)
    assert np.all(np.diff(report["hydro_share"]) > 0)


def test_propulsion_and_power_consistency(report):
    assert report["thrust"] == pytest.approx(27.0, abs=0.5)
    assert report["power"] == pytest.approx(98.0, abs=1.0)
    assert report["efficiency"] == pytest.approx(0.68, abs=0.005)
    # ⟨q̇ᵀτ⟩ of the full inverse dynamics = hydrodynamic power = Lighthill's TE form (rigid part periodic)
    assert report["actuator_power"] == pytest.approx(report["power"], rel=1e-9)
    assert report["trailing_edge_power"] == pytest.approx(report["power"], rel=1e-9)


def test_coriolis_share_below_one_percent_and_linear_model_close(report):
    assert max(report["coriolis_share"]) < 0.01  # documents: < 1 %; measured ≤ 0.095 %
    assert report["linear_model_torque_amplitude_inlbf"] == pytest.approx(report["torque_amplitude_inlbf"], rel=0.002)


def test_stability_ratio_and_comparison(report):
    assert report["unstable_eigenvalues"] == pytest.approx([3.6, 8.4, 12.6], abs=0.05)
    assert report["added_mass_ratio"] == pytest.approx(34.0, abs=0.5)
    assert all(1.6 < r < 1.85 for r in report["discrete_over_continuous"])


def test_corner_forces_and_the_torque_ratio(report):
    """Removing the concentrated corner forces (README "VCUUV tail") leaves joint 4 alone — no joint lies
    downstream of it, so no corner has an arm about it — and does not bring the ratio near the documents' 1.3."""
    with_corners, without = (
        np.array(report["discrete_over_continuous"]),
        np.array(report["discrete_without_corners_over_continuous"]),
    )
    assert without[3] == pytest.approx(with_corners[3], rel=1e-12)
    assert np.all(without > 1.6)
    # regression guard (our own output, tools/tail_report.py): 1.83, 1.81, 1.74, 1.76
    assert without == pytest.approx([1.83, 1.81, 1.74, 1.76], abs=0.006)
    assert report["gains_design_spec"] == pytest.approx([3333.33, 532.61], abs=0.01)


def test_speed_sweep_physics(report):
    sweep = report["sweep"]
    u = np.array([s["U"] for s in sweep])
    thrust = np.array([s["thrust"] for s in sweep])
    power = np.array([s["power"] for s in sweep])
    eta = np.array([s["efficiency"] for s in sweep])
    assert np.all(np.diff(thrust) < 0) and np.all(np.diff(eta) > 0)  # fixed kinematics: slip rises with U
    assert np.all(power > thrust * u)  # η < 1: energy left in the wake
    assert np.allclose(eta, thrust * u / power)


def test_text_and_cli(report, capsys):
    text = format_report(report)
    assert "2306.7" in text and "REFERENCE" in text
    assert main(["--samples", "90"]) == 0
    assert "Froude efficiency" in capsys.readouterr().out
