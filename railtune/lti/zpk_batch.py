"""Stacks of zero-pole-gain systems with a common section layout, realised without per-point Python.

A design sweep over a fractional controller evaluates tens of thousands of rational approximants that
all share one *structure*: the same number of first- and second-order sections, each built from the same
formula with other numbers. :class:`SectionedZpkBatch` holds such a stack as arrays — per section, the
zeros (N, ≤ 2) and poles (N, 1 or 2) of every point — and gives

* :meth:`SectionedZpkBatch.evaluate` — G(s) factor by factor (zero/pole ratios, never polynomials);
* :meth:`SectionedZpkBatch.to_ss` — stacked (A, B, C, D) of the cascade, with the per-section
  realisations and gain scaling of :func:`railtune.lti.zpk.zpk_to_ss` (real modal form for a conjugate
  pole pair, scaled triangular form for two real poles, unit gain at each section's own frequency and the
  remaining gain spread evenly), computed for all points at once.

:class:`StackedZpkBatch` holds a stack whose layouts differ (systems realised one by one, then stacked).

A two-pole section holds per point either a conjugate pair or two real poles (checked); its zeros
likewise. The layout (which zero shares a section with which pole) is the caller's: the builders of
:mod:`railtune.controllers.fractional_skyhook` pair each Oustaloup zero with its neighbouring pole.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from railtune.errors import ParameterError

__all__ = ["Section", "SectionedZpkBatch", "StackedZpkBatch"]

#: Relative size of an imaginary part below which a root counts as real (as in railtune.lti.zpk).
REAL_TOL = 1e-9
#: Largest cancellation ratio Σ|r_i/(jω − p_i)|/|G(jω)| accepted for the parallel (partial fraction)
#: form: its rounding error is about ε times that ratio (≤ 2e-10 here); beyond it (near-repeated poles,
#: large residues of opposite sign) the point keeps the cascade.
PARALLEL_MAX_CANCELLATION = 1e6


def _is_real(r: np.ndarray) -> np.ndarray:
    return np.abs(r.imag) <= REAL_TOL * np.maximum(1.0, np.abs(r))


@dataclass(frozen=True)
class Section:
    """One section of every point: ``zeros`` (N, 0..2) and ``poles`` (N, 1..2), complex [rad/s]."""

    zeros: np.ndarray
    poles: np.ndarray

    def __post_init__(self) -> None:
        # roots given as a real-typed array are real: the per-slot realness checks below are skipped for them
        # (an approximant's first-order Oustaloup sections, ~60 of them for a single point, where these checks were
        # a tenth of a deflection evaluation)
        real_typed = {"zeros": not np.iscomplexobj(self.zeros), "poles": not np.iscomplexobj(self.poles)}
        z = np.asarray(self.zeros, complex)
        p = np.asarray(self.poles, complex)
        if p.ndim != 2 or p.shape[1] not in (1, 2):
            raise ParameterError("poles", p.shape, "an (N, 1) or (N, 2) array per section")
        if z.ndim != 2 or z.shape[0] != p.shape[0] or z.shape[1] > p.shape[1]:
            raise ParameterError("zeros", z.shape, f"an (N, k) array with N = {p.shape[0]}, k <= {p.shape[1]}")
        if not (np.all(np.isfinite(z)) and np.all(np.isfinite(p))):
            raise ParameterError("roots", "non-finite", "finite zeros and poles")
        for name, r in (("zeros", z), ("poles", p)):
            if real_typed[name]:
                continue
            if r.shape[1] == 1 and not np.all(_is_real(r[:, 0])):
                raise ParameterError(name, r[~_is_real(r[:, 0]), 0][:3], "a real root in a one-root slot")
            if r.shape[1] == 2:
                pair = np.abs(r[:, 0] - np.conj(r[:, 1])) <= 1e-6 * np.maximum(1.0, np.abs(r[:, 0]))
                ok = pair | (_is_real(r[:, 0]) & _is_real(r[:, 1]))
                if not np.all(ok):
                    raise ParameterError(name, r[~ok][:3], "a conjugate pair or two real roots per section")
        object.__setattr__(self, "zeros", z)
        object.__setattr__(self, "poles", p)

    @property
    def size(self) -> int:
        return self.poles.shape[0]


@dataclass(frozen=True)
class SectionedZpkBatch:
    """N systems gain · Π_sections Π(s − z)/Π(s − p) with one section layout."""

    gain: np.ndarray
    sections: tuple[Section, ...]

    def __post_init__(self) -> None:
        g = np.asarray(self.gain, float).ravel()
        if not np.all(np.isfinite(g)):
            raise ParameterError("gain", g[~np.isfinite(g)][:3], "finite real gains")
        if any(s.size != g.size for s in self.sections):
            raise ParameterError("sections", [s.size for s in self.sections], f"{g.size} points in every section")
        object.__setattr__(self, "gain", g)
        object.__setattr__(self, "sections", tuple(self.sections))

    @property
    def size(self) -> int:
        return self.gain.size

    @property
    def nstates(self) -> int:
        return sum(s.poles.shape[1] for s in self.sections)

    def zeros(self) -> np.ndarray:
        """All zeros, (N, nz)."""
        return np.concatenate([s.zeros for s in self.sections], axis=1) if self.sections else np.zeros((self.size, 0))

    def poles(self) -> np.ndarray:
        """All poles, (N, np)."""
        return np.concatenate([s.poles for s in self.sections], axis=1) if self.sections else np.zeros((self.size, 0))

    def take(self, idx: np.ndarray) -> SectionedZpkBatch:
        """The points ``idx``."""
        return SectionedZpkBatch(self.gain[idx], tuple(Section(s.zeros[idx], s.poles[idx]) for s in self.sections))

    def evaluate(self, s: np.ndarray, idx: np.ndarray | None = None) -> np.ndarray:
        """G(s) for points ``idx`` (default all) at complex ``s`` of shape (len(idx), M): section by section."""
        idx = np.arange(self.size) if idx is None else np.asarray(idx)
        s = np.asarray(s, complex)
        out = np.broadcast_to(self.gain[idx, None], s.shape).astype(complex)
        for sec in self.sections:
            out = out * _section_value(sec.zeros[idx], sec.poles[idx], s)
        return out

    def partial_fractions(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(poles (N, n), residues (N, n), D (N,)) of G(s) = D + Σ r_i/(s − p_i) (distinct poles).

        r_i = k Π_j (p_i − z_j) / Π_{l≠i} (p_i − p_l), summed as complex logarithms (no overflow for
        high orders over many decades).
        """
        z, p = self.zeros(), self.poles()
        if z.shape[1] > p.shape[1]:
            raise ParameterError("zeros", z.shape[1], f"at most {p.shape[1]} zeros (a proper system)")
        n = p.shape[1]
        with np.errstate(divide="ignore", invalid="ignore"):
            num = np.log(p[:, :, None] - z[:, None, :]).sum(axis=2)
            diff = p[:, :, None] - p[:, None, :]
            diff[:, np.arange(n), np.arange(n)] = 1.0
            den = np.log(diff).sum(axis=2)
        r = self.gain[:, None] * np.exp(num - den)
        D = self.gain if z.shape[1] == n else np.zeros(self.size)
        return p, r, D

    def min_pole_separation(self) -> np.ndarray:
        """min over pole pairs of |p_i − p_l| / max(|p_i|, |p_l|), per point (1 for a single pole)."""
        p = self.poles()
        n = p.shape[1]
        if n < 2:
            return np.ones(self.size)
        iu = np.triu_indices(n, 1)
        d = np.abs(p[:, iu[0]] - p[:, iu[1]])
        scale = np.maximum(np.abs(p[:, iu[0]]), np.abs(p[:, iu[1]]))
        with np.errstate(divide="ignore", invalid="ignore"):
            rel = np.where(scale > 0, d / scale, 0.0)
        return rel.min(axis=1)

    def to_ss(self, form: str = "cascade") -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Stacked realisation: A (N, n, n), B (N, n), C (N, n), D (N,).

        ``form="cascade"``: the sections in series (module docstring). ``form="parallel"``: the partial
        fraction (block-diagonal modal) form — scalar blocks for real poles, [[σ, ω], [−ω, σ]] for a
        conjugate pair, input and output scaled alike. Closed around a plant, the parallel form keeps the
        eigenvectors far better conditioned for high-order approximants (measured: tifCsky, 18 pairs per
        factor, closed-loop κ 5e5 cascade vs 2e2 parallel). Points whose partial fraction sum cancels (ratio
        Σ|r_i/(jω − p_i)|/|G(jω)| above :data:`PARALLEL_MAX_CANCELLATION` on a log grid over the poles:
        near-repeated poles, large residues of opposite sign) keep the cascade.
        """
        if form == "parallel":
            return self._to_ss_parallel()
        if form != "cascade":
            raise ParameterError("form", form, "'cascade' or 'parallel'")
        N, n = self.size, self.nstates
        A = np.zeros((N, n, n))
        B = np.zeros((N, n))
        C = np.zeros((N, n))
        D = np.ones(N)
        if not self.sections:
            return A, B, C, self.gain.copy()
        blocks = self._per_section(_section_ss_batch)
        log_h = np.stack(self._per_section(_log_gain_at_own_frequency))                 # (nsec, N)
        nsec = len(blocks)
        g = self.gain
        with np.errstate(divide="ignore"):
            log_c = (np.log(np.abs(g)) + log_h.sum(axis=0)) / nsec
        factors = np.where(g == 0.0, 0.0, np.exp(log_c[None, :] - log_h))
        factors[0] *= np.sign(g)
        k = 0
        for (a, b, c, d), f in zip(blocks, factors):
            ni = a.shape[-1]
            c = c * f[:, None]
            d = d * f
            # ẋ_i = a x_i + b (C_prev x + D_prev u); y = c x_i + d (C_prev x + D_prev u)
            A[:, k:k + ni, :k] = b[:, :, None] * C[:, None, :k]
            A[:, k:k + ni, k:k + ni] = a
            B[:, k:k + ni] = b * D[:, None]
            C[:, :k] = d[:, None] * C[:, :k]
            C[:, k:k + ni] = c
            D = d * D
            k += ni
        return A, B, C, D

    def _per_section(self, fn) -> list:
        """``fn(zeros, poles)`` — an array, or a tuple of arrays, with one row per point — for every section: the
        sections of one shape in one call on their rows stacked. ``fn`` works row by row, so the values are those of
        one call per section; a point's approximant has up to ~100 sections, whose per-call overhead was most of
        its realisation's cost."""
        N = self.size
        groups: dict[tuple[int, int], list[int]] = {}
        for i, sec in enumerate(self.sections):
            groups.setdefault((sec.zeros.shape[1], sec.poles.shape[1]), []).append(i)
        out: list = [None] * len(self.sections)
        for members in groups.values():
            res = fn(np.concatenate([self.sections[i].zeros for i in members]),
                     np.concatenate([self.sections[i].poles for i in members]))
            for j, i in enumerate(members):
                rows = slice(j * N, (j + 1) * N)
                out[i] = tuple(a[rows] for a in res) if isinstance(res, tuple) else res[rows]
        return out

    def _to_ss_parallel(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        A, B, C, D = self.to_ss("cascade")
        p, r, Dp = self.partial_fractions()
        # rounding error of Σ r_i/(jω − p_i) relative to |G| ≈ ε·Σ|r_i/(jω − p_i)|/|G|: checked on a log grid
        # spanning the poles; points where the sum cancels too much keep the cascade
        mag = np.abs(p)
        lo = np.log10(np.maximum(np.min(mag, axis=1), 1e-300))
        hi = np.log10(np.maximum(np.max(mag, axis=1), 1e-300))
        grid = 10.0 ** (lo[:, None] - 1.0 + (hi - lo + 2.0)[:, None] * np.linspace(0.0, 1.0, 49)[None, :])
        sj = 1j * grid
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            terms = np.abs(r[:, None, :] / (sj[:, :, None] - p[:, None, :])).sum(axis=2) + np.abs(Dp)[:, None]
            ratio = np.max(terms / np.abs(self.evaluate(sj)), axis=1)
        use = np.isfinite(ratio) & (ratio <= PARALLEL_MAX_CANCELLATION) & np.all(np.isfinite(r), axis=1)
        if not np.any(use):
            return A, B, C, D
        keep = np.nonzero(use)[0]
        sub = self.take(keep)
        p, r, Dp = p[keep], r[keep], Dp[keep]
        M, n = p.shape
        Ap = np.zeros((M, n, n))
        Bp = np.zeros((M, n))
        Cp = np.zeros((M, n))
        k = 0
        for sec in sub.sections:
            kp = sec.poles.shape[1]
            pr = p[:, k:k + kp]
            rr = r[:, k:k + kp]
            real = _is_real(pr[:, 0]) & (_is_real(pr[:, -1]) if kp == 2 else True)
            # real poles: one scalar block each, b = √|r|, c = r/b
            for j in range(kp):
                b = np.sqrt(np.abs(rr[:, j].real))
                b = np.where(b > 0, b, 1.0)
                Ap[:, k + j, k + j] = np.where(real, pr[:, j].real, Ap[:, k + j, k + j])
                Bp[:, k + j] = np.where(real, b, Bp[:, k + j])
                Cp[:, k + j] = np.where(real, rr[:, j].real / b, Cp[:, k + j])
            if kp == 2 and not np.all(real):
                # conjugate pair σ ± jω with residues ρ, ρ̄: (2 Re ρ (s − σ) − 2 Im ρ · ω)/den, ρ of the upper pole
                upper = np.where(pr[:, 0].imag >= 0, 0, 1)
                pu = pr[np.arange(M), upper]
                ru = rr[np.arange(M), upper]
                sg, om = pu.real, np.abs(pu.imag)
                c1, c2 = 2.0 * ru.real, 2.0 * ru.imag
                nc = np.maximum(np.abs(c1), np.abs(c2))
                b = np.where(nc > 0, np.sqrt(nc), 1.0)
                cx = ~real
                blk = np.array([[sg, om], [-om, sg]]).transpose(2, 0, 1)
                Ap[cx, k:k + 2, k:k + 2] = blk[cx]
                Bp[cx, k] = b[cx]
                Bp[cx, k + 1] = 0.0
                Cp[cx, k] = (c1 / b)[cx]
                Cp[cx, k + 1] = (c2 / b)[cx]
            k += kp
        idx = np.nonzero(use)[0]
        A[idx], B[idx], C[idx], D[idx] = Ap, Bp, Cp, Dp
        return A, B, C, D


class StackedZpkBatch:
    """N systems of any section layouts (each realised on its own by :func:`railtune.lti.zpk.zpk_to_ss` and
    stacked; zeros padded with NaN to the largest count): for stacks that :class:`SectionedZpkBatch` cannot
    hold, e.g. approximants built one by one (refined Oustaloup, tiCsky at n = 1). Same number of poles
    (states) in every system. ``zpks``: objects with ``zeros``, ``poles``, ``gain`` and ``to_ss()``."""

    def __init__(self, zpks: list) -> None:
        sss = [z.to_ss() for z in zpks]
        self._ss = (np.stack([s.A for s in sss]), np.stack([s.B[:, 0] for s in sss]),
                    np.stack([s.C[0] for s in sss]), np.array([s.D[0, 0] for s in sss]))
        nz = max(z.zeros.size for z in zpks)
        npl = zpks[0].poles.size
        self._zeros = np.full((len(zpks), nz), np.nan, complex)
        self._poles = np.stack([z.poles for z in zpks]).reshape(len(zpks), npl)
        self._gain = np.array([z.gain for z in zpks])
        for i, z in enumerate(zpks):
            self._zeros[i, : z.zeros.size] = z.zeros

    def to_ss(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        return self._ss

    def evaluate(self, s: np.ndarray, idx: np.ndarray) -> np.ndarray:
        """G(s) for points ``idx`` at complex ``s`` (len(idx), M), zero by zero and pole by pole."""
        out = np.broadcast_to(self._gain[idx, None], s.shape).astype(complex)
        nz, npl = self._zeros.shape[1], self._poles.shape[1]
        for j in range(max(nz, npl)):
            if j < nz:
                zj = self._zeros[idx, j][:, None]
                out = out * np.where(np.isnan(zj), 1.0, s - np.nan_to_num(zj))
            if j < npl:
                out = out / (s - self._poles[idx, j][:, None])
        return out


def _section_value(z: np.ndarray, p: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Π(s − z)/Π(s − p) of one section, z (N, kz), p (N, kp), s (N, M), pairing zero j with pole j."""
    out = np.ones(s.shape, complex)
    for j in range(p.shape[1]):
        if j < z.shape[1]:
            out = out * ((s - z[:, j, None]) / (s - p[:, j, None]))
        else:
            out = out / (s - p[:, j, None])
    return out


def _log_gain_at_own_frequency(zeros: np.ndarray, poles: np.ndarray) -> np.ndarray:
    """log |section(jω₀)| with ω₀ the geometric mean of the pole magnitudes (as zpk_to_ss), per row of a
    section's ``zeros`` (N, kz) and ``poles`` (N, kp)."""
    mag = np.abs(poles)
    with np.errstate(divide="ignore"):
        w0 = np.where(np.all(mag == 0, axis=1), 1.0, np.exp(np.mean(np.log(np.where(mag > 0, mag, 1.0)), axis=1)))
        h = np.abs(_section_value(zeros, poles, 1j * w0[:, None])[:, 0])
        bad = ~np.isfinite(h) | (h == 0.0)
        if np.any(bad):     # a root on the axis at ω₀: another point, as zpk_to_ss
            alt = np.abs(_section_value(zeros, poles, (1.37j + 0.1) * w0[:, None])[:, 0])
            h = np.where(bad, alt, h)
        return np.log(h)


def _section_ss_batch(z: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Stacked (a, b, c, d) of Π(s − z)/Π(s − p), the forms of railtune.lti.zpk._section_ss."""
    N, kp = p.shape
    kz = z.shape[1]
    if kp == 1:
        pr = p[:, 0].real
        if kz == 1:
            r = pr - z[:, 0].real            # (s − z)/(s − p) = 1 + (p − z)/(s − p)
            d = np.ones(N)
        else:
            r = np.ones(N)
            d = np.zeros(N)
        b = np.where(r != 0.0, np.sqrt(np.abs(r)), 1.0)
        return pr[:, None, None], b[:, None], (r / b)[:, None], d
    den1 = -(p[:, 0] + p[:, 1]).real          # s² + den1 s + den0
    den0 = (p[:, 0] * p[:, 1]).real
    if kz == 2:
        d = np.ones(N)
        num1 = -(z[:, 0] + z[:, 1]).real
        num0 = (z[:, 0] * z[:, 1]).real
    elif kz == 1:
        d = np.zeros(N)
        num1 = np.ones(N)
        num0 = -z[:, 0].real
    else:
        d = np.zeros(N)
        num1 = np.zeros(N)
        num0 = np.ones(N)
    r1, r0 = num1 - d * den1, num0 - d * den0
    cplx = ~(_is_real(p[:, 0]) & _is_real(p[:, 1]))
    a = np.zeros((N, 2, 2))
    c = np.zeros((N, 2))
    c[:, 0] = r1
    # conjugate pair σ ± jω: [[σ, ω], [−ω, σ]], c2 = −(r0 + c1 σ)/ω
    up = np.where(p[:, 0].imag >= 0, p[:, 0], p[:, 1])
    sg, om = up.real, np.abs(up.imag)
    # two real poles p1, p2: [[p1, 0], [g, p2]], g = max(|p1|, |p2|) (or 1), c2 = (r0 + r1 p2)/g
    p1, p2 = p[:, 0].real, p[:, 1].real
    g = np.maximum(np.abs(p1), np.abs(p2))
    g = np.where(g > 0, g, 1.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        c[:, 1] = np.where(cplx, -(r0 + r1 * sg) / np.where(cplx, om, 1.0), (r0 + r1 * p2) / g)
    a[:, 0, 0] = np.where(cplx, sg, p1)
    a[:, 0, 1] = np.where(cplx, om, 0.0)
    a[:, 1, 0] = np.where(cplx, -om, g)
    a[:, 1, 1] = np.where(cplx, sg, p2)
    nc = np.max(np.abs(c), axis=1)
    b = np.where(nc > 0, np.sqrt(nc), 1.0)
    bvec = np.zeros((N, 2))
    bvec[:, 0] = b
    return a, bvec, c / b[:, None], d
