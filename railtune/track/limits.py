"""Validity limits shared by the track inputs (one declaration for every speed parameter)."""

__all__ = ["MAX_SPEED_M_S", "MIN_SPEED_M_S"]

#: The highest vehicle speed a track input accepts [m/s]: 3600 km/h, a factor 6 above the fastest railway (maglev,
#: 167 m/s); beyond it the spectra's wavelength mapping and the curve's time scales overflow (1e300 m/s did).
MAX_SPEED_M_S = 1000.0
#: The lowest [m/s]: 36 m/h. Below it the track's time scales collapse against the vehicle's (1e-30 m/s made the
#: gradient a step of 1e-32 s whose peak search never ended, 1e-300 m/s overflowed the side view's delays).
MIN_SPEED_M_S = 0.01
