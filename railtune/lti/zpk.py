"""Zero-pole-gain data and its well-conditioned realisation as a cascade of low-order sections.

High-order transfer functions (Oustaloup approximants, the 11-pole tilt plant) are badly conditioned as
expanded polynomials. Here they stay as roots: :func:`zpk_freqresp` evaluates the product of factors
directly, and :func:`zpk_to_ss` realises each first- or second-order section separately and puts the
sections in series.
"""

from __future__ import annotations

import functools

import numpy as np

from railtune.errors import ParameterError

__all__ = ["SortedZpk", "zpk_freqresp", "zpk_to_ss", "pair_roots", "zpk_sections"]


class SortedZpk:
    """k Π(s − z_i) / Π(s − p_i) with the roots sorted by magnitude once: the one zero-pole-gain evaluator.

    :meth:`response` applies the factors as ratios (s − z_i)/(s − p_i), smallest roots first, so the running
    product never overflows or underflows for high orders spread over many decades; :meth:`point` does the
    same at one complex point in plain Python arithmetic (no NumPy temporaries: the scalar searches of the
    loop metrics call it thousands of times).
    """

    __slots__ = ("zeros", "poles", "gain", "_pairs", "_zr", "_pr", "_k")

    def __init__(self, zeros: np.ndarray, poles: np.ndarray, gain: complex) -> None:
        z = np.asarray(zeros, complex).ravel()
        p = np.asarray(poles, complex).ravel()
        self.zeros = z[np.argsort(np.abs(z), kind="stable")]
        self.poles = p[np.argsort(np.abs(p), kind="stable")]
        self.gain = complex(gain)
        m = min(len(self.zeros), len(self.poles))
        zs = [complex(x) for x in self.zeros]
        ps = [complex(x) for x in self.poles]
        self._pairs = list(zip(zs[:m], ps[:m]))
        self._zr, self._pr, self._k = zs[m:], ps[m:], self.gain

    def response(self, s: np.ndarray) -> np.ndarray:
        """G at the complex points ``s`` (any shape)."""
        s = np.asarray(s, complex)
        out = np.full(s.shape, self.gain)
        k = min(len(self.zeros), len(self.poles))
        if s.shape == (1,):
            # one point (the scalar searches): every factor at once — elementwise the same subtractions and
            # divisions — then the same running product of one-element arrays, in the same order (same values)
            s0 = s[0]
            for r in (s0 - self.zeros[:k]) / (s0 - self.poles[:k]):
                out = out * r
            for d in s0 - self.zeros[k:]:
                out = out * d
            for d in s0 - self.poles[k:]:
                out = out / d
            return out
        for z, p in zip(self.zeros[:k], self.poles[:k]):
            out = out * ((s - z) / (s - p))
        for z in self.zeros[k:]:
            out = out * (s - z)
        for p in self.poles[k:]:
            out = out / (s - p)
        return out

    def point(self, s: complex) -> complex:
        """G at one complex point (ZeroDivisionError exactly at a pole)."""
        out = self._k
        for z, p in self._pairs:
            out = out * ((s - z) / (s - p))
        for z in self._zr:
            out = out * (s - z)
        for p in self._pr:
            out = out / (s - p)
        return out


def zpk_freqresp(zeros: np.ndarray, poles: np.ndarray, gain: float, s: np.ndarray) -> np.ndarray:
    """k Π(s − z_i) / Π(s − p_i) evaluated factor by factor at complex points ``s`` (:class:`SortedZpk`).

    Zeros and poles are sorted by magnitude and applied as ratios (s − z_i)/(s − p_i), so the running
    product never overflows or underflows for high orders spread over many decades.
    """
    return SortedZpk(zeros, poles, gain).response(s)


def pair_roots(roots: np.ndarray, tol: float = 1e-9) -> tuple[list[tuple[float, float]], list[float]]:
    """Split roots into conjugate pairs, as (sum, product) = (−a1, a0) quadratics, and real roots.

    Raises :class:`ParameterError` when the complex roots do not come in conjugate pairs.
    """
    cplx, reals = _split_roots(np.asarray(roots, complex).ravel(), tol, "roots")
    return [(2.0 * r.real, abs(r) ** 2) for r in cplx], reals


def _split_roots(roots: np.ndarray, tol: float, name: str) -> tuple[list[complex], list[float]]:
    """(upper-half-plane members of the conjugate pairs, real roots)."""
    if not np.all(np.isfinite(roots)):
        raise ParameterError(name, roots, "finite roots")
    scale = tol * np.maximum(1.0, np.abs(roots))
    reals = [float(r.real) for r, sc in zip(roots, scale) if abs(r.imag) <= sc]
    upper = [r for r, sc in zip(roots, scale) if r.imag > sc]
    lower = [r for r, sc in zip(roots, scale) if r.imag < -sc]
    if len(upper) != len(lower):
        raise ParameterError(name, roots, "complex roots in conjugate pairs")
    # match every upper root with a distinct lower one that is its conjugate
    remaining = list(lower)
    for r in upper:
        j = int(np.argmin([abs(np.conj(q) - r) for q in remaining]))
        if abs(np.conj(remaining[j]) - r) > 1e-6 * max(1.0, abs(r)):
            raise ParameterError(name, roots, "complex roots in conjugate pairs", f"{r} has no conjugate")
        remaining.pop(j)
    upper.sort(key=lambda r: (abs(r), r.imag))
    return upper, sorted(reals)


