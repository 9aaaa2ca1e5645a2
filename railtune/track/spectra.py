"""A catalogue of track irregularity spectra, their temporal forms at speed v, and seeded realisations.

Conventions (``shared/reference/track-spectra.md`` §0): Ω [rad/m] = 2πn, n [cycle/m] = 1/λ; one-sided spectra
(variance = ∫₀^∞ G) unless ``sidedness="two"``, which reads the published formula as a two-sided S and doubles
it (G = 2S; public generators disagree by exactly this √2 in amplitude). G_n(n) = 2π G_Ω(2πn); at speed v,
f = v n and the temporal displacement PSD is G_f(f) = G_n(f/v)/v [m²/Hz]; velocity ×(2πf)², acceleration
×(2πf)⁴.

Every spectrum of the catalogue is rational in Ω, so the track *velocity* at speed v is white noise of one-sided
level S₀ through an exact shaping filter H(s) (:meth:`TrackSpectrum.velocity_shaping`), and ride quality stays
an exact H2 norm (Lyapunov) for every track:

* ``ar-n2`` — G_n = A_r/n² (fo-skyhook-2018 §3.2): H = 1, S₀ = 4π² A_r v (white velocity);
* ``ore-b176-low|high`` — G_Ω = A Ω_c²/[(Ω² + Ω_r²)(Ω² + Ω_c²)] (ORE B176, 1989; the "German" spectrum of
  four independent codes): H = s/[(s + vΩ_r)(s + vΩ_c)], S₀ = 2π A Ω_c² v³;
* ``fra-class-1`` … ``fra-class-6`` — G_Ω = k A Ω_c²/[Ω²(Ω² + Ω_c²)], k = 0.25, A in cm²·rad/m (US FRA via
  Garg & Dukkipati 1984): H = 1/(s + vΩ_c), S₀ = 2π k A Ω_c² v³.

(For ORE: ω²G_f = (2π/v) A Ω_c² v⁴ ω²/[(ω² + v²Ω_r²)(ω² + v²Ω_c²)]; FRA likewise.) A_r/n² and FRA grow without
bound at long wavelengths (a pole at Ω = 0): their displacement variance exists only over a wavelength band, and
realisations are high-passed at λ_max.

Realisations (§5 a): random-phase cosines z(x) = Σ a_k cos(Ω_k x + φ_k), Ω_k = kΔΩ, ΔΩ = 2π/L, a_k = √(2 G_Ω(Ω_k)
ΔΩ), φ_k ~ U(0, 2π) from ``numpy.random.default_rng(seed)``, for the Ω_k in [2π/λ_max, 2π/λ_min]. Over one
period L its mean square is Σ a_k²/2 exactly, for any seed; that sum is the midpoint rule of the band integral
(0.06 % from it for ORE low over 1200 m and 1–100 m).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from railtune.errors import ParameterError, check_choice, check_int, check_positive
from railtune.lti import StateSpace

__all__ = ["TRACK_SPECTRA", "SIDEDNESS", "TrackSpectrum", "TrackRealisation", "MeasuredTrack"]

_FRA = {  # class: (A_v sourced, 2 codes; A_a recalled) [cm²·rad/m]
    1: (1.2107, 3.3634), 2: (1.0181, 1.2107), 3: (0.6816, 0.4128), 4: (0.5376, 0.3027), 5: (0.2095, 0.0762),
    6: (0.0339, 0.0339)}

#: name → form, constants [SI: m·rad for A of ORE/FRA, m for A_r], source and confidence per direction.
TRACK_SPECTRA: dict[str, dict] = {
    "ar-n2": {"form": "ar", "vertical": None, "source": "fo-skyhook-2018 §3.2 (A_r from the scenario, default "
              "2.5e-7 m)", "confidence": {"vertical": "verified"}},
    "ore-b176-low": {"form": "ore", "Omega_c": 0.8246, "Omega_r": 0.0206, "vertical": 4.032e-7, "alignment": 2.119e-7,
                     "source": "ORE B176 RP1 (1989), low irregularity; shared/reference/track-spectra.md §1",
                     "confidence": {"vertical": "sourced (4+ codes)", "alignment": "sourced"}},
    "ore-b176-high": {"form": "ore", "Omega_c": 0.8246, "Omega_r": 0.0206, "vertical": 1.080e-6,
                      "alignment": 6.125e-7,
                      "source": "ORE B176 RP1 (1989), high irregularity; shared/reference/track-spectra.md §1",
                      "confidence": {"vertical": "sourced (4+ codes)", "alignment": "sourced"}},
    **{f"fra-class-{c}": {"form": "fra", "Omega_c": 0.8245, "k": 0.25, "vertical": av * 1e-4, "alignment": aa * 1e-4,
                          "source": f"US FRA class {c} (Garg & Dukkipati 1984, via TTB-2D/Berawi); "
                                    "shared/reference/track-spectra.md §2",
                          "confidence": {"vertical": "sourced (2 codes)", "alignment": "recalled"}}
       for c, (av, aa) in _FRA.items()},
}

SIDEDNESS = ("one", "two")


@dataclass(frozen=True)
class TrackRealisation:
    """One seeded realisation: distance x [m], irregularity z [m] and its slope dz/dx [-] at x."""

    x_m: np.ndarray
    z_m: np.ndarray
    slope: np.ndarray
    band_variance_m2: float           # the analytic variance between the band edges
    period_variance_m2: float         # Σ a_k²/2, the realisation's exact mean square over one period

    def velocity(self, speed: float) -> tuple[np.ndarray, np.ndarray]:
        """(t [s], ż [m/s]) = (x/v, v dz/dx) at ``speed`` [m/s]."""
        v = check_positive("speed", speed, "m/s")
        return self.x_m / v, v * self.slope


@dataclass(frozen=True)
class TrackSpectrum:
    """One spectrum of :data:`TRACK_SPECTRA` in one direction (module docstring).

    Parameters
    ----------
    name : str
        A key of :data:`TRACK_SPECTRA`.
    direction : str
        ``"vertical"`` (profile) or ``"alignment"`` (lateral); ``ar-n2`` is vertical only.
    sidedness : str
        ``"one"`` (default: the formula is a one-sided G) or ``"two"`` (a two-sided S: G = 2S).
    A_r : float
        Roughness factor of ``ar-n2`` [m] (fo-skyhook-2018: 2.5e-7).
    """

    name: str = "ar-n2"
    direction: str = "vertical"
    sidedness: str = "one"
    A_r: float = 2.5e-7

    def __post_init__(self) -> None:
        check_choice("track", self.name, tuple(TRACK_SPECTRA))
        check_choice("direction", self.direction, ("vertical", "alignment"))
        check_choice("track_sidedness", self.sidedness, SIDEDNESS)
        if TRACK_SPECTRA[self.name].get(self.direction, 0) is None and self.name != "ar-n2":
            raise ParameterError("direction", self.direction, f"a direction {self.name} defines")
        if self.name == "ar-n2" and self.direction != "vertical":
            raise ParameterError("direction", self.direction, "vertical (ar-n2 is a vertical profile spectrum)")
        check_positive("A_r", self.A_r, "m")

    @property
    def _spec(self) -> dict:
        return TRACK_SPECTRA[self.name]

    @property
    def _factor(self) -> float:
        return 2.0 if self.sidedness == "two" else 1.0

    @property
    def amplitude(self) -> float:
        """A [m·rad] of the ORE/FRA form (A_r [m] for ``ar-n2``), times 2 for a two-sided reading."""
        a = self.A_r if self.name == "ar-n2" else self._spec[self.direction]
        return self._factor * a

    @property
    def source(self) -> str:
        return self._spec["source"]

    @property
    def confidence(self) -> str:
        return self._spec["confidence"][self.direction]

    def psd_omega(self, omega_rad_m: np.ndarray) -> np.ndarray:
        """One-sided spatial displacement PSD G_Ω(Ω) [m²/(rad/m)]."""
        W = np.asarray(omega_rad_m, float)
        s, A = self._spec, self.amplitude
        if s["form"] == "ar":          # G_n = A_r/n², G_Ω(Ω) = G_n(Ω/2π)/2π = 2π A_r/Ω²
            return 2.0 * np.pi * A / W ** 2
        if s["form"] == "ore":
            wc, wr = s["Omega_c"], s["Omega_r"]
            return A * wc ** 2 / ((W ** 2 + wr ** 2) * (W ** 2 + wc ** 2))
        wc = s["Omega_c"]
        return s["k"] * A * wc ** 2 / (W ** 2 * (W ** 2 + wc ** 2))

    def psd_n(self, n_cycle_m: np.ndarray) -> np.ndarray:
        """One-sided spatial displacement PSD G_n(n) = 2π G_Ω(2πn) [m²/(cycle/m)]."""
        return 2.0 * np.pi * self.psd_omega(2.0 * np.pi * np.asarray(n_cycle_m, float))

    def displacement_psd(self, f_hz: np.ndarray, speed: float) -> np.ndarray:
        """Temporal displacement PSD G_f(f) = G_n(f/v)/v [m²/Hz] at speed v [m/s]."""
        v = check_positive("speed", speed, "m/s")
        return self.psd_n(np.asarray(f_hz, float) / v) / v

    def velocity_psd(self, f_hz: np.ndarray, speed: float) -> np.ndarray:
        """Temporal velocity PSD (2πf)² G_f(f) [(m/s)²/Hz]."""
        f = np.asarray(f_hz, float)
        return (2.0 * np.pi * f) ** 2 * self.displacement_psd(f, speed)

    def band_variance(self, lambda_min_m: float, lambda_max_m: float) -> float:
        """Displacement variance [m²] between wavelengths λ_min and λ_max (closed forms, track-spectra.md)."""
        lo = check_positive("lambda_min_m", lambda_min_m, "m")
        hi = check_positive("lambda_max_m", lambda_max_m, "m")
        if hi <= lo:
            raise ParameterError("lambda_max_m", hi, f"> lambda_min_m = {lo:g} m")
        w1, w2 = 2.0 * np.pi / hi, 2.0 * np.pi / lo
        s, A = self._spec, self.amplitude
        if s["form"] == "ar":
            return A * (hi - lo)                       # ∫ A_r/n² dn over [1/λ_max, 1/λ_min]
        if s["form"] == "ore":
            wc, wr = s["Omega_c"], s["Omega_r"]
            F = lambda w: np.arctan(w / wr) / wr - np.arctan(w / wc) / wc  # noqa: E731
            return float(A * wc ** 2 / (wc ** 2 - wr ** 2) * (F(w2) - F(w1)))
        wc = s["Omega_c"]
        F = lambda w: -1.0 / w - np.arctan(w / wc) / wc  # noqa: E731
        return float(s["k"] * A * (F(w2) - F(w1)))

    def velocity_shaping(self, speed: float) -> tuple[float, StateSpace | None]:
        """(S₀ [(m/s)²/Hz], H) such that the track velocity at ``speed`` is white noise of one-sided level S₀
        through H(s) (``None``: white, H = 1) — exact, module docstring."""
        v = check_positive("speed", speed, "m/s")
        s, A = self._spec, self.amplitude
        if s["form"] == "ar":
            return 4.0 * np.pi ** 2 * A * v, None
        wc = s["Omega_c"]
        if s["form"] == "ore":
            wr = s["Omega_r"]
            H = StateSpace.from_zpk([0.0], [-v * wr, -v * wc], 1.0, input="w", output="zr_dot")
            return 2.0 * np.pi * A * wc ** 2 * v ** 3, H
        H = StateSpace.from_zpk([], [-v * wc], 1.0, input="w", output="zr_dot")
        return 2.0 * np.pi * s["k"] * A * wc ** 2 * v ** 3, H

    def realisation(self, seed: int | np.random.Generator, length_m: float, ds_m: float, lambda_min_m: float = 1.0,
                    lambda_max_m: float = 100.0) -> TrackRealisation:
        """Seeded random-phase realisation over [0, L) sampled every ``ds_m`` (module docstring)."""
        rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(check_int("seed", seed, 0))
        L = check_positive("length_m", length_m, "m")
        ds = check_positive("ds_m", ds_m, "m")
        lo = check_positive("lambda_min_m", lambda_min_m, "m")
        hi = check_positive("lambda_max_m", lambda_max_m, "m")
        if ds >= lo / 2.0:
            raise ParameterError("ds_m", ds, f"< lambda_min_m/2 = {lo / 2:g} m (sample the shortest wavelength)")
        if hi > L:
            raise ParameterError("lambda_max_m", hi, f"<= length_m = {L:g} m (one period holds the longest wave)")
        k = np.arange(int(np.ceil(L / hi - 1e-9)), int(np.floor(L / lo + 1e-9)) + 1)
        dW = 2.0 * np.pi / L
        W = k * dW
        a = np.sqrt(2.0 * self.psd_omega(W) * dW)
        phi = rng.uniform(0.0, 2.0 * np.pi, k.size)
        N = int(round(L / ds))
        x = np.arange(N) * (L / N)
        X = np.zeros(N // 2 + 1, complex)
        X[k] = N * a * np.exp(1j * phi) / 2.0
        z = np.fft.irfft(X, n=N)
        Xd = np.zeros_like(X)
        Xd[k] = 1j * W * X[k]
        slope = np.fft.irfft(Xd, n=N)
        return TrackRealisation(x, z, slope, self.band_variance(lo, hi), float(np.sum(a ** 2) / 2.0))


@dataclass(frozen=True)
class MeasuredTrack:
    """Measured track geometry: irregularity z [m] on a uniform distance grid x [m] (from a CSV file)."""

    x_m: np.ndarray
    z_m: np.ndarray

    @classmethod
    def from_csv(cls, path: str | os.PathLike[str], distance: str, irregularity: str, units: str = "mm",
                 spacing_m: float | None = None) -> MeasuredTrack:
        """Read ``distance`` [m] and ``irregularity`` [``units``: mm or m] columns; checks finite values and
        strictly increasing distance; resamples linearly onto a uniform grid (the median spacing unless
        ``spacing_m`` is given); removes the mean."""
        p = Path(path)
        if not p.is_file():
            raise ParameterError("track_file", str(p), "an existing CSV file")
        units = check_choice("track_units", units, ("mm", "m"))
        import pandas as pd  # here, not at the top: pandas costs ~0.11 s of every command's start-up (issue 20)

        try:
            df = pd.read_csv(p, usecols=[distance, irregularity])
        except ValueError as exc:
            raise ParameterError(f"{p.name}: columns", f"{distance}, {irregularity}", str(exc)[:120]) from None
        x = df[distance].to_numpy(float)
        z = df[irregularity].to_numpy(float) * (1e-3 if units == "mm" else 1.0)
        for col, v in ((distance, x), (irregularity, z)):
            if not np.all(np.isfinite(v)):
                i = int(np.flatnonzero(~np.isfinite(v))[0])
                raise ParameterError(f"{p.name}: column {col}", f"non-finite value at data row {i + 1}",
                                     "finite numbers")
        if x.size < 2 or np.any(np.diff(x) <= 0):
            raise ParameterError(f"{p.name}: column {distance}", "not strictly increasing", "increasing distances")
        dx = float(np.median(np.diff(x))) if spacing_m is None else check_positive("spacing_m", spacing_m, "m")
        grid = x[0] + np.arange(int(np.floor((x[-1] - x[0]) / dx + 1e-9)) + 1) * dx
        zg = np.interp(grid, x, z)
        return cls(grid - grid[0], zg - zg.mean())

    def velocity(self, speed: float) -> tuple[np.ndarray, np.ndarray]:
        """(t [s], ż [m/s]) at ``speed`` [m/s]: central differences of z on the grid, times v."""
        v = check_positive("speed", speed, "m/s")
        return self.x_m / v, v * np.gradient(self.z_m, self.x_m)

    def velocity_sequence(self, speed: float, n: int, dt: float) -> np.ndarray:
        """ż at t_k = k Δt, k = 0 … n − 1 (linear between the grid's samples), for a time run held over Δt; the
        track must be long enough: n Δt ≤ its length / v."""
        t, zd = self.velocity(speed)
        n = check_int("n", n, 1)
        dt = check_positive("dt", dt, "s")
        if (n - 1) * dt > t[-1] + 1e-9:
            raise ParameterError("duration_s", round(n * dt, 6), f"at most {t[-1]:g} s: the measured track's "
                                 f"{self.x_m[-1]:g} m at {speed:g} m/s (the side view also needs its wheelbase)")
        return np.interp(np.arange(n) * dt, t, zd)
