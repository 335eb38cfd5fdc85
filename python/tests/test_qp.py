"""lvictl.solve_qp / QpSolver against a reference written here in NumPy: every active set of the
box (and of the rows) enumerated, the KKT system of each solved, and the one that is primal and
dual feasible kept (the unique optimum of a strictly convex QP)."""
import inspect
import itertools
import os
import re

import numpy as np
import pytest

import lvictl

RNG = np.random.default_rng(3)


def reference(W, b, J, d, lo, hi, A=None, al=None, au=None):
    """The optimum by enumeration: each variable free, at its lower or at its upper bound; each
    row inactive, at a_lower or at a_upper. None if no KKT point is feasible (infeasible QP)."""
    n, m = len(b), len(d)
    A = np.zeros((0, n)) if A is None else A
    al = np.zeros(0) if al is None else al
    au = np.zeros(0) if au is None else au
    r = len(al)
    best = None
    for sx in itertools.product((0, -1, 1), repeat=n):
        if any((s == -1 and not np.isfinite(lo[i])) or (s == 1 and not np.isfinite(hi[i])) for i, s in enumerate(sx)):
            continue
        for sr in itertools.product((0, -1, 1), repeat=r):
            if any((s == -1 and not np.isfinite(al[k])) or (s == 1 and not np.isfinite(au[k])) for k, s in enumerate(sr)):
                continue
            # Equalities: J x = d, x_i = bound for fixed i, A_k x = bound for active k.
            rows, rhs = [J], [d]
            for i, s in enumerate(sx):
                if s:
                    e = np.zeros((1, n))
                    e[0, i] = 1
                    rows.append(e)
                    rhs.append([lo[i] if s < 0 else hi[i]])
            for k, s in enumerate(sr):
                if s:
                    rows.append(A[k:k + 1])
                    rhs.append([al[k] if s < 0 else au[k]])
            C = np.vstack(rows)
            c = np.concatenate([np.atleast_1d(v) for v in rhs])
            K = np.block([[W, C.T], [C, np.zeros((len(c), len(c)))]])
            try:
                sol = np.linalg.solve(K, np.concatenate([-b, c]))
            except np.linalg.LinAlgError:
                continue
            x, mult = sol[:n], sol[n:]
            if np.linalg.norm(K @ sol - np.concatenate([-b, c])) > 1e-9 * (1 + np.linalg.norm(K) * np.linalg.norm(sol)):
                continue
            tol = 1e-9 * (1 + np.abs(x).max())
            if np.any(x < lo - tol) or np.any(x > hi + tol) or (r and (np.any(A @ x < al - tol) or np.any(A @ x > au + tol))):
                continue
            # W x + b + C' mult = 0: a bound multiplier -mult_i must push inward.
            mu = mult[m:]
            mtol = 1e-9 * (1 + np.abs(mult).max())
            ok, j = True, 0
            for s in list(sx) + list(sr):
                if s:
                    if (s < 0 and mu[j] > mtol) or (s > 0 and mu[j] < -mtol):
                        ok = False
                    j += 1
            if ok:
                best = x
                return best
    return best


def random_qp(n, m, r=0, tight=False):
    M = RNG.normal(size=(n, n))
    W = M @ M.T + n * np.eye(n)
    b = RNG.normal(size=n)
    J = RNG.normal(size=(m, n))
    x0 = RNG.uniform(-0.5, 0.5, n)  # a feasible point, so the QP is feasible
    d = J @ x0
    width = 0.6 if tight else 3.0
    lo, hi = x0 - RNG.uniform(0.05, width, n), x0 + RNG.uniform(0.05, width, n)
    if r:
        A = RNG.normal(size=(r, n))
        al, au = A @ x0 - RNG.uniform(0.01, 0.5, r), A @ x0 + RNG.uniform(0.01, 0.5, r)
        return W, b, J, d, lo, hi, A, al, au
    return W, b, J, d, lo, hi


