"""One normalisation of a SISO plant for loop analysis: :class:`SisoPlant` from whatever a user has.

:func:`as_siso_plant` accepts

* a railtune :class:`~railtune.lti.StateSpace` with one input and one output;
* a python-control ``StateSpace`` or ``TransferFunction``, or a SciPy ``signal.lti`` system (continuous time;
  recognised without importing either library; :func:`as_statespace`, which also serves controllers);
* zero-pole-gain data: ``(zeros, poles, gain)``, a mapping ``{"zeros", "poles", "gain"}``, or any object with
  ``zeros``, ``poles`` and ``gain`` attributes (a :class:`railtune.fractional.Zpk`) — the roots are kept, never
  expanded into polynomials;
* polynomials ``{"num": [...], "den": [...]}`` (highest power first; turned into roots);
* a measured or computed frequency-response function: :meth:`SisoPlant.from_frf` (ω, G(jω)).

A :class:`SisoPlant` gives G(jω) on arrays (:meth:`SisoPlant.response`), at one frequency in plain complex
arithmetic (:meth:`SisoPlant.point`, the scalar searches' hot path), a state-space realisation for
closed-loop poles (``ss``; ``None`` for an FRF) and the roots that place a frequency grid.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from railtune.errors import ParameterError, ParameterTypeError
from railtune.lti.minimal import minimal_zpk
from railtune.lti.statespace import StateSpace
from railtune.lti.timeresp import modal_form
from railtune.lti.zpk import SortedZpk

__all__ = ["SisoPlant", "as_siso_plant", "as_statespace", "foreign_kind", "plant_key"]


@dataclass(frozen=True, eq=False)
class SisoPlant:
    """A SISO plant prepared for repeated loop metrics (module docstring).

    ``ss``: a state-space realisation (``None`` for a frequency-response function); ``zpk``: the sorted
    zero-pole-gain form when the plant was given as roots (its response is then evaluated factor by factor,
    never from the realisation); ``frf``: (ω [rad/s], G(jω)) samples for a measured plant; ``label``: where
    it came from (reports).
    """

    ss: StateSpace | None
    zpk: SortedZpk | None = None
    label: str = "state space"
    frf: tuple[np.ndarray, np.ndarray] | None = None
    _siso: tuple | None = field(default=None, init=False, repr=False)
    #: (poles, residues, d) of the realisation once checked (:meth:`_modal`); False: not usable, use solves
    _modal_form: Any = field(default=None, init=False, repr=False)

    def __post_init__(self) -> None:
        if self.ss is None and self.zpk is None and self.frf is None:
            raise ParameterError("plant", None, "a state space, zero-pole-gain data or a frequency response")
        if self.ss is not None and (self.ss.ninputs != 1 or self.ss.noutputs != 1):
            raise ParameterError("plant", repr(self.ss), "a SISO plant (one input, one output)")
        if self.ss is not None and self.zpk is None:
            ss = self.ss
            object.__setattr__(self, "_siso", (ss.A, ss.B[:, 0], ss.C[0], float(ss.D[0, 0])))

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_zpk(cls, zeros: Any, poles: Any, gain: float, label: str = "zpk") -> SisoPlant:
        z = _roots("zeros", zeros)
        p = _roots("poles", poles)
        if isinstance(gain, bool) or not np.isscalar(gain) or np.iscomplexobj(gain) and np.imag(gain) != 0:
            raise ParameterError("gain", gain, "a finite real number (the leading coefficient)")
        k = float(np.real(gain))
        if not math.isfinite(k):
            raise ParameterError("gain", gain, "a finite real number (the leading coefficient)")
        if len(z) > len(p):
            raise ParameterError("plant", f"{len(z)} zeros, {len(p)} poles",
                                 "a proper plant (at most as many zeros as poles)")
        return cls(StateSpace.from_zpk(z, p, k), SortedZpk(z, p, k), label)

    @classmethod
    def from_frf(cls, omega: Any, response: Any, label: str = "frequency response") -> SisoPlant:
        """A plant known only by samples G(jω) on increasing ω > 0 [rad/s]; in between, log-magnitude and
        unwrapped phase are interpolated linearly in log ω (outside the samples: held at the end values).
        No closed-loop poles can be computed from it (``ss`` is ``None``)."""
        w = np.asarray(omega, float).ravel()
        g = np.asarray(response, complex).ravel()
        if w.size < 2 or w.size != g.size:
            raise ParameterError("frf", f"{w.size} frequencies, {g.size} values",
                                 "at least two frequencies with one response value each")
        if not (np.all(np.isfinite(w)) and np.all(w > 0) and np.all(np.diff(w) > 0)):
            raise ParameterError("frf omega", w, "strictly increasing finite frequencies > 0 rad/s")
        if not np.all(np.isfinite(g)) or np.any(g == 0):
            raise ParameterError("frf response", "non-finite or zero values", "finite, non-zero G(jw)")
        return cls(None, None, label, (w, g))

    # ------------------------------------------------------------------ evaluation
    def response(self, w: Any) -> np.ndarray:
        """G(jω) for ω [rad/s] (1-D complex)."""
        w = np.asarray(w, float)
        if self.zpk is not None:
            return self.zpk.response(1j * w)
        if self.ss is not None:
            modal = self._modal()
            if modal:
                lam, r, d = modal
                with np.errstate(divide="ignore", invalid="ignore"):
                    return (r / (1j * w[..., None] - lam)).sum(axis=-1) + d
            return self.ss.freqresp(w)[:, 0, 0]
        return self._frf_response(w)

    def _modal(self) -> tuple[np.ndarray, np.ndarray, float] | bool:
        """G(s) = Σ rᵢ/(s − λᵢ) + d from the package's modal form (:func:`railtune.lti.timeresp.modal_form`: the
        balanced eigendecomposition, refused when nearly defective or with a pole at the origin), used only when
        it also reproduces the LU-solved response (rel. 1e-10 on 80 frequencies across and beyond the poles).
        O(n) per frequency instead of an n×n solve (a 13-state tilt channel in a margin search: ~4× faster)."""
        if self._modal_form is None:
            form: Any = False
            mf = modal_form(self.ss)
            if mf is not None:
                lam, r, d = mf.lam, mf.Ct[0] * mf.Bt[:, 0], float(mf.D[0, 0])
                mags = np.abs(lam)
                wt = np.logspace(np.log10(mags.min()) - 2, np.log10(mags.max()) + 2, 80)
                exact = self.ss.freqresp(wt)[:, 0, 0]
                approx = (r / (1j * wt[:, None] - lam)).sum(axis=1) + d
                if np.all(np.abs(approx - exact) <= 1e-10 * np.maximum(np.abs(exact), 1e-3 * np.abs(exact).max())):
                    form = (lam, r, d)
            object.__setattr__(self, "_modal_form", form)
        return self._modal_form

    def point(self, w: float) -> complex:
        """G(jω) at one frequency ω [rad/s] in plain complex arithmetic (no NumPy temporaries)."""
        if self.zpk is not None:
            return self.zpk.point(1j * w)
        if self.ss is not None:
            modal = self._modal()
            if modal:
                s = 1j * w
                return sum(ri / (s - li) for li, ri in zip(modal[0].tolist(), modal[1].tolist())) + modal[2]
            A, b, c, d = self._siso
            x = np.linalg.solve(1j * w * np.eye(A.shape[0]) - A, b) if A.shape[0] else np.zeros(0)
            return complex(c @ x + d)
        return complex(self._frf_response(np.array([w]))[0])

    def _frf_response(self, w: np.ndarray) -> np.ndarray:
        wk, gk = self.frf
        lw = np.log(np.clip(w, wk[0], wk[-1]))
        mag = np.interp(lw, np.log(wk), np.log(np.abs(gk)))
        ph = np.interp(lw, np.log(wk), np.unwrap(np.angle(gk)))
        return np.exp(mag + 1j * ph)

    def roots(self) -> np.ndarray:
        """Poles then zeros (zpk plants) or the poles of the realisation — where a frequency grid must look;
        for an FRF, the ends of its samples."""
        if self.zpk is not None:
            return np.concatenate([self.zpk.poles, self.zpk.zeros])
        if self.ss is not None:
            return self.ss.poles()
        wk = self.frf[0]
        return np.array([wk[0], wk[-1]], complex)

    def zeros(self) -> np.ndarray:
        """Zeros [rad/s]: of the zero-pole-gain form, else the transmission zeros of the minimal realisation
        (:func:`railtune.lti.minimal.minimal_zpk`)."""
        if self.zpk is not None:
            return self.zpk.zeros.copy()
        if self.ss is not None:
            return minimal_zpk(self.ss)[0]
        raise ParameterError("plant", self.label, "a plant with a model (an FRF has no zeros)")

    def poles(self) -> np.ndarray:
        if self.zpk is not None:
            return self.zpk.poles.copy()
        if self.ss is not None:
            return self.ss.poles()
        raise ParameterError("plant", self.label, "a plant with a model (an FRF has no poles)")

    def dc_gain(self) -> float | None:
        """G(0) when finite and real (no pole at the origin), else ``None``."""
        try:
            v = self.point(0.0)
        except (ZeroDivisionError, np.linalg.LinAlgError):
            return None
        return float(v.real) if np.isfinite(v) and abs(v.imag) <= 1e-12 * max(abs(v), 1e-300) else None


def _roots(name: str, value: Any) -> np.ndarray:
    try:
        arr = np.atleast_1d(np.asarray(value, complex)).ravel()
    except (TypeError, ValueError):
        raise ParameterTypeError(name, value, "a sequence of (complex) roots in rad/s") from None
    if not np.all(np.isfinite(arr)):
        raise ParameterError(name, value, "finite roots")
    return arr


def foreign_kind(obj: Any) -> str | None:
    """``"control"`` for a python-control system, ``"scipy"`` for a SciPy ``signal.lti``/``dlti`` object, else
    ``None`` (recognised by module, so neither library is imported here)."""
    mod = (type(obj).__module__ or "").split(".")
    if mod[0] == "control":
        return "control"
    if mod[0] == "scipy" and "signal" in mod:
        return "scipy"
    return None


def _improper(name: str, obj: Any, nz: int, npl: int) -> ParameterError:
    hint = ("a PD/PID without a derivative filter is improper: add a filter pole, e.g. td s N/(s + N)"
            if name == "controller" else None)
    return ParameterError(name, f"{nz} zeros, {npl} poles",
                          "a proper system (at most as many zeros as poles): an improper one has no state-space "
                          "realisation", hint)


def as_statespace(obj: Any, name: str = "system") -> StateSpace:
    """A railtune :class:`StateSpace` from a railtune, python-control or SciPy (``scipy.signal.lti``:
    ``TransferFunction``, ``ZerosPolesGain``, ``StateSpace``) continuous-time system; errors name ``name``
    (``"plant"``, ``"controller"``) and what is wrong (discrete time, improper, not a system)."""
    if isinstance(obj, StateSpace):
        return obj
    kind = foreign_kind(obj)
    if kind == "control":
        if getattr(obj, "dt", 0) not in (0, None):
            raise ParameterError(f"{name}.dt", obj.dt, "0 (a continuous-time system)")
        num, den = getattr(obj, "num", None), getattr(obj, "den", None)
        if num is not None and den is not None:          # a transfer function: properness first, by degree
            nz = len(np.trim_zeros(np.atleast_1d(num[0][0]), "f")) - 1
            npl = len(np.trim_zeros(np.atleast_1d(den[0][0]), "f")) - 1
            if nz > npl:
                raise _improper(name, obj, nz, npl)
        return StateSpace.from_control(obj)
    if kind == "scipy":
        if getattr(obj, "dt", None) is not None:
            raise ParameterError(f"{name}.dt", obj.dt, "None (a continuous-time scipy.signal.lti system)")
        cls = type(obj).__name__
        if cls.startswith("ZerosPolesGain"):
            nz, npl = len(np.atleast_1d(obj.zeros)), len(np.atleast_1d(obj.poles))
        elif cls.startswith("TransferFunction"):
            nz = len(np.trim_zeros(np.atleast_1d(obj.num), "f")) - 1
            npl = len(np.trim_zeros(np.atleast_1d(obj.den), "f")) - 1
        else:                                               # a state space is proper by construction
            nz = npl = 0
        if nz > npl:
            raise _improper(name, obj, nz, npl)
        ss = obj if cls.startswith("StateSpace") else obj.to_ss()
        return StateSpace(np.atleast_2d(ss.A), np.atleast_2d(ss.B), np.atleast_2d(ss.C), np.atleast_2d(ss.D))
    raise ParameterTypeError(name, obj, "a railtune StateSpace, a python-control system or a scipy.signal.lti system")


def as_siso_plant(plant: Any, label: str | None = None) -> SisoPlant:
    """A :class:`SisoPlant` from any accepted form (module docstring)."""
    if isinstance(plant, SisoPlant):
        return plant
    if isinstance(plant, StateSpace):
        if plant.ninputs != 1 or plant.noutputs != 1:
            raise ParameterError("plant", repr(plant), "a SISO plant (one input, one output)")
        return SisoPlant(plant, None, label or "state space")
    kind = foreign_kind(plant)
    if kind is not None:
        ss = as_statespace(plant, "plant")
        if ss.ninputs != 1 or ss.noutputs != 1:
            raise ParameterError("plant", f"{ss.ninputs} inputs, {ss.noutputs} outputs", f"a SISO {kind} system")
        return SisoPlant(ss, None, label or ("python-control" if kind == "control" else "scipy.signal"))
    if isinstance(plant, Mapping):
        if {"num", "den"} <= set(plant):
            num = np.atleast_1d(np.asarray(plant["num"], float))
            den = np.atleast_1d(np.asarray(plant["den"], float))
            if den.size == 0 or den[0] == 0 or not (np.all(np.isfinite(num)) and np.all(np.isfinite(den))):
                raise ParameterError("plant", dict(plant), "finite polynomials with a non-zero leading denominator")
            nz = np.trim_zeros(num, "f")
            return SisoPlant.from_zpk(np.roots(nz) if nz.size > 1 else [], np.roots(den),
                                      (nz[0] if nz.size else 0.0) / den[0], label or "polynomials")
        missing = [k for k in ("zeros", "poles", "gain") if k not in plant]
        if missing:
            raise ParameterError("plant", sorted(plant), "a dict with zeros, poles and gain (or num and den)")
        return SisoPlant.from_zpk(plant["zeros"], plant["poles"], plant["gain"], label or "zpk")
    if all(hasattr(plant, a) for a in ("zeros", "poles", "gain")) and not callable(plant.zeros):
        return SisoPlant.from_zpk(plant.zeros, plant.poles, plant.gain, label or "zpk")
    if isinstance(plant, Sequence) and not isinstance(plant, str) and len(plant) == 3 \
            and not isinstance(plant[2], list | tuple | np.ndarray):
        return SisoPlant.from_zpk(plant[0], plant[1], plant[2], label or "zpk")
    raise ParameterTypeError("plant", plant, "a SISO StateSpace, a python-control or scipy.signal system, (zeros, "
                             "poles, gain), a dict of zeros/poles/gain or num/den, or a Zpk")


def plant_key(plant: Any) -> Any:
    """A hashable fingerprint of a loop-plant argument (its numbers, not its identity)."""
    if isinstance(plant, str):
        return plant
    sp = as_siso_plant(plant)
    if sp.zpk is not None:
        return ("zpk", sp.zpk.zeros.tobytes(), sp.zpk.poles.tobytes(), sp.zpk.gain)
    if sp.ss is not None:
        s = sp.ss
        return ("ss", s.A.tobytes(), s.B.tobytes(), s.C.tobytes(), s.D.tobytes(), s.A.shape)
    return ("frf", sp.frf[0].tobytes(), sp.frf[1].tobytes())
