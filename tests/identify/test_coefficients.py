"""The coefficients file (docs/identify.md): values are the equations' own constants, bounds follow
the covariance, undetermined parameters give their prior range, and the reader checks the file."""

import math

import numpy as np
import pytest

from rfv.errors import RfvError
from rfv.identify import coefficients as C
from rfv.model.dynamics import rolling_constants
from rfv.model.params import load_params


def test_values_are_the_equations_constants():
    p = load_params("set1")
    c = rolling_constants(p)
    b = {x.name: x for x in C.coefficient_bounds(p, [], None, [], {})}
    assert b["m_y"].value == pytest.approx(c.m_y, rel=1e-15)
    assert b["mBh"].value == pytest.approx(c.mBh, rel=1e-15)
    assert b["dI"].value == pytest.approx(c.dI, rel=1e-15)
    assert b["mBgh"].value == pytest.approx(c.mBgh, rel=1e-15)
    assert b["J_y"].value == pytest.approx(c.Iy + c.J0, rel=1e-15)
    assert b["J_z"].value == pytest.approx(c.Iz + c.J0, rel=1e-15)
    assert b["M_rr"].value == pytest.approx(c.muR * c.W / 2.0, rel=1e-15)
    # nothing estimated: every bound collapses onto the value
    assert all(x.lower == x.value == x.upper and x.identifiable for x in b.values())


def test_delta_method_and_prior(tmp_path):
    p = load_params("set1")
    fitted = ["Iy", "Iz", "h", "CD"]
    sd = np.array([1e-4, 2e-4, 1e-4, 0.0])
    corr = np.eye(4)
    corr[0, 1] = corr[1, 0] = 0.5
    cov = corr * np.outer(sd, sd)
    bounds = C.coefficient_bounds(p, fitted, cov, ["CD"], {"CD": (0.0, 2 * p.CD)}, coverage_sigma=3.0)
    b = {x.name: x for x in bounds}
    # var(Iz - Iy) = 1e-8 + 4e-8 - 2 * 0.5 * 1e-4 * 2e-4 = 3e-8
    assert b["dI"].sigma == pytest.approx(math.sqrt(3e-8), rel=1e-6)
    assert b["dI"].upper - b["dI"].value == pytest.approx(3 * math.sqrt(3e-8), rel=1e-6)
    assert b["mBh"].sigma == pytest.approx(p.mB * 1e-4, rel=1e-6)
    assert not b["CD"].identifiable and math.isnan(b["CD"].sigma)
    assert (b["CD"].lower, b["CD"].upper) == pytest.approx((0.0, 2 * p.CD))
    assert b["m_y"].sigma == 0.0 and b["Ix"].sigma == 0.0
    path = tmp_path / "coefficients.toml"
    C.write_coefficients(path, bounds, 3.0, "test")
    back = C.load_coefficients(path)
    assert set(back) == set(C.NAMES)
    assert back["dI"]["upper"] == pytest.approx(b["dI"].upper, rel=1e-15)
    assert back["CD"]["identifiable"] is False


def test_reader_rejects_bad_files(tmp_path):
    p = load_params("set1")
    path = tmp_path / "c.toml"
    text = C.format_coefficients(C.coefficient_bounds(p, [], None, [], {}), 3.0, "t")
    path.write_text(text.replace("[coefficients.dI]", "[coefficients.dIx]"))
    with pytest.raises(RfvError, match=r"missing \[coefficients.dI\]"):
        C.load_coefficients(path)
    path.write_text(text.replace("format = 1", "format = 7"))
    with pytest.raises(RfvError, match="format 7"):
        C.load_coefficients(path)
    path.write_text("format = 1\n[coefficients.m_y]\nvalue = 2.0\nlower = 3.0\nupper = 4.0\n")
    with pytest.raises(RfvError, match="lower <= value <= upper"):
        C.load_coefficients(path)
    with pytest.raises(RfvError, match="no such coefficients file"):
        C.load_coefficients(tmp_path / "none.toml")
