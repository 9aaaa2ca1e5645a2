"""EN 12299 indices from acceleration time histories, streamed block by block in bounded memory.

:class:`ComfortAccumulator` takes uniformly sampled channels at an integer rate fs [Hz], weights each causally
with its digital filter (:func:`railtune.comfort.weighting.weighting_sos`, states carried across blocks, never
``filtfilt``), and keeps only per-hop statistics: the sum of squares of every weighted channel over hops of
0.1 s (exact partition of the samples, fs·0.1 need not be an integer), the extrema of the P_DE lateral signal,
and a Welch average of the weighted spectra. Everything in :mod:`railtune.comfort.en12299` follows from those:
5-s r.m.s. values are sums of 50 hops, C_C(t) is the 5-s sliding r.m.s. at every hop end, P_DE(t) uses the
2-s window of 20 hops ending there. Memory is O(duration / 0.1 s), independent of fs.

Channels (EN 12299 positions, :data:`CHANNELS`): ``xp``, ``yp``, ``zp`` floor (W_d, W_d, W_b); ``ya``, ``za``
seat pan (W_d, W_b); ``xd`` seat back (W_c). Any subset may be given; an index whose inputs are missing is
``None``, except that N_MV and N_VD count a missing floor axis as zero with a warning (a vehicle model without
lateral motion, a one-axis record).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from railtune._scipy_lazy import sosfilt, sosfilt_zi
from railtune.comfort.en12299 import (
    PDE_CONSTANTS,
    PERCENTILE_METHODS,
    WINDOW_S,
    ZONE_WINDOWS,
    comfort_class,
    n_mv,
    n_va,
    n_vd,
    p_de,
    window_percentile,
)
from railtune.comfort.pct import PCT_CONSTANTS, PctWindows
from railtune.comfort.weighting import WEIGHTINGS, weighting_sos
from railtune.errors import ParameterError, check_choice, check_int

__all__ = ["CHANNELS", "ComfortAccumulator", "ComfortResult", "ZoneResult"]

#: Channel → (position, axis, weighting) of EN 12299.
CHANNELS: dict[str, tuple[str, str, str]] = {
    "xp": ("floor", "x", "en12299_wd"), "yp": ("floor", "y", "en12299_wd"), "zp": ("floor", "z", "en12299_wb"),
    "ya": ("seat pan", "y", "en12299_wd"), "za": ("seat pan", "z", "en12299_wb"),
    "xd": ("seat back", "x", "en12299_wc"),
}

HOPS_PER_S = 10
_HOPS_PER_WINDOW = int(round(WINDOW_S * HOPS_PER_S))
PDE_WINDOW_S = 2.0
PSD_SEGMENT_S = 20.0


@dataclass(frozen=True)
class ZoneResult:
    """One 5-min evaluation zone: its windows' percentiles [m/s²] and indices."""

    index: int
    t_start_s: float
    t_end_s: float
    n_windows: int
    p95: dict[str, float]
    p50: dict[str, float]
    n_mv: float
    n_va: float | None
    n_vd: float
    classification: str


@dataclass(frozen=True)
class ComfortResult:
    """Everything :class:`ComfortAccumulator` computed (``to_json`` gives the public keys)."""

    fs_hz: float
    duration_s: float
    channels: tuple[str, ...]
    window_start_s: np.ndarray
    window_rms: dict[str, np.ndarray]
    zones: tuple[ZoneResult, ...]
    cc_time_s: np.ndarray
    cc: dict[str, np.ndarray]
    pde_time_s: np.ndarray
    pde: np.ndarray | None
    p_ct: dict[str, float] | None
    psd_f_hz: np.ndarray
    psd: dict[str, np.ndarray]
    options: dict
    warnings: tuple[str, ...] = field(default=())

    @property
    def n_mv(self) -> float:
        """N_MV of the worst zone."""
        return max(z.n_mv for z in self.zones)

    def to_json(self) -> dict:
        """The indices under their public JSON keys (``n_mv`` etc., issue 14) plus per-zone detail."""
        worst = max(self.zones, key=lambda z: z.n_mv)
        n_vas = [z.n_va for z in self.zones if z.n_va is not None]

        def cc_max(ch: str) -> float | None:
            v = self.cc.get(ch)
            return float(np.max(v)) if v is not None and v.size else None

        return {
            "n_mv": worst.n_mv,
            "n_va": max(n_vas) if n_vas else None,
            "n_vd": max(z.n_vd for z in self.zones),
            "cc_x_max": cc_max("xp"), "cc_y_max": cc_max("yp"), "cc_z_max": cc_max("zp"),
            "p_de_max": float(np.max(self.pde)) if self.pde is not None and self.pde.size else None,
            "p_ct": self.p_ct,
            "classification": worst.classification,
            "duration_s": self.duration_s, "fs_hz": self.fs_hz, "channels": list(self.channels),
            "n_windows": int(self.window_start_s.size),
            "zones": [{"index": z.index, "t_start_s": z.t_start_s, "t_end_s": z.t_end_s, "n_windows": z.n_windows,
                       "n_mv": z.n_mv, "n_va": z.n_va, "n_vd": z.n_vd, "classification": z.classification,
                       "p95_m_s2": z.p95, "p50_m_s2": z.p50} for z in self.zones],
            "options": self.options,
            "warnings": list(self.warnings),
        }