@pytest.mark.parametrize("seed", range(12))
def test_solve_qp_matches_enumeration(seed):
    n, m = 5, 2
    qp = random_qp(n, m, tight=seed % 2 == 0)
    ref = reference(*qp)
    r = lvictl.solve_qp(*qp)
    assert r.status == "solved"
    assert np.allclose(r.x, ref, atol=1e-7)
    assert r.x.shape == (n,) and r.y.shape == (m,) and r.lam.shape == (0,)
    assert r.iterations >= 1 and r.solve_us >= 0


@pytest.mark.parametrize("seed", range(6))
def test_rows_match_enumeration(seed):
    qp = random_qp(4, 1, r=2, tight=True)
    ref = reference(*qp)
    r = lvictl.solve_qp(*qp[:6], A=qp[6], a_lower=qp[7], a_upper=qp[8])
    assert r.status == "solved" and r.lam.shape == (2,)
    assert np.allclose(r.x, ref, atol=1e-7)


def test_puma_mtn_qp_matches_enumeration():
    # A state the closed loop passes through (MTN on the paper's task, t = 2.5 s).
    sc = lvictl.Scenario("paper")
    run = lvictl.simulate(sc, scheme="mtn", until=2.6)
    k = int(np.argmin(np.abs(run.ticks["t_s"] - 2.5)))
    q, qd = run.joint_matrix("q", "rad")[k], run.joint_matrix("qd", "rad_s")[k]
    P = lvictl.scheme_qp(sc, "mtn", q, qd, run.ticks["t_s"][k])
    r = lvictl.solve_qp(P["W"], P["b"], P["J"], P["d"], P["lower"], P["upper"])
    ref = reference(P["W"], P["b"], P["J"], P["d"], P["lower"], P["upper"])
    assert ref is not None and r.status == "solved"
    assert np.allclose(r.x, ref, atol=1e-7)


def test_methods_agree_and_reuse_warm_starts():
    qps = [random_qp(5, 2) for _ in range(5)]
    s = lvictl.QpSolver(5, 2)
    p = lvictl.QpSolver(5, 2, method="projection", time_cap_us=0, max_iterations=200000)
    assert s.method == "active_set" and p.method == "projection" and (s.n, s.m, s.r) == (5, 2, 0)
    for qp in qps:
        ref = reference(*qp)
        a = s.solve(*qp)
        assert a.status == "solved" and np.allclose(a.x, ref, atol=1e-7)
        b = p.solve(*qp)
        assert b.status in ("solved", "inaccurate") and np.allclose(b.x, ref, atol=1e-4)
    net = lvictl.QpSolver(5, 2, method="network")
    assert net.solve(*qps[0]).x.shape == (5,)
    with pytest.raises(ValueError):
        lvictl.QpSolver(5, 2, r=1, method="network")


def test_infeasible_qp_reports_infeasible():
    W, b = np.eye(2), np.zeros(2)
    r = lvictl.solve_qp(W, b, np.array([[1.0, 1.0]]), np.array([5.0]), -np.ones(2), np.ones(2))
    assert r.status == "infeasible"
    assert np.all(np.isfinite(r.x)) and np.all(np.abs(r.x) <= 1 + 1e-12)


def test_infinite_bounds_and_no_task_rows():
    W = np.diag([2.0, 4.0])
    b = np.array([-2.0, 4.0])
    r = lvictl.solve_qp(W, b, np.zeros((0, 2)), np.zeros(0), np.array([-np.inf, 0.0]), np.array([np.inf, np.inf]))
    assert r.status == "solved" and np.allclose(r.x, [1.0, 0.0])


GOOD = (np.eye(3), np.zeros(3), np.ones((1, 3)), np.ones(1), -np.ones(3), np.ones(3))


def replace(i, v):
    args = list(GOOD)
    args[i] = v
    return args