def _logmag(x: complex | float) -> float:
    return float(np.log(max(abs(x), 1e-300)))


def _monic(roots: list[complex]) -> np.ndarray:
    return np.real(np.poly(roots)) if roots else np.array([1.0])


def _section_ss(zeros: list[complex], poles: list[complex]) -> tuple[np.ndarray, ...]:
    """A well-scaled real realisation of Π(s − z)/Π(s − p) for 1 or 2 poles (zeros at most as many).

    One real pole: a scalar system. A conjugate pair σ ± jω: the real modal form [[σ, ω], [−ω, σ]]
    (a normal matrix: perfectly conditioned). Two real poles: a lower-triangular cascade with its
    coupling scaled by the pole magnitude. Input and output vectors are scaled to equal size.
    """
    num = _monic(zeros)
    if len(poles) == 1:
        p = float(np.real(poles[0]))
        d = 1.0 if len(zeros) == 1 else 0.0
        r = float(num[-1] - d * (-p)) if len(zeros) == 1 else 1.0      # (s − z)/(s − p) = 1 + (p − z)/(s − p)
        b = np.sqrt(abs(r)) if r != 0.0 else 1.0
        return np.array([[p]]), np.array([[b]]), np.array([[r / b]]), np.array([[d]])
    den = _monic(list(poles))
    num = np.concatenate([np.zeros(3 - len(num)), num])
    d = num[0]
    r1, r0 = num[1] - d * den[1], num[2] - d * den[2]              # remainder r1 s + r0
    p = complex(poles[0])
    if abs(p.imag) > 0.0:
        sg, om = p.real, abs(p.imag)
        A = np.array([[sg, om], [-om, sg]])
        # C (sI − A)⁻¹ e1 = (c1 (s − σ) − c2 ω)/den
        c1 = r1
        c2 = -(r0 + c1 * sg) / om
    else:
        p1, p2 = float(np.real(poles[0])), float(np.real(poles[1]))
        g = max(abs(p1), abs(p2)) or 1.0
        A = np.array([[p1, 0.0], [g, p2]])
        # x1 = e/(s − p1), x2 = g e/((s − p1)(s − p2)):  y = (c1 (s − p2) + c2 g)/den
        c1 = r1
        c2 = (r0 + r1 * p2) / g
    c = np.array([c1, c2])
    nc = float(np.max(np.abs(c)))
    b = np.sqrt(nc) if nc > 0.0 else 1.0
    return A, np.array([[b], [0.0]]), (c / b).reshape(1, 2), np.array([[d]])


def zpk_sections(zeros: np.ndarray, poles: np.ndarray) -> list[tuple[list[complex], list[complex]]]:
    """Group poles into first/second-order sections and give every zero the nearest free section.

    Sections: one per conjugate pole pair and one per real pole. Complex zero pairs are placed first
    (in a free conjugate-pair section, or in two free real-pole sections merged into one, whichever has
    the nearer magnitude), then real zeros, each into the section with room whose pole magnitude is
    nearest on a log scale. Nearest pairing keeps every section's gain moderate, which is what keeps
    the cascade accurate for high orders spread over many decades.
    """
    pc, pr = _split_roots(np.asarray(poles, complex).ravel(), 1e-9, "poles")
    zc, zr = _split_roots(np.asarray(zeros, complex).ravel(), 1e-9, "zeros")
    secs: list[dict] = [{"p": [p, np.conj(p)], "z": [], "lm": _logmag(p)} for p in pc]
    secs += [{"p": [complex(p)], "z": [], "lm": _logmag(p)} for p in pr]
    for z in sorted(zc, key=abs):
        lz = _logmag(z)
        quad = [s for s in secs if len(s["p"]) == 2 and not s["z"]]
        singles = sorted((s for s in secs if len(s["p"]) == 1 and not s["z"]), key=lambda s: abs(s["lm"] - lz))
        best_q = min(quad, key=lambda s: abs(s["lm"] - lz), default=None)
        use_pair = len(singles) >= 2 and (best_q is None or abs(singles[1]["lm"] - lz) < abs(best_q["lm"] - lz))
        if use_pair:
            a, b = singles[0], singles[1]
            # by identity: sections with the same poles compare equal (list.remove would drop a instead of b)
            del secs[next(i for i, sec in enumerate(secs) if sec is b)]
            a["p"] = a["p"] + b["p"]
            a["lm"] = 0.5 * (a["lm"] + b["lm"])
            best_q = a
        if best_q is None:  # pragma: no cover - impossible when len(zeros) <= len(poles)
            raise ParameterError("zeros", zeros, "at most as many zeros as poles")
        best_q["z"] = [z, np.conj(z)]
    for z in zr:
        lz = _logmag(z)
        free = [s for s in secs if len(s["z"]) < len(s["p"])]
        best = min(free, key=lambda s: abs(s["lm"] - lz))
        best["z"].append(complex(z))
    secs.sort(key=lambda s: s["lm"])
    return [(s["z"], s["p"]) for s in secs]


