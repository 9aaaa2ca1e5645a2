"""Lateral track irregularity (alignment) for the tilt studies: spectra and seeded realisations.

tilt-pid-2017 §2.2, eq. (5) and Table 2: spatial displacement PSD S_T(n) = Ω_l/n³ [m²/(cycle/m)],
n the spatial frequency [cycle/m], Ω_l = 0.33e-8 m ("typically medium-quality track"). With the temporal
frequency f = n v [Hz] the one-sided temporal spectra are

* displacement  S_y0(f) = Ω_l v² / f³            [m²/Hz]
* velocity      S_ẏ0(f) = (2π)² Ω_l v² / f       [(m/s)²/Hz]   (eq. (5))

Neither is integrable over (0, ∞) — the displacement diverges at low frequency, the velocity
logarithmically at both ends — so every use is band limited. The default band 0.1–20 Hz covers the body
modes (0.67 and 1.5 Hz, Table 1), the wheelset kinematic filter (5 Hz, eq. (A7)) and the bogie roll mode
(11.1 Hz); the Sperling-weighted passenger acceleration the tilt study uses falls off fast on both sides
(the vehicle follows long wavelengths and filters short ones), and moving the band edges to 0.05 Hz or
40 Hz changes its r.m.s. by well under 1 % (see ``tests/test_comfort_tilt.py``). Realisations are
additionally periodic over the run length, so their lowest harmonic is v/L (0.048 Hz for 1200 m at
58 m/s).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from railtune.errors import ParameterError, ParameterTypeError, check_choice, check_int, check_positive
from railtune.params import param, validate_fields
from railtune.track.limits import MAX_SPEED_M_S, MIN_SPEED_M_S
from railtune.track.spectra import SIDEDNESS, TRACK_SPECTRA, TrackSpectrum

__all__ = ["LateralIrregularity", "LateralRealisation", "LATERAL_TRACKS"]

#: The paper's Ω_l/n³ alignment (default) and the catalogue's alignment spectra (railtune.track.spectra).
LATERAL_TRACKS = ("omega-l-n3", *(name for name, spec in TRACK_SPECTRA.items() if spec.get("alignment")))


class LateralRealisation(NamedTuple):
    """One realisation: times t [s], displacement y0 [m] and velocity ẏ0 [m/s] at those times."""

    t: np.ndarray
    y0: np.ndarray
    y0_dot: np.ndarray


@dataclass(frozen=True)
class LateralIrregularity:
    """Lateral alignment irregularity Ω_l/n³ at speed v (tilt-pid-2017 eq. (5), Table 2).

    Parameters
    ----------
    omega_l : roughness factor Ω_l [m], > 0 (paper 0.33e-8 m).
    speed : vehicle speed v [m/s], > 0 (58 m/s).
    band_hz : (f_lo, f_hi) temporal band [Hz], 0 < f_lo < f_hi (default 0.1–20 Hz, module docstring).
    track : ``"omega-l-n3"`` (the paper's spectrum, default) or an alignment spectrum of the catalogue
        (``ore-b176-low``, ``fra-class-4``, …: :mod:`railtune.track.spectra`; ``omega_l`` is then unused).
    track_sidedness : ``"one"`` or ``"two"`` (a catalogue spectrum read as two-sided: G = 2S).
    """

    omega_l: float = param(0.33e-8, "m", "roughness factor of Omega_l/n^3 (medium-quality track)",
                           source="tilt-pid-2017 Table 2", low=0.0, low_open=True, high=1e-2)   # 1e300 overflowed
    speed: float = param(58.0, "m/s", "vehicle speed", source="tilt-pid-2017 Table 2",
                         low=MIN_SPEED_M_S, high=MAX_SPEED_M_S)
    band_hz: tuple[float, float] = (0.1, 20.0)
    track: str = param("omega-l-n3", "-", "lateral track spectrum (the paper's Omega_l/n^3, or a catalogue "
                       "alignment spectrum)", source="tilt-pid-2017 Table 2; track-spectra.md", kind="choice",
                       choices=LATERAL_TRACKS, aliases=("spectrum",))
    track_sidedness: str = param("one", "-", "reading of a catalogue track spectrum: one-sided G or two-sided S",
                                 source="track-spectra.md §0", kind="choice", choices=SIDEDNESS)

    def __post_init__(self) -> None:
        validate_fields(self)
        band = self.band_hz
        if not isinstance(band, tuple | list | np.ndarray) or len(band) != 2:
            raise ParameterTypeError("band_hz", band, "a pair (f_lo, f_hi) in Hz")
        lo = check_positive("band_hz[0]", band[0], "Hz")
        hi = check_positive("band_hz[1]", band[1], "Hz")
        if hi <= lo:
            raise ParameterError("band_hz", (lo, hi), "f_lo < f_hi (Hz)")
        object.__setattr__(self, "band_hz", (lo, hi))

    # ------------------------------------------------------------------ spectra (one-sided)
    @property
    def spectrum(self) -> TrackSpectrum | None:
        """The catalogue spectrum (alignment), or None for the paper's Ω_l/n³."""
        return None if self.track == "omega-l-n3" else TrackSpectrum(self.track, "alignment", self.track_sidedness)

    def spatial_psd(self, n_cycle_per_m: np.ndarray) -> np.ndarray:
        """S_T(n) = Ω_l / n³ [m²/(cycle/m)] (Table 2), or the catalogue spectrum's G_n."""
        n = np.asarray(n_cycle_per_m, float)
        spec = self.spectrum
        return self.omega_l / n ** 3 if spec is None else spec.psd_n(n)

    def displacement_psd(self, f_hz: np.ndarray) -> np.ndarray:
        """S_y0(f) = Ω_l v² / f³ [m²/Hz] (S_T(f/v)/v)."""
        f = np.asarray(f_hz, float)
        spec = self.spectrum
        return self.omega_l * self.speed ** 2 / f ** 3 if spec is None else spec.displacement_psd(f, self.speed)

    def velocity_psd(self, f_hz: np.ndarray) -> np.ndarray:
        """S_ẏ0(f) = (2π)² Ω_l v² / f [(m/s)²/Hz] — eq. (5)."""
        f = np.asarray(f_hz, float)
        if self.spectrum is not None:
            return (2.0 * np.pi * f) ** 2 * self.displacement_psd(f)
        return (2.0 * np.pi) ** 2 * self.omega_l * self.speed ** 2 / f

    def _bin_variance(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """∫_a^b S_y0 df [m²] over frequency bins [a, b] (exact: closed forms)."""
        spec = self.spectrum
        if spec is None:
            return self.omega_l * self.speed ** 2 * (a ** -2 - b ** -2) / 2.0
        v = self.speed
        return np.array([spec.band_variance(v / hi, v / lo) for lo, hi in zip(a, b)])

    def in_band(self, f_hz: np.ndarray) -> np.ndarray:
        """Boolean mask f_lo <= f <= f_hi."""
        f = np.asarray(f_hz, float)
        return (f >= self.band_hz[0]) & (f <= self.band_hz[1])

    @property
    def rms_displacement(self) -> float:
        """r.m.s. of y0 over the band [m]: sqrt(Ω_l v² (f_lo⁻² − f_hi⁻²)/2)."""
        lo, hi = self.band_hz
        return float(np.sqrt(self._bin_variance(np.array([lo]), np.array([hi]))[0]))

    @property
    def rms_velocity(self) -> float:
        """r.m.s. of ẏ0 over the band [m/s]: sqrt((2π)² Ω_l v² ln(f_hi/f_lo)) (a catalogue spectrum: 64-point
        Gauss–Legendre in log f per decade)."""
        lo, hi = self.band_hz
        if self.spectrum is None:
            return float(2.0 * np.pi * self.speed * np.sqrt(self.omega_l * np.log(hi / lo)))
        x, w = np.polynomial.legendre.leggauss(64)
        edges = np.log(np.geomspace(lo, hi, max(2, int(np.ceil(np.log10(hi / lo))) + 1)))
        total = 0.0
        for u0, u1 in zip(edges[:-1], edges[1:]):
            f = np.exp(0.5 * (u1 - u0) * x + 0.5 * (u1 + u0))
            total += 0.5 * (u1 - u0) * float(np.sum(w * f * self.velocity_psd(f)))
        return float(np.sqrt(total))

    # ------------------------------------------------------------------ realisations
    def realisation(self, seed: int | np.random.Generator, length_m: float = 1200.0, dt: float | None = None,
                    amplitudes: str = "gaussian") -> LateralRealisation:
        """A band-limited realisation of y0 and ẏ0 over ``length_m`` [m] by inverse FFT.

        The run lasts T = length_m / v; harmonics sit at f_k = k/T and only those in ``band_hz`` are kept.
        Harmonic k carries the exact band power
        of its bin, P_k = ∫ S_y0 df over [f_k − Δf/2, f_k + Δf/2] ∩ band (so the expected variance equals
        :attr:`rms_displacement`² up to the bins cut at k = 0 and Nyquist). ``amplitudes="gaussian"`` draws
        each coefficient as a complex normal variable with E|c_k|² = 2 P_k (a Gaussian process sample:
        Rayleigh amplitudes, uniform phases); ``"random_phase"`` uses the fixed amplitude sqrt(2 P_k) and
        uniform phases (every realisation
        then has the same periodic r.m.s.). ẏ0 is the exact derivative of the same harmonic sum.
        ``seed`` is an int or a :class:`numpy.random.Generator` (explicit seeding only). ``dt`` [s]
        defaults to 1/(10 f_hi); the grid is t_k = k T/N, k = 0 … N (so both ends of the run are included;
        the signal is T-periodic). The input is meant to be linearly interpolated between samples
        (first-order hold), as :func:`railtune.lti.pwl_response` does.
        """
        if isinstance(seed, np.random.Generator):
            rng = seed
        else:
            rng = np.random.default_rng(check_int("seed", seed, 0))
        length_m = check_positive("length_m", length_m, "m")
        amplitudes = check_choice("amplitudes", amplitudes, ("gaussian", "random_phase"))
        lo, hi = self.band_hz
        dt = 1.0 / (10.0 * hi) if dt is None else check_positive("dt", dt, "s")
        T = length_m / self.speed
        df = 1.0 / T
        if dt > 1.0 / (2.0 * hi):
            raise ParameterError("dt", dt, f"a step <= 1/(2 f_hi) = {1.0 / (2.0 * hi):g} s (Nyquist)")
        N = int(np.ceil(T / dt))
        N += N % 2
        k = np.arange(N // 2 + 1)
        f = k * df
        # each harmonic carries the exact band power of its bin [f_k − Δf/2, f_k + Δf/2] ∩ band
        a = np.clip(f - 0.5 * df, lo, hi)
        b = np.clip(f + 0.5 * df, lo, hi)
        keep = (b > a) & (k > 0) & (k < N // 2)
        if not np.any(keep):
            raise ParameterError("length_m", length_m, f"a run long enough to hold a harmonic in {self.band_hz} Hz",
                                 f"harmonic spacing v/L = {df:g} Hz")
        var = np.zeros(len(f))
        var[keep] = 2.0 * self._bin_variance(a[keep], b[keep])   # E|c_k|² = 2∫S_y0 df
        if amplitudes == "gaussian":
            c = (rng.standard_normal(len(f)) + 1j * rng.standard_normal(len(f))) * np.sqrt(var / 2.0)
        else:
            c = np.sqrt(var) * np.exp(2j * np.pi * rng.random(len(f)))
        # y(t_n) = Re Σ c_k e^{j2π k n/N} = irfft(X)[n] with X_k = N c_k / 2
        X = 0.5 * N * c
        y = np.fft.irfft(X, n=N)
        yd = np.fft.irfft(X * (2j * np.pi * f), n=N)
        t = np.arange(N + 1) * (T / N)
        return LateralRealisation(t, np.append(y, y[0]), np.append(yd, yd[0]))
