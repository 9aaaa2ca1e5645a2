"""Thin, fast LTI helpers on NumPy arrays (knows nothing of vehicles, track or papers)."""

from railtune.lti.damping import damping_ratios, min_damping
from railtune.lti.freqresp import default_omega, freqresp, freqresp_batch
from railtune.lti.margins import (
    DiskMargins,
    Margins,
    all_crossovers,
    bandwidth_from_sensitivity,
    disk_margins,
    loop_margins,
    sensitivity_peak,
)
from railtune.lti.norms import h2_norm, hinf_peak
from railtune.lti.statespace import StateSpace, connect, feedback, parallel, series
from railtune.lti.timeresp import PeakResult, foh_matrices, modal_form, peak_abs_output, pwl_response
from railtune.lti.zpk import zpk_freqresp, zpk_to_ss

__all__ = [
    "StateSpace", "connect", "feedback", "parallel", "series",
    "freqresp", "freqresp_batch", "default_omega",
    "h2_norm", "hinf_peak",
    "Margins", "loop_margins", "all_crossovers", "bandwidth_from_sensitivity", "sensitivity_peak",
    "DiskMargins", "disk_margins",
    "damping_ratios", "min_damping",
    "foh_matrices", "pwl_response", "peak_abs_output", "PeakResult", "modal_form",
    "zpk_freqresp", "zpk_to_ss",
]