@pytest.mark.parametrize("args, kwargs, message", [
    (replace(0, np.eye(4)), {}, "W: expected shape (3, 3), got (4, 4)"),
    (replace(2, np.ones((1, 4))), {}, "J: expected shape (1, 3), got (1, 4)"),
    (replace(4, -np.ones(2)), {}, "lower: expected shape (3,), got (2,)"),
    (replace(1, np.array([0, np.nan, 0])), {}, "b[1] is not finite"),
    (replace(0, np.array([[1, 2, 0], [0, 1, 0], [0, 0, 1.0]])), {}, "W is not symmetric"),
    (replace(0, -np.eye(3)), {}, "W is not positive semidefinite"),
    (replace(5, np.array([1, np.nan, 1])), {}, "upper[1] is nan"),
    (list(GOOD), {"method": "simplex"}, 'method: unknown "simplex" (expected \"active_set\", \"projection\" or \"network\")'),
    (list(GOOD), {"A": np.ones((1, 3))}, "inequality rows need all of A, a_lower, a_upper"),
])
def test_bad_input_raises_value_error(args, kwargs, message):
    with pytest.raises(ValueError) as e:
        lvictl.solve_qp(*args, **kwargs)
    assert message in str(e.value)
    assert lvictl.solve_qp(*GOOD).status == "solved"


def _layouts(a):
    """The same values as a C-ordered array, a Fortran-ordered one and a strided view."""
    wide = np.zeros(a.shape[:-1] + (2 * a.shape[-1],))
    wide[..., ::2] = a
    return [np.ascontiguousarray(a), np.asfortranarray(a), wide[..., ::2]]


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_every_non_finite_value_is_named(bad):
    """NaN, +inf or -inf anywhere in W, b, J, d or A (any memory layout) is a ValueError naming
    the argument and the first bad entry in row-major order; in the bounds NaN, a lower +inf and
    an upper -inf are (by name and index) and the other infinities mean no bound. When several
    arguments are bad, the first in the order W, b, J, d, A, bounds is named. The oracle: the
    position where the value was put."""
    n, m, r = 3, 2, 2
    good = dict(W=np.diag([2.0, 1.0, 3.0]), b=np.ones(n), J=np.ones((m, n)) * [[1], [2]] + np.eye(m, n),
                d=np.ones(m), lower=-np.ones(n), upper=np.ones(n), A=np.eye(r, n), a_lower=-np.ones(r),
                a_upper=np.ones(r))
    calls = [lambda **k: lvictl.solve_qp(**k), lambda **k: lvictl.QpSolver(n, m, r).solve(**k)]
    for name in ("W", "b", "J", "d", "A"):
        for index in np.ndindex(good[name].shape):
            for value in _layouts(good[name]):
                value = value.copy() if value.base is None else value
                value[index] = bad
                if name == "W" and len(index) == 2:  # keep W symmetric: the symmetric entry too
                    value[index[::-1]] = bad
                first = min(index, index[::-1]) if name == "W" else index
                want = name + "".join(f"[{i}]" for i in first) + " is not finite"
                for call in calls:
                    for other in ({}, {"upper": np.array([1.0, np.nan, 1.0])}):  # alone, or first
                        with pytest.raises(ValueError) as e:
                            call(**{**good, name: value, **other})
                        assert str(e.value) == want, (name, index, other)
    for name, index_bad in (("lower", (np.nan, np.inf)), ("upper", (np.nan, -np.inf)),
                            ("a_lower", (np.nan, np.inf)), ("a_upper", (np.nan, -np.inf))):
        size = good[name].shape[0]
        for i in range(size):
            v = good[name].copy()
            v[i] = bad
            for call in calls:
                if any(bad == x or (np.isnan(bad) and np.isnan(x)) for x in index_bad):
                    with pytest.raises(ValueError) as e:
                        call(**{**good, name: v})
                    assert str(e.value) == f"{name}[{i}] is {'nan' if np.isnan(bad) else ('+inf' if bad > 0 else '-inf')}"
                else:  # no bound there: accepted
                    assert call(**{**good, name: v}).x.shape == (n,)


