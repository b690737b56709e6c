"""One source of truth for the controller's numbers: the generated firmware header equals what the
TOML files give, and the firmware's model (Eq. 57) and allocation agree with the host's."""

import math
import random
import subprocess
import sys

import numpy as np
import pytest

from rfv.control import constants
from rfv.control.airframe import load_airframe
from rfv.control.bounds import load_bounds
from rfv.control.design import default_design
from rfv.errors import RfvError
from rfv.firmware.core import firmware_allocate, firmware_flat_inputs
from rfv.model.flatness import flat_inputs
from rfv.model.params import load_params


def test_generated_header_is_up_to_date():
    assert constants.HEADER.read_text() == constants.render(default_design())
    r = subprocess.run([sys.executable, "-m", "rfv.control.constants", "--check"], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def test_firmware_eq57_matches_host_flatness():
    p = load_params("set1")
    rng = random.Random(5)
    worst = 0.0
    for _ in range(400):
        x = [rng.uniform(-math.pi, math.pi), rng.uniform(-2, 2), rng.uniform(-5, 5), rng.uniform(-0.6, 0.6),
             rng.uniform(-3, 3), rng.uniform(-20, 20), rng.uniform(-2, 2), rng.uniform(-2, 2)]
        fz = rng.uniform(0, 9)
        fw = firmware_flat_inputs(*x, FzB=fz)
        host = flat_inputs(*x, p, FzB=fz)
        for a, b in zip(fw, host):
            worst = max(worst, abs(a - b) / max(1.0, abs(b)))
    assert worst <= 1e-12, worst


def test_allocation_is_the_pseudo_inverse_inside_the_rotor_range():
    af = load_airframe()
    P = af.allocation()
    rng = random.Random(2)
    for _ in range(200):
        w = [rng.uniform(4, 12), rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2), rng.uniform(-0.03, 0.03)]
        expect = P @ np.array(w)
        if expect.min() < 0 or expect.max() > af.thrust_max:
            continue
        T, bits = firmware_allocate(w, 30.0)
        assert bits == 0
        assert np.allclose(T, expect, rtol=0, atol=1e-9)
        assert np.allclose(af.effectiveness() @ np.array(T), w, atol=1e-9)


def test_allocation_saturation_priorities():
    af = load_airframe()
    B = af.effectiveness()
    # yaw beyond what 2 N of collective allows: the pitch moment and the thrust are kept, yaw cut
    T, bits = firmware_allocate([2.0, 0.05, 0.0, 0.2], 9.0)
    w = B @ np.array(T)
    assert min(T) >= 0 and bits & 0b1000  # yaw_reduced
    assert w[1] == pytest.approx(0.05, abs=1e-9) and 0 < w[3] < 0.2
    # zero cap: no thrust at all, whatever is asked
    T, bits = firmware_allocate([5.0, 0.3, 0.1, 0.05], 0.0)
    assert T == [0.0] * 4 and bits & 0b10100  # thrust_limited, pitch_scaled
    # a huge pitch moment is scaled to the rotor range, every rotor stays in [0, T_max]
    T, bits = firmware_allocate([10.0, 5.0, 0.0, 0.0], 30.0)
    assert bits & 0b100 and all(0 <= t <= af.thrust_max for t in T)
    assert (B @ np.array(T))[1] == pytest.approx(2 * 0.117 * af.thrust_max, rel=1e-8)  # bisection: 2^-30


def test_bounds_file_errors_are_one_line(tmp_path):
    bad = tmp_path / "b.toml"
    bad.write_text("[coefficients.Ix]\nvalue = 0.012\nlower = 0.013\nupper = 0.014\nunit = 'kg m^2'\n")
    with pytest.raises(RfvError, match="lower <= value <= upper"):
        load_bounds(bad)
    bad.write_text("[coefficients.nope]\nvalue = 1\nlower = 0\nupper = 2\n")
    with pytest.raises(RfvError, match="not a model parameter"):
        load_bounds(bad)


def test_sliding_gains_bound_the_model_error_at_random_states():
    # F and E are maxima over the envelope grid and the corners: random states inside the
    # envelope at random corners must not exceed them by more than the grid's interpolation
    from rfv.control.bounds import corners, perturbed
    from rfv.control.gains import free_accelerations
    d = default_design()
    p = d.params
    v, r, a, w = d.ctl.envelope
    rng = random.Random(3)
    cs = corners(d.bounds)
    worst = np.zeros(3)
    for _ in range(300):
        q = perturbed(p, rng.choice(cs))
        s = (rng.uniform(-a, a), rng.uniform(-v, v), rng.uniform(-r, r), rng.uniform(-w, w), rng.uniform(0, d.thrust_max))
        e = np.abs(np.array(free_accelerations(q, *s)) - np.array(free_accelerations(p, *s)))
        worst = np.maximum(worst, e / np.array(d.gains.F))
    assert np.all(worst <= 1.0), worst


def test_identify_coefficient_bounds_become_parameter_bounds(tmp_path):
    # rfv identify's coefficients.toml (docs/identify.md) read as parameter bounds: each interval
    # converts back to the parameter it came from, and a design (gains) is made from it
    from rfv.control.bounds import load_bounds
    from rfv.control.design import make_design
    from rfv.identify.coefficients import coefficient_bounds, write_coefficients

    p = load_params("set1")
    fitted = ["Ix", "Iy", "Iz", "h", "mu_rr", "mu_visc", "CD"]
    sd = np.array([0.0006, 0.0005, 0.0009, 0.0008, 0.002, 0.0001, 0.004])
    bounds = coefficient_bounds(p, fitted, np.diag(sd ** 2), [], {}, coverage_sigma=3.0)
    f = tmp_path / "coefficients.toml"
    write_coefficients(f, bounds, 3.0, "test")
    with pytest.raises(RfvError, match="need the parameter set"):
        load_bounds(f)
    b = load_bounds(f, p)
    for k, s in zip(fitted, sd):
        assert b[k].value == pytest.approx(getattr(p, k), rel=1e-9)
        assert b[k].upper - b[k].value == pytest.approx(3 * s, rel=1e-6), k
        assert b[k].value - b[k].lower == pytest.approx(3 * s, rel=1e-6), k
    d = make_design(bounds=f)
    assert 0 < d.gains.F[0] and d.gains.F[1] > 0
