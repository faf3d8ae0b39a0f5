"""The SQP solver on problems with known optima, against scipy's SLSQP on
random ones, its bound on a variable's steps, and its stops (iteration
limit, a callback that raises, a linearisation with no feasible point)."""
import numpy as np
import pytest
from scipy.optimize import minimize as scipy_minimize

from coop_planner import sqp


def hs071():
    """Hock-Schittkowski 71 with its equality as two inequalities; optimum
    17.0140173 at (1, 4.7429994, 3.8211503, 1.3794082)."""
    f = lambda x: x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2]                       # noqa: E731
    df = lambda x: np.array([x[3] * (2 * x[0] + x[1] + x[2]), x[0] * x[3], x[0] * x[3] + 1.0,  # noqa: E731
                             x[0] * (x[0] + x[1] + x[2])])
    g = lambda x: np.array([np.prod(x) - 25.0, 40.0 - x @ x, x @ x - 40.0])          # noqa: E731
    dg = lambda x: np.array([np.prod(x) / x, -2.0 * x, 2.0 * x])                     # noqa: E731
    return f, df, g, dg


def test_hs071_reaches_its_known_optimum():
    f, df, g, dg = hs071()
    r = sqp.minimize(f, df, g, dg, np.array([1.0, 5.0, 5.0, 1.0]), np.ones(4), np.full(4, 5.0))
    assert r.success, r.message
    assert f(r.z) == pytest.approx(17.0140173, abs=1e-6)
    np.testing.assert_allclose(r.z, [1.0, 4.7429994, 3.8211503, 1.3794082], atol=1e-5)
    assert g(r.z).min() >= -1e-8


def test_a_curved_row_and_a_linear_row_active_together():
    """min (x-2)^2 + (y-1)^2 s.t. y >= x^2 and x + y <= 2: the optimum (1, 1)
    has both rows active, with multipliers 2/3 and 2/3 (KKT by hand)."""
    f = lambda z: (z[0] - 2.0) ** 2 + (z[1] - 1.0) ** 2                              # noqa: E731
    df = lambda z: np.array([2.0 * (z[0] - 2.0), 2.0 * (z[1] - 1.0)])               # noqa: E731
    g = lambda z: np.array([z[1] - z[0] ** 2, 2.0 - z[0] - z[1]])                    # noqa: E731
    dg = lambda z: np.array([[-2.0 * z[0], 1.0], [-1.0, -1.0]])                      # noqa: E731
    r = sqp.minimize(f, df, g, dg, np.array([0.0, 0.5]), np.full(2, -5.0), np.full(2, 5.0))
    assert r.success, r.message
    np.testing.assert_allclose(r.z, [1.0, 1.0], atol=1e-7)


@pytest.mark.parametrize("seed", range(6))
def test_random_problems_agree_with_scipy_slsqp(seed):
    """A convex quadratic with random nonlinear (convex) rows and a box: the
    unique optimum, found by both solvers from the same start."""
    rng = np.random.default_rng(seed)
    n, m = 6, 40
    Q = rng.normal(size=(n, n))
    Q = Q @ Q.T + 0.5 * np.eye(n)
    c = rng.normal(size=n) * 3.0
    A = rng.normal(size=(m, n))
    b = rng.uniform(0.5, 2.0, m)
    f = lambda x: 0.5 * x @ Q @ x + c @ x                                            # noqa: E731
    df = lambda x: Q @ x + c                                                        # noqa: E731
    g = lambda x: b - A @ x - 0.1 * (x @ x)                                          # noqa: E731
    dg = lambda x: -A - 0.2 * x[None, :]                                            # noqa: E731
    lb, ub = np.full(n, -1.0), np.full(n, 1.0)
    ours = sqp.minimize(f, df, g, dg, np.zeros(n), lb, ub, max_iter=200)
    ref = scipy_minimize(f, np.zeros(n), jac=df, method="SLSQP", bounds=list(zip(lb, ub)),
                         constraints=[{"type": "ineq", "fun": g, "jac": dg}], options={"ftol": 1e-12, "maxiter": 200})
    assert ours.success and ref.success
    assert f(ours.z) == pytest.approx(f(ref.x), abs=1e-7)
    np.testing.assert_allclose(ours.z, ref.x, atol=1e-5)
    assert g(ours.z).min() >= -1e-8 and np.all(ours.z >= lb) and np.all(ours.z <= ub)


