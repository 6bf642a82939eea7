"""``jacobi-noniterative`` (biouuv/cosim/algorithms/jacobi_noniterative.py), the worked example of README
"Extending biouuv": Jacobi that never re-solves a real algebraic loop while stepping, so the loop carries a
one-step delay — checked against the recurrence that delay defines."""

from __future__ import annotations

import numpy as np
from synthetic import H, gain_loop

from biouuv.cosim.recorder import read_results


def test_jacobi_noniterative_carries_the_loop_one_step_late(tmp_path):
    """Not re-solved, the loop is the recurrence y_a[n+1] = 0.5·y_b[n] + s(t_n+1), y_b[n+1] = 0.5·y_a[n]."""
    system, result = gain_loop(tmp_path, "jacobi-noniterative")
    assert result.status == "ok"
    assert "not iterated while stepping: each carries a one-step delay" in system.plan.describe(H)
    r = read_results(tmp_path / "jacobi-noniterative" / "results.csv")
    ya, yb = [0.0], [0.0]
    for t in r["time"][1:]:
        ya, yb = [*ya, 0.5 * yb[-1] + (1.0 if t >= 0.5 - 1e-9 else 0.0)], [*yb, 0.5 * ya[-1]]
    np.testing.assert_allclose(r["a.y"], ya, rtol=1e-15, atol=0)
    np.testing.assert_allclose(r["b.y"], yb, rtol=1e-15, atol=0)
    assert r["a.y"][r["time"] > 0.45][0] == 1.0 != 4 / 3  # the first point after the switch: not yet settled
