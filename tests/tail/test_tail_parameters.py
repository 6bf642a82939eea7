"""TailParameters: REFERENCE A4 defaults, derived quantities, the ±25 % scaling."""

from __future__ import annotations

import math

import pytest

from biouuv.components.tail.parameters import DEFAULT_SPEED, DEFAULT_TAIL, TailParameters
from biouuv.units import FOOT, INCH


def test_defaults_are_reference_a4():
    p = DEFAULT_TAIL
    assert p.link_lengths == pytest.approx([12 * INCH, 12 * INCH, 10 * INCH, 10 * INCH])
    assert p.masses == pytest.approx([25.0, 12.0, 5.1, 2.0])
    assert p.com_distances == pytest.approx([0.45 * 12 * INCH, 0.45 * 12 * INCH, 4.5 * INCH, 4.0 * INCH])
    assert p.link_inertias == pytest.approx([m * l * l / 12 for m, l in zip(p.masses, p.link_lengths, strict=True)])
    assert p.joint_positions == pytest.approx([0.0, 12 * INCH, 24 * INCH, 34 * INCH])
    assert p.length == pytest.approx(44 * INCH)
    assert p.section_depths[-1] == pytest.approx(24 * INCH)
    assert pytest.approx(8 * FOOT) == DEFAULT_SPEED and pytest.approx(2.4384) == DEFAULT_SPEED


def test_section_depths_follow_the_tuna_profile():
    # REFERENCE A4: 0.85/0.60/0.30/0.12 x 19.54 in (max body depth, documents), rounded to 0.1 in
    for depth, frac in zip(DEFAULT_TAIL.section_depths[:4], (0.85, 0.60, 0.30, 0.12), strict=True):
        assert depth / INCH == pytest.approx(frac * 19.54, abs=0.06)


def test_scaled_multiplies_masses_inertias_and_density_only():
    p = TailParameters(inertias=(1.0, 2.0, 3.0, 4.0))
    for factor in (0.75, 1.25):
        s = p.scaled(factor)
        assert s.masses == pytest.approx([factor * m for m in p.masses])
        assert s.link_inertias == pytest.approx([factor * i for i in p.link_inertias])
        assert s.density == pytest.approx(factor * p.density)
        assert s.link_lengths == p.link_lengths and s.section_depths == p.section_depths
        assert s.com_distances == pytest.approx(p.com_distances)
    d = DEFAULT_TAIL.scaled(1.25)
    assert d.link_inertias == pytest.approx([1.25 * i for i in DEFAULT_TAIL.link_inertias])


def test_frozen_and_hashable():
    assert hash(TailParameters()) == hash(DEFAULT_TAIL)
    with pytest.raises(AttributeError):
        DEFAULT_TAIL.density = 1000.0  # type: ignore[misc]


@pytest.mark.parametrize(
    "kwargs",
    [
        {"link_lengths": (1.0, 1.0, 1.0)},
        {"link_lengths": (1.0, -1.0, 1.0, 1.0)},
        {"dry_masses": (0.0, 0.0, 0.0, 0.0), "water_masses": (0.0, 0.0, 0.0, 0.0)},
        {"com_fractions": (0.5, 0.5, 0.5, 1.5)},
        {"density": -1.0},
        {"section_depths": (1.0, 1.0, 1.0, 1.0)},
    ],
)
def test_invalid_parameters_are_rejected(kwargs):
    with pytest.raises(ValueError):
        TailParameters(**kwargs)


def test_scaled_rejects_nonpositive_factor():
    with pytest.raises(ValueError):
        DEFAULT_TAIL.scaled(0.0)
    assert math.isclose(DEFAULT_TAIL.scaled(1.0).density, DEFAULT_TAIL.density)