@pytest.mark.parametrize("seed", range(6))
def test_a_qp_on_the_near_rows_is_the_qp_on_all_rows(seed):
    """``_qp`` leaves rows with g >= SCREEN out until its step violates
    one, then solves again with those added: its step and multipliers are
    those of DAQP on every row at once, also where the first step crosses
    rows that sat out (the rows' far side is within the box's reach) and
    where the rows have no feasible point (soft)."""
    import daqp
    rng = np.random.default_rng(seed)
    n, m = 6, 400
    M = rng.normal(size=(n, n))
    B = M @ M.T + np.eye(n)
    df = -30.0 * np.eye(n)[0] + rng.normal(size=n)         # the unconstrained step: far along +x_0
    J = rng.normal(size=(m, n))
    g = rng.uniform(0.0, 3.0, size=m)
    near = g < sqp.SCREEN
    J[near, 0] = np.abs(J[near, 0])                        # the near rows let x_0 grow; the far ones stop it
    J[~near, 0] = -2.0 - np.abs(J[~near, 0])
    if seed >= 4:                                          # contradictory rows: no feasible step
        g = rng.uniform(-5.0, -1.0, size=m)
        J[m // 2:] = -J[:m // 2]
    lo, hi = -np.full(n, 2.0), np.full(n, 2.0)
    d, lam, dual = sqp._qp(B, df, J, g, lo, hi)
    assert d is not None
    sense = None if seed < 4 else np.concatenate([np.zeros(n, np.int32), np.full(m, 8, np.int32)])
    args = (B, df, J, np.concatenate([hi, np.full(m, sqp.INF)]), np.concatenate([lo, -g]))
    ref, _, flag, info = daqp.solve(*args) if sense is None else daqp.solve(*args, sense)
    assert flag in sqp.QP_OPTIMAL
    np.testing.assert_allclose(d, ref, atol=1e-6)
    np.testing.assert_allclose(lam, np.maximum(0.0, -np.asarray(info["lam"])[n:]), atol=1e-6)
    if seed < 4:
        left_out = g >= sqp.SCREEN
        assert left_out.sum() > m // 2                     # most rows sat out of the first QP ...
        assert np.any(left_out & (np.abs(J @ d + g) < 1e-9))  # ... and one of them is active at the solution


def test_a_linearisation_without_a_feasible_point_is_relaxed():
    """At x = 0 the row x^2 - 1 >= 0 linearises to -1 >= 0 (no feasible step):
    its row goes soft, and the solver still reaches the optimum x = 3."""
    f = lambda x: (x[0] - 3.0) ** 2                                                  # noqa: E731
    df = lambda x: np.array([2.0 * (x[0] - 3.0)])                                   # noqa: E731
    g = lambda x: np.array([x[0] ** 2 - 1.0])                                       # noqa: E731
    dg = lambda x: np.array([[2.0 * x[0]]])                                         # noqa: E731
    r = sqp.minimize(f, df, g, dg, np.array([0.0]), np.array([-10.0]), np.array([10.0]))
    assert r.success, r.message
    assert r.z[0] == pytest.approx(3.0, abs=1e-7)


def test_the_iteration_limit_and_the_callback():
    f, df, g, dg = hs071()
    seen = []
    r = sqp.minimize(f, df, g, dg, np.array([1.0, 5.0, 5.0, 1.0]), np.ones(4), np.full(4, 5.0),
                     callback=lambda z: seen.append(z.copy()), max_iter=2)
    assert not r.success and r.iterations == 2 and "iteration limit" in r.message
    assert len(seen) == 2 and np.array_equal(seen[-1], r.z)

    class Stop(Exception):
        pass

    def stop(z):
        raise Stop()
    with pytest.raises(Stop):
        sqp.minimize(f, df, g, dg, np.array([1.0, 5.0, 5.0, 1.0]), np.ones(4), np.full(4, 5.0), callback=stop)


def test_a_kept_fraction_bounds_each_step_and_the_optimum_stays():
    """min T s.t. 1 - a / T^2 >= 0 (the search's rows in T), a = 0.01, from
    T = 1: the first QP's row is slack and its step runs to the box (T =
    1e-3), from where Newton on 1 / T^2 climbs back 1.5x an iteration.
    Keeping 0.2 of T a step, no iterate falls below a fifth of the one
    before, the optimum T = 0.1 is the same and fewer iterations reach it."""
    f = lambda z: float(z[0])                                                        # noqa: E731
    df = lambda z: np.array([1.0])                                                  # noqa: E731
    g = lambda z: np.array([1.0 - 0.01 / z[0] ** 2])                                # noqa: E731
    dg = lambda z: np.array([[0.02 / z[0] ** 3]])                                   # noqa: E731
    runs = {}
    for name, keep in (("free", None), ("kept", np.array([0.2]))):
        seen = [np.array([1.0])]
        r = sqp.minimize(f, df, g, dg, seen[0], np.array([1e-3]), np.array([10.0]),
                         callback=lambda z: seen.append(z.copy()), keep=keep)
        assert r.success, r.message
        assert r.z[0] == pytest.approx(0.1, abs=1e-7)
        runs[name] = (r.iterations, [float(z[0]) for z in seen])
    (free, free_path), (kept, kept_path) = runs["free"], runs["kept"]
    assert min(free_path) < 0.01                                         # the unbounded first step
    assert all(b >= 0.2 * a * (1 - 1e-12) for a, b in zip(kept_path, kept_path[1:]))
    assert kept < free, (kept, free)


def test_nan_keeps_no_bound():
    """keep NaN on a variable: the steps the solver takes without keep."""
    f, df, g, dg = hs071()
    z0, lb, ub = np.array([1.0, 5.0, 5.0, 1.0]), np.ones(4), np.full(4, 5.0)
    free = sqp.minimize(f, df, g, dg, z0, lb, ub)
    nan = sqp.minimize(f, df, g, dg, z0, lb, ub, keep=np.full(4, np.nan))
    assert np.array_equal(free.z, nan.z) and free.iterations == nan.iterations


def test_the_first_curvature_given_is_the_one_used():
    """A quadratic f = 1/2 z'Qz - b'z with one linear row: started from Q
    itself (B0), the first QP is the problem, and one step solves it; from
    the identity the BFGS model needs several. The optimum is the same."""
    Q = np.diag([100.0, 1.0, 0.01])
    b = np.array([1.0, 2.0, 0.5])
    f = lambda z: 0.5 * z @ Q @ z - b @ z                                           # noqa: E731
    df = lambda z: Q @ z - b                                                         # noqa: E731
    g = lambda z: np.array([10.0 - z.sum()])                                         # noqa: E731
    dg = lambda z: -np.ones((1, 3))                                                  # noqa: E731
    box = np.full(3, -100.0), np.full(3, 100.0)
    exact = sqp.minimize(f, df, g, dg, np.zeros(3), *box, B0=Q)
    plain = sqp.minimize(f, df, g, dg, np.zeros(3), *box)
    assert exact.success and plain.success
    assert exact.iterations <= 2 < plain.iterations, (exact.iterations, plain.iterations)
    np.testing.assert_allclose(exact.z, plain.z, atol=1e-6)
    np.testing.assert_allclose(exact.z, np.linalg.solve(Q, b) - (np.linalg.solve(Q, b).sum() - 10.0)
                               * np.linalg.solve(Q, np.ones(3)) / np.linalg.solve(Q, np.ones(3)).sum(), atol=1e-6)


def test_a_given_curvature_is_used_at_every_iterate():
    """A nonlinear least-squares objective (Rosenbrock's, r = (10 (y - x^2),
    1 - x)) with a linear row active at the optimum: with the Gauss-Newton
    matrix J'J at every iterate (``hessian``, given the last QP's
    multipliers too) the SQP reaches the same
    optimum as with BFGS, in fewer iterations; a curvature that gives None
    everywhere is BFGS itself (the same iterates); a singular J'J is made
    positive definite (one residual only: rank 1)."""
    res = lambda z: np.array([10.0 * (z[1] - z[0] ** 2), 1.0 - z[0]])                 # noqa: E731
    jac = lambda z: np.array([[-20.0 * z[0], 10.0], [-1.0, 0.0]])                     # noqa: E731
    f = lambda z: 0.5 * res(z) @ res(z)                                               # noqa: E731
    df = lambda z: jac(z).T @ res(z)                                                 # noqa: E731
    g = lambda z: np.array([1.5 - z[0] - z[1]])                                       # x + y <= 1.5: active
    dg = lambda z: -np.ones((1, 2))                                                  # noqa: E731
    z0, box = np.array([-1.2, 1.0]), (np.full(2, -5.0), np.full(2, 5.0))
    seen = []

    def gauss_newton(z, lam):
        seen.append((z.copy(), lam.copy()))
        return jac(z).T @ jac(z)
    gn = sqp.minimize(f, df, g, dg, z0, *box, hessian=gauss_newton, max_iter=200)
    bfgs = sqp.minimize(f, df, g, dg, z0, *box, max_iter=200)
    none = sqp.minimize(f, df, g, dg, z0, *box, hessian=lambda z, lam: None, max_iter=200)
    assert gn.success and bfgs.success, (gn.message, bfgs.message)
    np.testing.assert_allclose(gn.z, bfgs.z, atol=1e-5)
    assert gn.z.sum() == pytest.approx(1.5, abs=1e-8) and g(gn.z)[0] >= -1e-9
    assert gn.iterations < bfgs.iterations, (gn.iterations, bfgs.iterations)
    assert len(seen) >= gn.iterations + 1                  # z0 and every accepted step
    assert not seen[0][1].any() and seen[-1][1][0] > 0      # the row's multiplier: none at z0, then the QP's
    assert np.array_equal(none.z, bfgs.z) and none.iterations == bfgs.iterations
    rank1 = sqp._definite(np.outer([1.0, 2.0], [1.0, 2.0]))
    assert np.linalg.eigvalsh(rank1).min() >= sqp.DEFINITE_FLOOR * 5.0 * (1 - 1e-9)
