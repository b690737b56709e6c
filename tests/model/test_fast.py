"""The compiled batch simulator (rfv.model.fast) is the closed form: the compiled
dynamics.rolling_equations equals the Python one at random states to 1e-9 relative, its RK4 is
simulate.rk4_steps float for float, its RK45 is simulate.simulate (scipy RK45) to 1e-9, and a
batch of parameter sets equals the sets run one by one."""

import math

import numpy as np
import pytest

from rfv.model import dynamics, fast
from rfv.model.params import load_params
from rfv.model.simulate import initial_state, rk4_steps, simulate


def _random_states(rng, n):
    return [(rng.uniform(-math.pi, math.pi), rng.uniform(-math.pi, math.pi), rng.uniform(-3, 3),
             rng.uniform(-10, 10), rng.uniform(-10, 10), *rng.uniform(-2, 2, 4)) for _ in range(n)]


def test_compiled_equations_equal_the_closed_form():
    rng = np.random.default_rng(7)
    for name in ("set1", "set2"):
        p = load_params(name)
        c = dynamics.rolling_constants(p)
        f = dynamics.rolling_terms(p)
        for sg, al, v, ds, da, FyF, MxF, MzF, FzB in _random_states(rng, 300):
            FzB = FzB * 10.0  # up to 2x the weight: exercises the F_N >= 0 clamp too
            ref = f(sg, al, v, ds, da, FyF, MxF, MzF, FzB)
            got = fast.equations(c, sg, al, v, ds, da, FyF, MxF, MzF, FzB)
            np.testing.assert_allclose(got, ref, rtol=1e-9, atol=1e-12)


def test_rk4_is_rk4_steps():
    p = load_params("set1")
    s0 = initial_state(sigma_dot0=5.0, alpha0=0.5, alpha_dot0=2.0, v0=0.1)
    ref = np.array(rk4_steps(s0, 0.002, p, 2000))
    got = fast.rk4(fast.constants_array(p), s0, 0.002, 2001)[0]
    np.testing.assert_allclose(got[0], s0, rtol=0, atol=0)
    np.testing.assert_allclose(got[1:], ref, rtol=1e-12, atol=1e-12)
    # substeps: 2 steps of 1 ms per output interval
    ref2 = np.array(rk4_steps(s0, 0.001, p, 400))[1::2]
    got2 = fast.rk4(fast.constants_array(p), s0, 0.002, 201, substeps=2)[0]
    np.testing.assert_allclose(got2[1:], ref2, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("name,s0", [
    ("set1", initial_state(sigma_dot0=3.0, alpha0=2.5, alpha_dot0=0.0, v0=0.3)),
    ("set2", initial_state(sigma_dot0=12.0, alpha0=math.pi - 0.3)),
])
def test_rk45_is_simulate(name, s0):
    p = load_params(name)
    ref = simulate(p, s0, 8.0)
    got, nfev = fast.rk45(fast.constants_array(p), s0, 0.002, len(ref.t))
    assert nfev[0] == ref.nfev  # the same steps as scipy's RK45
    np.testing.assert_allclose(got[0], ref.states, rtol=0, atol=1e-9)


def test_batch_equals_single_runs_and_parallel():
    base = load_params("set1")
    ps = [base.replace(Iy=base.Iy * (0.8 + 0.05 * i), h=base.h * (1.0 + 0.1 * i)) for i in range(6)]
    s0 = np.array([initial_state(sigma_dot0=2.0 + i, alpha0=0.3, alpha_dot0=1.0) for i in range(6)])
    C = fast.constants_array(ps)
    batch = fast.rk4(C, s0, 0.002, 501)
    par = fast.rk4(C, s0, 0.002, 501, parallel=True)
    b45, n45 = fast.rk45(C, s0, 0.002, 501, parallel=True)
    for i, p in enumerate(ps):
        one = fast.rk4(fast.constants_array(p), s0[i], 0.002, 501)[0]
        assert np.array_equal(batch[i], one) and np.array_equal(par[i], one)
        ref = simulate(p, s0[i], 1.0)
        np.testing.assert_allclose(b45[i], ref.states, rtol=0, atol=1e-9)
        assert n45[i] == ref.nfev
