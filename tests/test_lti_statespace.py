"""railtune.lti.statespace / zpk: validation, selection, interconnection vs python-control, zpk realisation."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from railtune.errors import ParameterError
from railtune.lti import StateSpace, connect, feedback, parallel, series, zpk_freqresp, zpk_to_ss
from railtune.lti.freqresp import freqresp

W = np.array([0.0, 0.13, 0.9, 2.7, 11.0, 95.0])


def random_stable(rng, n, m=1, p=1, wlo=0.3, whi=30.0, zeta=(0.05, 0.9), feedthrough=True, **names):
    """A random stable (A, B, C, D) with poles placed by modal blocks and a mild similarity transform."""
    A = np.zeros((n, n))
    k = 0
    while k < n:
        w = np.exp(rng.uniform(np.log(wlo), np.log(whi)))
        if k + 1 < n and rng.random() < 0.7:
            z = rng.uniform(*zeta)
            sg, wd = -z * w, w * np.sqrt(1 - z * z)
            A[k:k + 2, k:k + 2] = [[sg, wd], [-wd, sg]]
            k += 2
        else:
            A[k, k] = -w
            k += 1
    Q1, _ = np.linalg.qr(rng.standard_normal((n, n)))
    Q2, _ = np.linalg.qr(rng.standard_normal((n, n)))
    T = Q1 @ np.diag(np.exp(rng.uniform(-0.7, 0.7, n))) @ Q2          # cond(T) <= e^1.4 ≈ 4
    A = T @ A @ np.linalg.inv(T)
    B = rng.standard_normal((n, m))
    C = rng.standard_normal((p, n))
    D = rng.standard_normal((p, m)) if feedthrough else np.zeros((p, m))
    return StateSpace(A, B, C, D, **names)


def fr(sys, w=W):
    return freqresp(sys.A, sys.B, sys.C, sys.D, w)


def ct_fr(csys, w=W):
    """python-control's own evaluation, shape (len(w), p, m)."""
    resp = np.asarray(csys(1j * np.asarray(w)))
    if resp.ndim == 1:
        return resp[:, None, None]
    return np.moveaxis(resp.reshape(csys.noutputs, csys.ninputs, len(w)), -1, 0)


def same_poles(a, b, rtol=1e-7):
    a, b = np.sort_complex(np.asarray(a)), np.sort_complex(np.asarray(b))
    assert a.shape == b.shape
    # match greedily (sort_complex can interleave near-equal real parts differently)
    b = list(b)
    for x in a:
        j = int(np.argmin([abs(x - y) for y in b]))
        assert abs(x - b[j]) <= rtol * max(1.0, abs(x)), (x, b[j])
        b.pop(j)


# ---------------------------------------------------------------------------------------------- validation
class TestValidation:
    def test_defaults_and_copies(self):
        A = np.array([[-1.0, 0.0], [1.0, -2.0]])
        s = StateSpace(A, [[1.0], [0.0]], [[0.0, 1.0]], 0.0)
        assert s.inputs == ("u[0]",) and s.outputs == ("y[0]",) and s.states == ("x[0]", "x[1]")
        assert A.flags.writeable, "the caller's array must not be frozen"
        A[0, 0] = 5.0
        assert s.A[0, 0] == -1.0, "the system must own a copy"
        with pytest.raises(ValueError):
            s.A[0, 0] = 3.0

    def test_vectors_accepted_for_siso(self):
        s = StateSpace(-np.eye(3), np.ones(3), np.arange(3.0), [[0.5]])
        assert s.B.shape == (3, 1) and s.C.shape == (1, 3)

    @pytest.mark.parametrize("bad, name", [
        (dict(A=np.ones((2, 3))), "A"),
        (dict(B=np.ones((1, 2))), "B"),                 # transposed B: same size, must not be reshaped
        (dict(B=np.ones((2, 2))), "B"),
        (dict(C=np.ones((2, 1))), "C"),
        (dict(D=np.ones((1, 2))), "B"),                 # D says 2 inputs, B has 1
        (dict(A=np.array([[np.nan, 0], [0, -1]])), "A"),
        (dict(B=np.array([[np.inf], [0]])), "B"),
        (dict(D=np.array([[np.nan]])), "D"),
        (dict(C=np.array([[1j, 0]])), "C"),
    ])
    def test_bad_matrices(self, bad, name):
        kw = dict(A=-np.eye(2), B=np.ones((2, 1)), C=np.ones((1, 2)), D=np.zeros((1, 1)))
        kw.update(bad)
        with pytest.raises(ParameterError) as err:
            StateSpace(**kw)
        assert err.value.name == name
        assert "expected" in str(err.value)

    @pytest.mark.parametrize("kw", [dict(inputs=("a", "a")), dict(outputs=("y",)), dict(states=("s", "s")),
                                    dict(inputs=(1, 2))])
    def test_bad_names(self, kw):
        base = dict(A=-np.eye(2), B=np.ones((2, 2)), C=np.ones((1, 2)), D=np.zeros((1, 2)),
                    outputs=("y",))
        base.update(kw)
        if "outputs" in kw:
            base["C"] = np.ones((2, 2))
            base["D"] = np.zeros((2, 2))
        with pytest.raises(ParameterError):
            StateSpace(**base)

    def test_zero_state_and_gain(self):
        g = StateSpace.gain([[1.0, 2.0]], inputs=("a", "b"), outputs=("y",))
        assert g.nstates == 0 and g.ninputs == 2 and g.is_stable()
        np.testing.assert_array_equal(g.dcgain(), [[1.0, 2.0]])
        np.testing.assert_allclose(fr(g)[:, 0, 1], 2.0)


