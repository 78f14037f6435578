"""The B, C fit of the simplified tyre to the plant's MF 5.2 axle curve."""

from __future__ import annotations

import numpy as np
import pytest

from driftlab.config import VehicleParams
from driftlab.tires.fit import fit_simple_tire
from driftlab.tires.simple_mf import lateral_force_array


@pytest.mark.parametrize("B,C", [(-11.52, 1.62), (-7.0, 1.3), (-20.0, 1.9)])
def test_recovers_B_C_of_a_curve_generated_by_eq2(B, C):
    Fz, mu = 10221.0, 0.9
    r = fit_simple_tire(None, Fz, mu, curve=lambda a: lateral_force_array(a, Fz, mu, B, C))
    assert r.B == pytest.approx(B, rel=1e-6)
    assert r.C == pytest.approx(C, rel=1e-6)
    assert r.rms < 1e-6 * mu * Fz


def test_fit_to_the_shipped_tyre_at_the_paper_axle_loads():
    v = VehicleParams()
    for Fz in (v.Fz_f, v.Fz_r):
        r = fit_simple_tire(None, Fz, 1.0)
        assert r.B < 0 and 0 < r.C < 2
        assert r.rms_frac < 0.03  # eq. 2 describes the MF axle curve to within 3 % of mu Fz
        assert r.paper_rms > r.rms  # the fitted values are better than the paper's on this tyre
        # the fit matches the MF slope at zero: B C mu Fz ~ axle cornering stiffness (within 25 %)
        from driftlab.tires.mf52 import MF52

        K = 2 * MF52().cornering_stiffness(Fz / 2)
        assert r.B * r.C * Fz == pytest.approx(K, rel=0.25)


def test_errors_are_consistent():
    r = fit_simple_tire(None, 5475.0, 1.0, n=61)
    assert r.max_err >= r.rms and r.paper_max_err >= r.paper_rms
    assert r.rms_frac == pytest.approx(r.rms / 5475.0)
    assert np.isfinite([r.B, r.C, r.rms, r.paper_rms]).all()
