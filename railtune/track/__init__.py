"""Track inputs: deterministic profiles and stochastic irregularity spectra (knows nothing of vehicles)."""

from railtune.track.curve import CURVE_SIGNALS, CurveProfile
from railtune.track.irregularity import VerticalIrregularity
from railtune.track.lateral import LateralIrregularity, LateralRealisation
from railtune.track.profiles import GradientProfile
from railtune.track.spectra import TRACK_SPECTRA, MeasuredTrack, TrackRealisation, TrackSpectrum

__all__ = ["GradientProfile", "VerticalIrregularity", "CurveProfile", "CURVE_SIGNALS", "LateralIrregularity",
           "LateralRealisation", "TRACK_SPECTRA", "TrackSpectrum", "TrackRealisation", "MeasuredTrack"]