def test_symmetry_tolerance_scales_with_w():
    """W is symmetric when |W[i][j] - W[j][i]| <= 1e-12 max(1, max |W|) (lvi_qp's rule): a W of
    entries about 1e6 may differ by 5e-7 between its triangles and not by 2e-5, whatever its
    memory layout; a W of entries about 1 by neither."""
    for big, ok in ((1e6, True), (1e6, False), (1.0, False)):
        W = big * np.array([[3.0, 1.0, 0.0], [1.0, 2.0, 0.5], [0.0, 0.5, 4.0]])
        W[1, 2] += 5e-7 if ok else 2e-5
        tol = 1e-12 * max(1.0, np.abs(W).max())  # the oracle
        assert (abs(W[1, 2] - W[2, 1]) <= tol) == ok
        for w in _layouts(W):
            args = (w, np.zeros(3), np.ones((1, 3)), np.ones(1), -np.ones(3), np.ones(3))
            for call in (lvictl.solve_qp, lvictl.QpSolver(3, 1).solve):
                if ok:
                    assert call(*args).status == "solved"
                else:
                    with pytest.raises(ValueError, match=r"W is not symmetric: W\[1\]\[2\] != W\[2\]\[1\]"):
                        call(*args)


def test_bad_settings():
    with pytest.raises(ValueError, match='unknown setting "tol"'):
        lvictl.QpSolver(3, 1, tol=1e-6)
    with pytest.raises(ValueError, match="max_iterations"):
        lvictl.QpSolver(3, 1, max_iterations=0)
    with pytest.raises(ValueError, match="expected 1 <= n"):
        lvictl.QpSolver(0, 1)
    s = lvictl.QpSolver(3, 1, r=1)
    with pytest.raises(ValueError, match="pass A, a_lower, a_upper"):
        s.solve(*GOOD)


@pytest.mark.parametrize("scheme", lvictl.SCHEMES)
def test_scheme_qp_is_the_papers_qp(scheme):
    """W, b and J of every scheme as the paper defines them (qp/schemes.h), from lvictl.Model's
    H, c + g and Jacobian at the same state (self-motion damping off, so b is the paper's)."""
    sc = lvictl.Scenario("paper")
    sc.gains.self_motion_damping = 0.0
    m = lvictl.Model(sc.urdf)
    q = np.asarray(sc.q0) + 0.05
    qd = np.full(m.nq, 0.1)
    P = lvictl.scheme_qp(sc, scheme, q, qd, 1.0)
    H, cg = m.mass_matrix(q), m.bias(q, qd)
    W, b = {"mtn": (H @ H, H @ cg), "iwt": (H, cg), "man": (np.eye(6), np.zeros(6)),
            "mke": (H, np.zeros(6)), "mvn": (np.eye(6), np.zeros(6)),
            "conventional_mtn": (H @ H, H @ cg), "pinv_man": (np.eye(6), np.zeros(6)),
            "pinv_mvn": (np.eye(6), np.zeros(6))}[scheme]
    assert np.allclose(P["W"], W, rtol=1e-12, atol=1e-12)
    assert np.allclose(P["b"], b, rtol=1e-12, atol=1e-12)
    assert np.allclose(P["J"], m.jacobian(q, sc.frame), atol=1e-14)
    assert P["d"].shape == (3,) and P["A"].shape == (0, 6)
    if scheme in lvictl.QP_SCHEMES:
        assert np.all(P["lower"] <= P["upper"])


def test_scheme_qp_bad_input():
    sc = lvictl.Scenario("paper")
    with pytest.raises(ValueError, match="scheme"):
        lvictl.scheme_qp(sc, "fastest", np.zeros(6), np.zeros(6), 0.0)
    with pytest.raises(ValueError, match=r"q: expected shape \(6,\)"):
        lvictl.scheme_qp(sc, "mtn", np.zeros(5), np.zeros(6), 0.0)
    with pytest.raises(ValueError, match="is nan"):
        lvictl.scheme_qp(sc, "mtn", np.zeros(6), np.full(6, np.nan), 0.0)