class TestSelectRenameOutputs:
    def setup_method(self):
        rng = np.random.default_rng(3)
        self.s = random_stable(rng, 4, 2, 3, inputs=("a", "b"), outputs=("p", "q", "r"))

    def test_select(self):
        sub = self.s.select(inputs="b", outputs=["r", "p"])
        assert sub.inputs == ("b",) and sub.outputs == ("r", "p")
        np.testing.assert_allclose(fr(sub)[:, :, 0], fr(self.s)[:, [2, 0], 1], rtol=1e-13)
        with pytest.raises(ParameterError, match="output='zz'"):
            self.s.select(outputs="zz")
        with pytest.raises(ParameterError):
            self.s.select(inputs=["a", "a"])

    def test_rename(self):
        r = self.s.rename(inputs={"a": "A1"}, outputs={"q": "Q"}, prefix="veh")
        assert r.inputs == ("A1", "b") and r.outputs == ("p", "Q", "r")
        assert all(x.startswith("veh.") for x in r.states)
        with pytest.raises(ParameterError, match="nope"):
            self.s.rename(inputs={"nope": "x"})
        with pytest.raises(ParameterError):
            self.s.rename(outputs={"p": "q"})         # creates a duplicate

    def test_with_outputs(self):
        Cx = np.arange(8.0).reshape(2, 4)
        Dx = np.array([[1.0, 0.0], [0.0, -1.0]])
        e = self.s.with_outputs(Cx, Dx, ["e1", "e2"])
        assert e.outputs[-2:] == ("e1", "e2")
        G = fr(e)
        ref = np.einsum("ij,wjk->wik", Cx, np.linalg.solve(1j * W[:, None, None] * np.eye(4) - self.s.A,
                                                            np.broadcast_to(self.s.B, (len(W), 4, 2)))) + Dx
        np.testing.assert_allclose(G[:, 3:, :], ref, rtol=1e-12, atol=1e-12)
        one = self.s.with_outputs(np.ones(4), None, "sum")
        assert one.outputs[-1] == "sum" and np.all(one.D[-1] == 0)
        with pytest.raises(ParameterError):
            self.s.with_outputs(np.ones((4, 2)), Dx, ["e1", "e2"])   # transposed

    def test_control_round_trip_and_dcgain(self):
        c = self.s.to_control()
        assert list(c.input_labels) == ["a", "b"] and list(c.output_labels) == ["p", "q", "r"]
        np.testing.assert_allclose(ct_fr(c), fr(self.s), rtol=1e-12)
        back = StateSpace.from_control(c)
        for m in "ABCD":
            np.testing.assert_array_equal(getattr(back, m), getattr(self.s, m))
        assert back.inputs == self.s.inputs and back.states == self.s.states
        np.testing.assert_allclose(self.s.dcgain(), ct.dcgain(c), rtol=1e-10)
        tf = StateSpace.from_control(ct.tf([2.0, 1.0], [1.0, 3.0, 2.0]))
        np.testing.assert_allclose(tf.dcgain(), [[0.5]], rtol=1e-12)
        with pytest.raises(ParameterError):
            StateSpace.from_control(ct.tf([1.0], [1.0, 0.5], dt=0.1))

    def test_dcgain_singular(self):
        s = StateSpace([[0.0, 1.0], [0.0, -1.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])
        with pytest.raises(ParameterError):
            s.dcgain()


# ---------------------------------------------------------------------------------------------- interconnection
def _fd_connect(systems, inputs, outputs, connections, w=W):
    """Independent frequency-domain interconnection: y = G (M y + R r) solved at every frequency,
    with each subsystem's response evaluated by python-control."""
    in_names = [n for s in systems for n in s.inputs]
    out_names = [n for s in systems for n in s.outputs]
    uniq = list(dict.fromkeys(in_names))
    E = np.zeros((len(in_names), len(uniq)))
    for i, n in enumerate(in_names):
        E[i, uniq.index(n)] = 1
    M = np.zeros((len(uniq), len(out_names)))
    for tgt, src in connections.items():
        for g, nm in ([(1.0, src)] if isinstance(src, str) else src):
            M[uniq.index(tgt), out_names.index(nm)] += g
    R = np.zeros((len(uniq), len(inputs)))
    for j, n in enumerate(inputs):
        R[uniq.index(n), j] = 1
    out = []
    for wk in w:
        G = np.zeros((len(out_names), len(in_names)), complex)
        r = c = 0
        for s in systems:
            G[r:r + s.noutputs, c:c + s.ninputs] = ct_fr(s.to_control(), [wk])[0]
            r += s.noutputs
            c += s.ninputs
        Y = np.linalg.solve(np.eye(len(out_names)) - G @ E @ M, G @ E @ R)
        out.append(Y[[out_names.index(o) for o in outputs]])
    return np.array(out)


@pytest.mark.parametrize("seed", range(6))
def test_connect_random_vs_interconnect(seed):
    """Summing junctions, a shared input name and external + internal drive, vs ct.interconnect."""
    rng = np.random.default_rng(seed)
    P = random_stable(rng, 4, 2, 2, inputs=("u", "d"), outputs=("y", "z"), states=tuple("abcd"))
    K = random_stable(rng, 2, 1, 1, feedthrough=False, inputs=("e",), outputs=("uc",))
    F = random_stable(rng, 1, 1, 1, inputs=("d",), outputs=("f",), states=("a",))   # shares input d
    conns = {"u": "uc", "e": [(-1.0, "y"), (0.5, "z"), "f"]}
    ours = connect([P, K, F], inputs=["d", "e"], outputs=["y", "z", "uc", "f"], connections=conns)
    assert len(set(ours.states)) == 7
    cP = ct.ss(P.A, P.B, P.C, P.D, inputs=["u", "d"], outputs=["y", "z"], name="P")
    cK = ct.ss(K.A, K.B, K.C, K.D, inputs=["e"], outputs=["uc"], name="K")
    cF = ct.ss(F.A, F.B, F.C, F.D, inputs=["d"], outputs=["f"], name="F")
    ref = ct.interconnect([cP, cK, cF], connections=[["P.u", "K.uc"], ["K.e", "-P.y", ("P", "z", 0.5), "F.f"]],
                          inplist=[["P.d", "F.d"], "K.e"], outlist=["P.y", "P.z", "K.uc", "F.f"])
    np.testing.assert_allclose(fr(ours), ct_fr(ref), rtol=1e-9, atol=1e-10)
    same_poles(ours.poles(), ref.poles())


@pytest.mark.parametrize("seed", range(6))
def test_connect_algebraic_loop(seed):
    """Feedthrough in every block (an algebraic loop) vs an independent frequency-domain solve."""
    rng = np.random.default_rng(100 + seed)
    P = random_stable(rng, 3, 2, 2, inputs=("u", "w"), outputs=("y", "v"))
    K = random_stable(rng, 2, 1, 1, inputs=("e",), outputs=("uc",))
    K = StateSpace(K.A, K.B, K.C, 0.4 * K.D / max(abs(K.D[0, 0]), 1.0), K.inputs, K.outputs)
    conns = {"u": [(1.0, "uc")], "e": [(-0.7, "y"), (0.2, "v")]}
    ours = connect([P, K], inputs=["w", "e"], outputs=["y", "uc", "v"], connections=conns)
    ref = _fd_connect([P, K], ["w", "e"], ["y", "uc", "v"], conns)
    np.testing.assert_allclose(fr(ours), ref, rtol=1e-9, atol=1e-10)


def test_connect_errors():
    rng = np.random.default_rng(7)
    P = random_stable(rng, 2, 1, 1, inputs=("u",), outputs=("y",))
    K = StateSpace.gain(-1.0, inputs=("y_in",), outputs=("u_out",))
    with pytest.raises(ParameterError, match="yy"):
        connect([P, K], ["u"], ["y"], {"y_in": "yy"})
    with pytest.raises(ParameterError, match="nope"):
        connect([P, K], ["u"], ["y"], {"nope": "y"})
    with pytest.raises(ParameterError, match="r"):
        connect([P, K], ["r"], ["y"], {})
    with pytest.raises(ParameterError, match="u_out2"):
        connect([P, K], ["u"], ["u_out2"], {})
    with pytest.raises(ParameterError):
        connect([P, P.rename(inputs={"u": "u2"})], ["u"], ["y"])          # duplicate output names
    # ill-posed loop: y = u + e, u = -y  (1 + 1 = ... I − D M singular)
    G = StateSpace.gain(1.0, inputs=("a",), outputs=("b",))
    with pytest.raises(ParameterError, match="algebraic loop"):
        connect([G], ["a"], ["b"], {"a": "b"})


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("sign", [-1.0, 1.0])
def test_feedback_series_parallel(seed, sign):
    rng = np.random.default_rng(200 + seed)
    P = random_stable(rng, 3, 2, 2)
    K = random_stable(rng, 2, 2, 2)
    K = StateSpace(K.A, K.B, K.C, 0.3 * K.D / max(np.linalg.norm(K.D, 2), 1.0))
    ours = feedback(P, K, sign=sign)
    ref = ct.feedback(P.to_control(), K.to_control(), sign=sign)
    np.testing.assert_allclose(fr(ours), ct_fr(ref), rtol=1e-9, atol=1e-10)
    same_poles(ours.poles(), ref.poles(), rtol=1e-6)
    assert ours.inputs == P.inputs and ours.outputs == P.outputs
    s = series(P, K)
    np.testing.assert_allclose(fr(s), ct_fr(ct.series(P.to_control(), K.to_control())), rtol=1e-10, atol=1e-12)
    q = parallel(P, K)
    np.testing.assert_allclose(fr(q), ct_fr(ct.parallel(P.to_control(), K.to_control())), rtol=1e-10, atol=1e-12)
    with pytest.raises(ParameterError):
        parallel(P, random_stable(rng, 2, 1, 2))
    with pytest.raises(ParameterError):
        series(P, random_stable(rng, 2, 1, 1))
    with pytest.raises(ParameterError):
        feedback(P, random_stable(rng, 2, 1, 2))


# ---------------------------------------------------------------------------------------------- zpk
def _conj_pairs(rng, k, wlo, whi, lhp=True):
    w = np.exp(rng.uniform(np.log(wlo), np.log(whi), k))
    z = rng.uniform(0.02, 0.95, k)
    r = (-z * w if lhp else rng.choice([-1, 1], k) * z * w) + 1j * w * np.sqrt(1 - z * z)
    return np.concatenate([r, r.conj()])


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31), npair=st.integers(0, 3), nreal=st.integers(0, 3),
       zpair=st.integers(0, 2), zreal=st.integers(0, 3))