#: A cascade's sections (A, B, C, D of each at unit gain) and their log gains at their own frequencies.
_Plan = tuple[tuple[tuple[np.ndarray, ...], ...], tuple[float, ...]]


@functools.lru_cache(maxsize=256)
def _cascade_plan_of(zeros_key: bytes, poles_key: bytes) -> _Plan:
    zeros = np.frombuffer(zeros_key, complex)
    poles = np.frombuffer(poles_key, complex)
    blocks = []
    log_h = []
    for z, p in zpk_sections(zeros, poles):
        w0 = float(np.exp(np.mean([_logmag(x) for x in p]))) if any(abs(x) > 0 for x in p) else 1.0
        h = abs(complex(zpk_freqresp(z, p, 1.0, np.array([1j * w0]))[0]))
        if not np.isfinite(h) or h == 0.0:     # a zero or pole on the axis at w0: use another point
            h = abs(complex(zpk_freqresp(z, p, 1.0, np.array([1j * w0 * 1.37 + 0.1 * w0]))[0]))
        section = _section_ss(z, p)
        for mat in section:
            mat.setflags(write=False)
        blocks.append(section)
        log_h.append(float(np.log(h)))
    return tuple(blocks), tuple(log_h)


def _cascade_plan(zeros: np.ndarray, poles: np.ndarray) -> _Plan:
    """What :func:`zpk_to_ss` derives from the roots alone: each section's unit-gain realisation (read-only) and
    log |section(jω₀)| at its characteristic frequency — memoised on the roots' exact bytes, because an optimiser
    rebuilds controllers whose roots repeat (a fractional PID's Oustaloup roots depend on its orders, not on the
    gains its finite differences perturb)."""
    return _cascade_plan_of(np.ascontiguousarray(zeros, complex).tobytes(),
                            np.ascontiguousarray(poles, complex).tobytes())


def zpk_to_ss(zeros: np.ndarray, poles: np.ndarray, gain: float):
    """A, B, C, D of the SISO system k Π(s − z)/Π(s − p) as a cascade of ≤ 2nd-order sections.

    No polynomial beyond second order is ever formed. Each zero is paired with the nearest pole,
    every section is scaled to unit gain at its own characteristic frequency and the remaining gain is
    spread evenly over the sections, so the internal signals stay of comparable size.
    Raises :class:`ParameterError` for an improper system (more zeros than poles), for complex roots
    that are not in conjugate pairs and for a non-finite gain.
    """
    zeros = np.asarray(zeros, complex).ravel()
    poles = np.asarray(poles, complex).ravel()
    if len(zeros) > len(poles):
        raise ParameterError("zeros", len(zeros), f"at most {len(poles)} zeros (a proper system)")
    if np.iscomplexobj(gain) and np.imag(gain) != 0:
        raise ParameterError("gain", gain, "a real number")
    gain = float(np.real(gain))
    if not np.isfinite(gain):
        raise ParameterError("gain", gain, "a finite real number")
    blocks, log_h = _cascade_plan(zeros, poles)
    if not blocks:
        return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[gain]])
    # section i is scaled by f_i = c / h_i (unit gain at its frequency, times c) with Π f_i = gain
    N = len(blocks)
    if gain == 0.0:
        factors = [0.0] * N
    else:
        log_c = (np.log(abs(gain)) + sum(log_h)) / N
        factors = [float(np.exp(log_c - lh)) for lh in log_h]
        factors[0] *= float(np.sign(gain))
    # Series connection into preallocated arrays (O(n²) in total): section i sees the cascade output so far,
    # y_prev = C_prev x + D_prev u, and adds ẋ_i = a x_i + b y_prev; the new output is c x_i + d y_prev.
    n = sum(blk[0].shape[0] for blk in blocks)
    A = np.zeros((n, n))
    B = np.zeros((n, 1))
    C = np.zeros((1, n))
    D = np.array([[1.0]])
    k = 0
    for (a, b, c, d), f in zip(blocks, factors):
        c, d = c * f, d * f
        ni = a.shape[0]
        A[k:k + ni, :k] = b @ C[:, :k]
        A[k:k + ni, k:k + ni] = a
        B[k:k + ni] = b @ D
        C[:, :k] = d @ C[:, :k]
        C[:, k:k + ni] = c
        D = d @ D
        k += ni
    return A, B, C, D