class _Welch:
    """Streaming Welch average (Hann, 50 % overlap) of one signal, one-sided PSD [unit²/Hz]."""

    def __init__(self, fs: float, nperseg: int) -> None:
        self.fs, self.n = fs, nperseg
        self.win = np.hanning(nperseg + 2)[1:-1]
        self.scale = 1.0 / (fs * np.sum(self.win ** 2))
        self.buf = np.zeros(0)
        self.acc = np.zeros(nperseg // 2 + 1)
        self.count = 0

    def feed(self, x: np.ndarray) -> None:
        self.buf = np.concatenate([self.buf, x])
        step = self.n // 2
        while self.buf.size >= self.n:
            seg = self.buf[:self.n]
            spec = np.abs(np.fft.rfft((seg - seg.mean()) * self.win)) ** 2 * self.scale
            spec[1:-1 if self.n % 2 == 0 else None] *= 2.0
            self.acc += spec
            self.count += 1
            self.buf = self.buf[step:]

    def result(self) -> np.ndarray:
        return self.acc / self.count if self.count else self.acc


class ComfortAccumulator:
    """Stream blocks of uniformly sampled accelerations [m/s²] and get every EN 12299 index (module docstring).

    Parameters
    ----------
    fs : int
        Sampling rate [Hz], an integer ≥ 40 (resample first otherwise).
    channels : sequence of str
        Which of :data:`CHANNELS` will be fed.
    method : str
        Digital weighting method, ``"matched"`` (default) or ``"bilinear"`` (:mod:`railtune.lti.discretise`).
    wb : str
        W_b variant for the vertical channels: ``"en12299_wb"`` (default) or ``"en12299_wb_iso"``.
    percentile_method : str
        Percentile rule (:data:`railtune.comfort.en12299.PERCENTILE_METHODS`).
    pde_constants : (a, b, c)
        P_DE constants (default recalled, low confidence).
    lateral_prefilter : str
        Weighting applied to the lateral floor acceleration before the P_DE and P_CT peaks (default
        ``"en12299_wp"``; EN 12299's pre-filters are unconfirmed, ``shared/reference/en12299.md`` §5–7;
        ``"none"`` for the raw signal).
    transitions : sequence of (start, end) [s]
        Curve transitions for P_CT (needs channel ``yp`` and ``roll_rate`` blocks [rad/s]).
    """

    def __init__(self, fs: int, channels: Sequence[str], method: str = "matched", wb: str = "en12299_wb",
                 percentile_method: str = "linear", pde_constants: Sequence[float] = PDE_CONSTANTS,
                 lateral_prefilter: str = "en12299_wp", transitions: Sequence[tuple[float, float]] = ()) -> None:
        self.fs = check_int("fs", fs, 40)
        chans = tuple(dict.fromkeys(check_choice("channel", c, tuple(CHANNELS)) for c in channels))
        if not chans:
            raise ParameterError("channels", "none", "at least one of " + ", ".join(CHANNELS))
        self.channels = chans
        wb = check_choice("wb", wb, ("en12299_wb", "en12299_wb_iso"))
        self.percentile_method = check_choice("percentile_method", percentile_method, PERCENTILE_METHODS)
        if len(pde_constants) != 3 or not all(np.isfinite(float(c)) for c in pde_constants):
            raise ParameterError("pde_constants", tuple(pde_constants), "three finite numbers (a, b, c)")
        self.pde_constants = tuple(float(c) for c in pde_constants)
        lateral_prefilter = check_choice("lateral_prefilter", lateral_prefilter, WEIGHTINGS)
        self.options = {"weighting_method": method, "wb": wb, "percentile_method": self.percentile_method,
                        "pde_constants": list(self.pde_constants), "lateral_prefilter": lateral_prefilter,
                        "window_s": WINDOW_S, "zone_windows": ZONE_WINDOWS, "hop_s": 1.0 / HOPS_PER_S}
        self._sos, self._zi = {}, {}
        for ch in chans:
            name = CHANNELS[ch][2]
            self._sos[ch] = weighting_sos(wb if name == "en12299_wb" else name, self.fs, method)
            self._zi[ch] = None
        self._pde = "yp" in chans
        if self._pde:
            self._pde_sos = weighting_sos(lateral_prefilter, self.fs, method)
            self._pde_zi = None
        self._transitions = [(float(a), float(b)) for a, b in transitions]
        for a, b in self._transitions:
            if not b > a:
                raise ParameterError("transition", f"{a:g}:{b:g}", "START:END with END > START (s)")
        if self._transitions and "yp" not in chans:
            raise ParameterError("transitions", len(self._transitions), "a lateral floor channel (yp) for P_CT")
        self._pct_samples: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        self._n = 0
        self._sumsq = {ch: np.zeros(0) for ch in chans}
        self._counts = np.zeros(0)
        self._hmax = np.zeros(0)
        self._hmin = np.zeros(0)
        nper = 1 << int(np.ceil(np.log2(PSD_SEGMENT_S * self.fs)))
        self._welch = {ch: _Welch(self.fs, nper) for ch in chans}

    def _binned(self, acc: np.ndarray, bins: np.ndarray, values: np.ndarray, n_bins: int) -> np.ndarray:
        if acc.size < n_bins:
            acc = np.concatenate([acc, np.zeros(n_bins - acc.size)])
        acc += np.bincount(bins, weights=values, minlength=n_bins)[:n_bins]
        return acc

    def feed(self, block: Mapping[str, np.ndarray], roll_rate: np.ndarray | None = None) -> None:
        """Add the next samples of every channel (equal lengths, m/s²; ``roll_rate`` [rad/s] for P_CT)."""
        lengths = {ch: np.asarray(block[ch]).shape for ch in self.channels if ch in block}
        missing = [ch for ch in self.channels if ch not in block]
        if missing:
            raise ParameterError("block", ", ".join(missing), "every channel given to the accumulator")
        m = next(iter(lengths.values()))[0]
        if any(s != (m,) for s in lengths.values()):
            raise ParameterError("block", str(lengths), "1-D arrays of one length")
        if m == 0:
            return
        idx = self._n + np.arange(m)
        bins = (idx * HOPS_PER_S) // self.fs
        n_bins = int(bins[-1]) + 1
        bins = bins.astype(np.intp)
        self._counts = self._binned(self._counts, bins, np.ones(m), n_bins)
        if self._n == 0:   # filters start in the steady state of the first sample (gravity, offsets)
            for ch in self.channels:
                self._zi[ch] = sosfilt_zi(self._sos[ch]) * float(block[ch][0])
            if self._pde:
                self._pde_zi = sosfilt_zi(self._pde_sos) * float(block["yp"][0])
        for ch in self.channels:
            y, self._zi[ch] = sosfilt(self._sos[ch], np.asarray(block[ch], float), zi=self._zi[ch])
            self._sumsq[ch] = self._binned(self._sumsq[ch], bins, y * y, n_bins)
            self._welch[ch].feed(y)
        if self._pde:
            lat, self._pde_zi = sosfilt(self._pde_sos, np.asarray(block["yp"], float), zi=self._pde_zi)
            hmax = np.full(n_bins, -np.inf)
            hmin = np.full(n_bins, np.inf)
            starts = np.concatenate([[0], np.flatnonzero(np.diff(bins)) + 1])   # bins are sorted
            hmax[bins[starts]] = np.maximum.reduceat(lat, starts)
            hmin[bins[starts]] = np.minimum.reduceat(lat, starts)
            old = self._hmax.size
            if old < n_bins:
                self._hmax = np.concatenate([self._hmax, np.full(n_bins - old, -np.inf)])
                self._hmin = np.concatenate([self._hmin, np.full(n_bins - old, np.inf)])
            self._hmax = np.maximum(self._hmax, hmax)
            self._hmin = np.minimum(self._hmin, hmin)
            if self._transitions:
                if roll_rate is None or np.shape(roll_rate) != (m,):
                    raise ParameterError("roll_rate", None if roll_rate is None else np.shape(roll_rate),
                                         f"{m} samples [rad/s] with every block (P_CT transitions given)")
                t = idx / self.fs
                keep = np.zeros(m, bool)
                for a, b in self._transitions:
                    keep |= (t >= a - 1.0 - 1.0 / self.fs) & (t <= b + 1.6 + 1.0 / self.fs)
                if keep.any():
                    self._pct_samples.append((t[keep], lat[keep], np.asarray(roll_rate, float)[keep]))
        self._n += m

    def result(self, warnings: Sequence[str] = ()) -> ComfortResult:
        """The indices of everything fed so far (needs at least one complete 5-s window)."""
        duration = self._n / self.fs
        n_win = int(self._n // (WINDOW_S * self.fs))
        if n_win < 1:
            raise ParameterError("duration", f"{duration:.3f} s", f"at least one {WINDOW_S:g}-s window")
        warn = list(warnings)
        full_hops = n_win * _HOPS_PER_WINDOW
        rms = {ch: np.sqrt(self._sumsq[ch][:full_hops].reshape(n_win, _HOPS_PER_WINDOW).sum(1)
                           / self._counts[:full_hops].reshape(n_win, _HOPS_PER_WINDOW).sum(1)) for ch in self.channels}
        if duration < ZONE_WINDOWS * WINDOW_S:
            warn.append(f"N_MV needs at least {ZONE_WINDOWS * WINDOW_S:g} s per EN 12299 (one zone); this record "
                        f"has {duration:.1f} s, so its percentiles rest on {n_win} window(s)")
        for ch in ("xp", "yp", "zp"):
            if ch not in self.channels:
                warn.append(f"no floor {CHANNELS[ch][1]} channel: counted as 0 in N_MV and N_VD")
        zones = []
        for k, start in enumerate(range(0, n_win, ZONE_WINDOWS)):
            sl = slice(start, min(start + ZONE_WINDOWS, n_win))
            p95, p50 = ({ch: window_percentile(rms[ch][sl], q, self.percentile_method) for ch in self.channels}
                        for q in (95.0, 50.0))
            nmv = n_mv(p95.get("xp", 0.0), p95.get("yp", 0.0), p95.get("zp", 0.0))
            nva = (n_va(p95["zp"], p95["ya"], p95["za"], p95["xd"])
                   if all(c in self.channels for c in ("zp", "ya", "za", "xd")) else None)
            nvd = n_vd(p50.get("xp", 0.0), p50.get("yp", 0.0), p50.get("zp", 0.0), p95.get("yp", 0.0))
            zones.append(ZoneResult(k, sl.start * WINDOW_S, sl.stop * WINDOW_S, sl.stop - sl.start, p95, p50,
                                    nmv, nva, nvd, comfort_class(nmv)))
        # continuous comfort: 5-s sliding r.m.s. at every hop end from t = 5 s
        n_hops = self._counts.size
        cs_n = np.concatenate([[0.0], np.cumsum(self._counts)])
        ends = np.arange(_HOPS_PER_WINDOW, n_hops + 1)
        if self._counts[-1] < self.fs / HOPS_PER_S - 0.5:  # the last hop is incomplete
            ends = ends[ends < n_hops]
        cc_t = ends / HOPS_PER_S
        cc = {}
        for ch in self.channels:
            cs = np.concatenate([[0.0], np.cumsum(self._sumsq[ch])])
            cc[ch] = np.sqrt(np.maximum(cs[ends] - cs[ends - _HOPS_PER_WINDOW], 0.0)
                             / (cs_n[ends] - cs_n[ends - _HOPS_PER_WINDOW]))
        pde_t, pde = np.zeros(0), None
        if self._pde:
            w = int(round(PDE_WINDOW_S * HOPS_PER_S))
            if self._hmax.size >= w:
                hi = sliding_window_view(self._hmax, w).max(axis=1)
                lo = sliding_window_view(self._hmin, w).min(axis=1)
                peak = np.maximum(np.abs(hi), np.abs(lo))
                pde = p_de(peak, hi - lo, self.pde_constants)
                pde_t = np.arange(w, self._hmax.size + 1) / HOPS_PER_S
        p_ct = self._p_ct() if self._transitions else None
        f = np.fft.rfftfreq(next(iter(self._welch.values())).n, 1.0 / self.fs)
        return ComfortResult(float(self.fs), duration, self.channels, np.arange(n_win) * WINDOW_S, rms,
                             tuple(zones), cc_t, cc, pde_t, pde, p_ct, f,
                             {ch: w.result() for ch, w in self._welch.items()}, dict(self.options), tuple(warn))

    def _p_ct(self) -> dict[str, float]:
        if not self._pct_samples:
            raise ParameterError("transitions", self._transitions, "times inside the record")
        t = np.concatenate([s[0] for s in self._pct_samples])
        lat = np.concatenate([s[1] for s in self._pct_samples])
        roll = np.concatenate([s[2] for s in self._pct_samples])
        order = np.unique(t, return_index=True)[1]
        t, lat, roll = t[order], lat[order], roll[order]
        worst = {c: 0.0 for c in PCT_CONSTANTS}
        for a, b in self._transitions:
            peaks = PctWindows(t, a, b).peaks(lat, roll)
            for c in worst:
                worst[c] = max(worst[c], peaks.pct(c))
        return worst