def test_zpk_random_vs_control(seed, npair, nreal, zpair, zreal):
    rng = np.random.default_rng(seed)
    poles = np.concatenate([_conj_pairs(rng, npair, 0.1, 100.0), -np.exp(rng.uniform(-2, 4, nreal))])
    zpair = min(zpair, len(poles) // 2)
    zreal = min(zreal, len(poles) - 2 * zpair)
    zeros = np.concatenate([_conj_pairs(rng, zpair, 0.1, 100.0, lhp=False), rng.uniform(-50, 50, zreal)])
    k = float(rng.uniform(-20, 20)) or 1.0
    s = StateSpace.from_zpk(zeros, poles, k, input="r", output="q")
    assert s.inputs == ("r",) and s.outputs == ("q",) and s.nstates == len(poles)
    w = np.logspace(-2.5, 3, 25)
    ref = ct.zpk(zeros, poles, k)(1j * w) if len(poles) else np.full(len(w), k, complex)
    np.testing.assert_allclose(fr(s, w)[:, 0, 0], ref, rtol=1e-9, atol=1e-12 * abs(k))
    np.testing.assert_allclose(zpk_freqresp(zeros, poles, k, 1j * w), ref, rtol=1e-12)
    if len(poles):
        same_poles(s.poles(), poles, rtol=1e-8)


def test_zpk_high_order_oustaloup():
    """21 pole/zero pairs spread over 6 decades: the cascade stays accurate; poles are exact."""
    N, wl, wh = 21, 1e-3, 1e3
    k = np.arange(N)
    zeros = -wl * (wh / wl) ** ((k + 0.25) / N)
    poles = -wl * (wh / wl) ** ((k + 0.75) / N)
    w = np.logspace(-4, 4, 300)
    ref = zpk_freqresp(zeros, poles, 1.0, 1j * w)
    A, B, C, D = zpk_to_ss(zeros, poles, 1.0)
    assert np.all(np.isfinite(A)) and np.max(np.abs(A)) < 1e4
    G = freqresp(A, B, C, D, w)[:, 0, 0]
    assert np.max(np.abs(G - ref) / np.abs(ref)) < 1e-8
    np.testing.assert_allclose(np.sort(np.linalg.eigvals(A).real), np.sort(poles), rtol=1e-10)
    # complex resonances spread over 6 decades, with non-minimum-phase zeros
    rng = np.random.default_rng(11)
    wn = np.logspace(-3, 3, 21)
    zp, zz = rng.uniform(0.02, 0.7, 21), rng.uniform(0.02, 0.7, 21) * rng.choice([-1, 1], 21)
    pc = np.concatenate([(-zp + 1j * np.sqrt(1 - zp**2)) * wn, (-zp - 1j * np.sqrt(1 - zp**2)) * wn])
    wz = wn * 10 ** rng.uniform(-0.15, 0.15, 21)
    zc = np.concatenate([(-zz + 1j * np.sqrt(1 - zz**2)) * wz, (-zz - 1j * np.sqrt(1 - zz**2)) * wz])
    A, B, C, D = zpk_to_ss(zc, pc, 3.0)
    ref = zpk_freqresp(zc, pc, 3.0, 1j * w)
    assert np.max(np.abs(freqresp(A, B, C, D, w)[:, 0, 0] - ref) / np.abs(ref)) < 1e-8


def test_zpk_cluster_beats_polynomial():
    """Clustered poles: a polynomial (companion) realisation loses its poles, the cascade does not."""
    poles = -1.0 - 0.05 * np.arange(15)
    zeros = -2.0 - 0.05 * np.arange(15)
    A, B, C, D = zpk_to_ss(zeros, poles, 1.0)
    poly_ss = ct.ss(ct.tf(np.poly(zeros).real, np.poly(poles).real))
    err_ours = np.max(np.abs(np.sort(np.linalg.eigvals(A).real) - np.sort(poles)))
    err_poly = np.max(np.abs(np.sort(np.linalg.eigvals(poly_ss.A).real) - np.sort(poles)))
    assert err_ours < 1e-12 < 1e-4 < err_poly


def test_zpk_errors_and_edge_cases():
    with pytest.raises(ParameterError, match="zeros"):
        zpk_to_ss([-1.0, -2.0], [-3.0], 1.0)                  # improper
    with pytest.raises(ParameterError):
        zpk_to_ss([], [-1 + 1j, -2 - 1j], 1.0)                # not conjugate pairs
    with pytest.raises(ParameterError):
        zpk_to_ss([], [-1 + 1j], 1.0)
    with pytest.raises(ParameterError):
        zpk_to_ss([], [-1.0], np.inf)
    A, B, C, D = zpk_to_ss([], [], 2.5)
    assert A.shape == (0, 0) and D[0, 0] == 2.5
    # integrator and differentiator (roots at the origin), zero gain
    s = StateSpace.from_zpk([0.0], [0.0, -1000.0], 5.0)
    w = np.array([0.5, 7.0, 3000.0])
    np.testing.assert_allclose(fr(s, w)[:, 0, 0], 5.0 * (1j * w) / ((1j * w) * (1j * w + 1000)), rtol=1e-12)
    s0 = StateSpace.from_zpk([-1.0], [-2.0, -3.0], 0.0)
    assert np.all(fr(s0, w) == 0)


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(-4.0, 3.0), min_size=1, max_size=9), st.floats(-3.0, 3.0), st.booleans())
def test_zpk_memoised_plan_is_the_fresh_realisation(log_poles, log_gain, sign):
    """The roots-only part of the cascade is memoised; a cold and a warm call give the same bits, each call's
    matrices are its own (writing one leaves the next untouched) and the shared sections are read-only."""
    from railtune.lti import zpk as zpk_mod

    poles = -(10.0 ** np.asarray(log_poles))
    zeros = 1.3 * poles[: len(poles) // 2]
    gain = (-1.0 if sign else 1.0) * 10.0 ** log_gain
    zpk_mod._cascade_plan_of.cache_clear()
    cold = zpk_to_ss(zeros, poles, gain)
    warm = zpk_to_ss(zeros, poles, gain)
    for a, b in zip(cold, warm):
        assert a.tobytes() == b.tobytes()
        assert a is not b
    cold[0][...] = 0.0
    assert zpk_to_ss(zeros, poles, gain)[0].tobytes() == warm[0].tobytes()
    blocks, _ = zpk_mod._cascade_plan(np.asarray(zeros, complex), np.asarray(poles, complex))
    assert all(not mat.flags.writeable for block in blocks for mat in block)