def test_solve_qp_is_a_cold_solve_every_call():
    """solve_qp reuses a solver per size and method (no construction per call): each answer is
    bit for bit that of a new QpSolver, whatever was solved before (other sizes and methods in
    between, more sizes than it keeps, a sequence of nearby QPs that a warm start would change)."""
    base = random_qp(5, 2)
    seq = [(base[0], base[1] + 0.05 * k) + tuple(base[2:]) for k in range(6)]
    others = [random_qp(n, 1) for n in range(1, 21)]
    for method in ("active_set", "network"):
        for k, qp in enumerate(seq):
            got = lvictl.solve_qp(*qp, method=method)
            want = lvictl.QpSolver(5, 2, method=method).solve(*qp)
            assert np.array_equal(got.x, want.x) and np.array_equal(got.y, want.y), (method, k)
            assert (got.status, got.iterations) == (want.status, want.iterations), (method, k)
            if k == 2:
                for o in others:  # 20 other sizes in between
                    assert lvictl.solve_qp(*o, method=method).x.shape == (len(o[1]),)
    # The results are the caller's: a later call does not overwrite an earlier result's arrays.
    r1 = lvictl.solve_qp(*seq[0])
    x1 = r1.x.copy()
    lvictl.solve_qp(*seq[5])
    assert np.array_equal(r1.x, x1)


@pytest.mark.parametrize("W, ok", [
    (np.diag([3.0, 2.0, 1.0]), True),                    # definite: the LDL' path
    (np.diag([1.0, 0.0, 1.0]), True),                    # semidefinite: LDL' fails, eigenvalues accept
    (np.diag([1.0, -1e-14, 1.0]), True),                 # within lvi_qp's -1e-12 |W|
    (np.diag([1.0, -1e-9, 1.0]), False),                 # beyond it
    (np.array([[1.0, 2.0, 0], [2.0, 1.0, 0], [0, 0, 1.0]]), False),  # indefinite, positive diagonal
])
def test_convexity_check_is_lvi_qps(W, ok):
    args = (W, np.zeros(3), np.ones((1, 3)), np.ones(1), -np.ones(3), np.ones(3))
    # The oracle: lvi_qp's rule on NumPy's eigenvalues.
    assert (np.linalg.eigvalsh(W)[0] >= -1e-12 * max(1.0, np.abs(W).max())) == ok
    if ok:  # passed to the solver (whatever it then makes of it)
        assert lvictl.solve_qp(*args).x.shape == (3,)
        assert lvictl.QpSolver(3, 1).solve(*args).x.shape == (3,)
    else:
        with pytest.raises(ValueError, match="W is not positive semidefinite"):
            lvictl.solve_qp(*args)
        with pytest.raises(ValueError, match="W is not positive semidefinite"):
            lvictl.QpSolver(3, 1).solve(*args)



def test_convexity_is_checked_again_for_every_new_w():
    """A reused solver skips the convexity check only for a W bit for bit the last one it found
    convex: a W that differs in one entry (the last one, the first one or one off the diagonal)
    is checked again, and judged by lvi_qp's eigenvalue rule (the oracle, NumPy's eigvalsh)."""
    def rule(W):
        return np.linalg.eigvalsh(W)[0] >= -1e-12 * max(1.0, np.abs(W).max())

    near = np.diag([1.0, 1.0, 0.0])  # semidefinite: accepted by the eigenvalues
    sequence = [np.diag([2.0, 1.0, 1.0]), near, near.copy(), np.diag([1.0, 1.0, -1e-9]),
                near, np.diag([-1e-9, 1.0, 0.0]), np.diag([2.0, 1.0, 1.0]),
                np.array([[2.0, 0, 2.0], [0, 1.0, 0], [2.0, 0, 1.0]]), np.diag([2.0, 1.0, 1.0])]
    assert [rule(W) for W in sequence] == [True, True, True, False, True, False, True, False, True]
    s = lvictl.QpSolver(3, 1)
    for calls in (s.solve, lvictl.solve_qp):
        for W in sequence:
            args = (W, np.zeros(3), np.ones((1, 3)), np.ones(1), -np.ones(3), np.ones(3))
            if rule(W):
                assert calls(*args).x.shape == (3,)
            else:
                with pytest.raises(ValueError, match="W is not positive semidefinite"):
                    calls(*args)

def _qp_with_rows():
    return random_qp(4, 1, r=2, tight=True)


