"""Vertical track irregularity at speed v: the A_r/n² spectrum of fo-skyhook-2018 §3.2 by default, or any vertical
spectrum of the catalogue (:mod:`railtune.track.spectra`: ORE B176, FRA classes), as white noise of level S₀
through an exact shaping filter."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from railtune.errors import ParameterError, check_int, check_positive
from railtune.lti import StateSpace
from railtune.params import param, validate_fields
from railtune.track.limits import MAX_SPEED_M_S, MIN_SPEED_M_S
from railtune.track.spectra import SIDEDNESS, TRACK_SPECTRA, TrackSpectrum

__all__ = ["VerticalIrregularity"]


@dataclass(frozen=True)
class VerticalIrregularity:
    """Vertical track irregularity; by default the spatial displacement PSD A_r/n² [m²/(cycle/m)].

    With n the spatial frequency [cycle/m] and f = n·v the temporal frequency, the one-sided temporal
    displacement PSD is A_r v/f² [m²/Hz] and the track *velocity* PSD is white:
    S_ż(f) = (2πf)² A_r v / f² = 4π² A_r v [(m/s)²/Hz] (5.43e-4 at 55 m/s, A_r = 2.5e-7). Another ``track``
    (ORE B176, FRA class) makes the velocity white noise of level :attr:`velocity_psd_level` through
    :attr:`velocity_shaping` (exact, :meth:`railtune.track.spectra.TrackSpectrum.velocity_shaping`).

    Parameters
    ----------
    A_r : float
        Track roughness factor [m] (paper: 2.5e-7, typical mainline), > 0.
    speed : float
        Vehicle speed [m/s], > 0.
    """

    A_r: float = param(2.5e-7, "m", "track roughness factor of A_r/n^2 (typical mainline)",
                       source="fo-skyhook-2018 §3.2", low=0.0, low_open=True, high=1.0,
                       note="1 m is 10^6 times the paper's track: beyond it the comfort statistics overflow")
    speed: float = param(55.0, "m/s", "vehicle speed", source="fo-skyhook-2018 §3.2",
                         low=MIN_SPEED_M_S, high=MAX_SPEED_M_S)
    track: str = param("ar-n2", "-", "vertical track spectrum (A_r/n^2, ORE B176 low/high, FRA class 1-6)",
                       source="track-spectra.md", kind="choice", choices=tuple(TRACK_SPECTRA),
                       aliases=("spectrum",))
    track_sidedness: str = param("one", "-", "reading of the published track spectrum: one-sided G or two-sided S "
                                 "(G = 2S)", source="track-spectra.md §0", kind="choice", choices=SIDEDNESS)

    def __post_init__(self) -> None:
        validate_fields(self)

    @property
    def spectrum(self) -> TrackSpectrum:
        """The track spectrum (vertical direction) with this roughness and sidedness."""
        return TrackSpectrum(self.track, "vertical", self.track_sidedness, self.A_r)

    @property
    def white(self) -> bool:
        """True when the track velocity is white (``ar-n2``): no shaping filter."""
        return self.track == "ar-n2"

    @property
    def velocity_psd_level(self) -> float:
        """One-sided level S₀ [(m/s)²/Hz] of the white noise behind the track velocity (4π² A_r v for ar-n2)."""
        return self.spectrum.velocity_shaping(self.speed)[0]

    @property
    def velocity_shaping(self) -> StateSpace | None:
        """H(s) from the white noise (level :attr:`velocity_psd_level`) to the track velocity; None: white."""
        return None if self.white else self.spectrum.velocity_shaping(self.speed)[1]

    def velocity_psd(self, f_hz: np.ndarray) -> np.ndarray:
        """One-sided track-velocity PSD [(m/s)²/Hz] at temporal frequencies f [Hz]."""
        if self.white:
            return np.full(np.shape(f_hz), self.velocity_psd_level)
        return self.spectrum.velocity_psd(f_hz, self.speed)

    def require_white(self, what: str) -> None:
        """Refuse a shaped track where ``what`` needs a white track velocity (one line naming both)."""
        if not self.white:
            raise ParameterError("track", self.track, f"ar-n2 for {what} (other tracks: a rational approximant, "
                                 "approx=oustaloup, or the frequency-domain metrics)")

    def white_sequence(self, seed: int | np.random.Generator, n: int, dt: float) -> np.ndarray:
        """``n`` samples of the white noise behind the track velocity (one-sided level :attr:`velocity_psd_level`),
        each held over ``dt`` [s]: independent normal values of variance S₀/(2 dt). For ``ar-n2`` this *is* the
        track velocity; another track's velocity is this sequence through :attr:`velocity_shaping` (time runs
        put the filter in series with the vehicle and step both exactly). ``seed``: an int or a Generator."""
        rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(check_int("seed", seed, 0))
        n = check_int("n", n, 1)
        dt = check_positive("dt", dt, "s")
        return rng.standard_normal(n) * np.sqrt(self.velocity_psd_level / (2.0 * dt))

    def velocity_sequence(self, seed: int | np.random.Generator, n: int, dt: float) -> np.ndarray:
        """``n`` samples of the track velocity [m/s], each held over ``dt`` [s] (zero-order hold): independent
        normal values of variance S₀/(2 dt), so the held signal's one-sided PSD is S₀ sinc²(f dt) — the white
        4π² A_r v up to the hold's roll-off (the profile is piecewise linear in x with steps v dt: A_r/n² at
        wavelengths much longer than v dt). ``seed``: an int or a :class:`numpy.random.Generator`."""
        self.require_white("held white velocity sequences")
        return self.white_sequence(seed, n, dt)

    def displacement_psd(self, f_hz: np.ndarray) -> np.ndarray:
        """One-sided temporal displacement PSD [m²/Hz] (A_r v / f² for ar-n2)."""
        f = np.asarray(f_hz, float)
        if self.white and self.track_sidedness == "one":
            return self.A_r * self.speed / f ** 2
        return self.spectrum.displacement_psd(f, self.speed)