def test_keyword_calls_match_positional_ones():
    """solve_qp and QpSolver.solve parse their arguments by hand (vectorcall): every parameter
    by keyword, in any order, under a name made at run time (not interned), gives bit for bit the
    positional call's answer, which matches the enumeration reference."""
    qp = _qp_with_rows()
    names = list(inspect.signature(lvictl.solve_qp).parameters)
    assert names == ["W", "b", "J", "d", "lower", "upper", "A", "a_lower", "a_upper", "method"]
    pos = lvictl.solve_qp(*qp, "active_set")
    assert np.allclose(pos.x, reference(*qp), atol=1e-7)
    kw = {"".join(list(k)): v for k, v in reversed(list(zip(names, qp)))}  # built at run time
    for got in (lvictl.solve_qp(**kw, method="active_set"), lvictl.solve_qp(*qp[:3], **{k: kw[k] for k in names[3:9]})):
        assert np.array_equal(got.x, pos.x) and np.array_equal(got.lam, pos.lam) and got.status == pos.status
    s_pos, s_kw = lvictl.QpSolver(4, 1, r=2), lvictl.QpSolver(4, 1, r=2)
    a, b = s_pos.solve(*qp), s_kw.solve(qp[0], qp[1], **{k: kw[k] for k in names[2:9]})
    assert np.array_equal(a.x, b.x) and np.array_equal(a.y, b.y) and np.array_equal(a.x, pos.x)
    assert list(inspect.signature(lvictl.QpSolver.solve).parameters) == ["self"] + names[:9]
    # None for the optional rows is "not given" (a solver without rows), as the defaults say.
    plain = random_qp(3, 1)
    assert np.array_equal(lvictl.solve_qp(*plain, None, None, None).x, lvictl.solve_qp(*plain).x)


@pytest.mark.parametrize("call, message", [
    (lambda: lvictl.solve_qp(*GOOD, None, None, None, "active_set", 1), "takes at most 10 positional arguments (11 given)"),
    (lambda: lvictl.solve_qp(*GOOD, tol=1), "unexpected keyword argument 'tol'"),
    (lambda: lvictl.solve_qp(*GOOD, W=GOOD[0]), "multiple values for argument 'W'"),
    (lambda: lvictl.solve_qp(*GOOD[:5]), "missing required argument 'upper' (pos 6)"),
    (lambda: lvictl.solve_qp(*GOOD[:5], [1.0, 1.0, 1.0]), "upper: expected a float64 array"),
    (lambda: lvictl.solve_qp(None, *GOOD[1:]), "W: expected a float64 array"),
    (lambda: lvictl.solve_qp(*GOOD, method=3), "method: expected a str, got int"),
    (lambda: lvictl.QpSolver(3, 1).solve(*GOOD, None, None, None, None), "takes at most 9 positional arguments (10 given)"),
    (lambda: lvictl.QpSolver(3, 1).solve(*GOOD, method="active_set"), "unexpected keyword argument 'method'"),
    (lambda: lvictl.QpSolver.__new__(lvictl.QpSolver).solve(*GOOD), "was not initialized"),
    (lambda: lvictl.QpSolver.solve(object(), *GOOD), "QpSolver"),
])
def test_bad_calls_raise_type_error(call, message):
    with pytest.raises(TypeError) as e:
        call()
    assert message in str(e.value) and "\n" not in str(e.value)
    assert lvictl.solve_qp(*GOOD).status == "solved"


def test_stub_signatures_are_the_functions():
    """The .pyi's typed signatures of the two hand-bound calls (python/stubs.pat) name the
    parameters and defaults the functions themselves take."""
    pyi = open(os.path.join(os.path.dirname(lvictl._lvictl.__file__), "_lvictl.pyi")).read()
    for fn, name in ((lvictl.QpSolver.solve, "solve"), (lvictl.solve_qp, "solve_qp")):
        line = re.search(rf"^\s*def {name}\((.*)\) -> QpResult:$", pyi, re.M)
        assert line, name
        stub = [(p.split(":")[0].strip(), p.split("=")[1].strip() if "=" in p else None)
                for p in line.group(1).split(", ")]
        real = [(p.name, None if p.default is inspect.Parameter.empty else repr(p.default))
                for p in inspect.signature(fn).parameters.values()]
        assert stub == real, name
        assert fn.__doc__.split(".")[0] in pyi  # its docstring, copied by stubgen
