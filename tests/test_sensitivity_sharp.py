"""‖S‖∞ of a loop with a very lightly damped closed-loop pole, whatever the common grid of the batch.

Found by scanning 3 000 random self-zero skyhook points against the single-point path: in a batch whose common
grid has 66 points, the point below (closed-loop pole −0.0062 ± 4.69j, |S| peak 15.55) came out 4.4e-4 low. The
zoom's last bracket was wider than the lobe, the parabola's vertex lay beyond its samples and its spacing shrank
100-fold a step, so it could not walk to the peak."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from railtune.controllers.skyhook import SelfZeroSkyhook
from railtune.lti.batched import modal_batch, sensitivity_peak_batch
from railtune.metrics import assess_quarter_car
from railtune.metrics.batch_quarter_car import assess_quarter_car_batch, batch_family
from railtune.models import QuarterCar

POINT = {"c_t": 24838.862362298354, "w_fc": 4.135902753985157, "zeta": 1.9542577417221496}
VEHICLE = {"m": 36085.51354501868, "k_s": 827366.8885858031}


def loop_of(point: dict, vehicle: dict):
    one = np.ones(1)
    return batch_family("self-zero-skyhook").build(vehicle["m"] * one, vehicle["k_s"] * one, one, one,
                                                   {k: v * one for k, v in point.items()})


def true_peak(point: dict, vehicle: dict) -> float:
    """sup |S(jω)| by nested fine grids on |D|/|D + N| (L = c_t s³ / ((s² + 2ζω_f s + ω_f²)(m s² + k_s)))."""
    def S(w):
        s = 1j * w
        wf, zeta = point["w_fc"], point["zeta"]
        D = (s * s + 2 * zeta * wf * s + wf ** 2) * (vehicle["m"] * s * s + vehicle["k_s"])
        return np.abs(D / (D + point["c_t"] * s ** 3))

    w = np.logspace(-3, 3, 600_001)
    k = int(np.argmax(S(w)))
    for _ in range(6):
        w = np.linspace(w[max(k - 3, 0)], w[min(k + 3, w.size - 1)], 100_001)
        k = int(np.argmax(S(w)))
    return float(S(w[k]))


def batched_peak(cl, grid_points: int | None) -> float:
    lam = modal_batch(cl.A).lam
    mag = np.abs(lam)
    extra = np.concatenate([mag, np.abs(lam.imag), cl.loop_extra_omega], axis=1)
    res = sensitivity_peak_batch(cl.loop, mag.min(axis=1) / 100, mag.max(axis=1) * 100, extra, cl.loop_limits,
                                 sensitivity_sq=cl.sensitivity_sq, _grid_points=grid_points)
    return float(res.peak[0])


def test_sharp_lobe_on_the_grid_that_missed_it():
    ref = true_peak(POINT, VEHICLE)
    got = batched_peak(loop_of(POINT, VEHICLE), 66)
    assert got <= ref * (1 + 1e-12)
    assert got >= ref * (1 - 1e-12)


@settings(max_examples=25, deadline=None)
@given(grid_points=st.integers(30, 140))
def test_sharp_lobe_whatever_the_grid(grid_points: int):
    cl = loop_of(POINT, VEHICLE)
    assert batched_peak(cl, grid_points) >= true_peak(POINT, VEHICLE) * (1 - 1e-12)


def test_benchmark_grid_matches_the_single_point_path():
    """On the benchmark's 25 × 25 × 16 self-zero grid the walk also reaches a lobe the zoom left 1.4e-4 short
    (c_t 181 kN s/m, ω_fc 3.51 rad/s, ζ 1.42: ‖S‖∞ 17.5103 against 17.5128)."""
    c_t, w_fc, zeta = np.meshgrid(np.linspace(50e3, 400e3, 25), np.linspace(0.1, 4.0, 25), np.linspace(0.3, 1.5, 16),
                                  indexing="ij")
    grid = {"c_t": c_t, "w_fc": w_fc, "zeta": zeta}
    res = assess_quarter_car_batch({"m": 30e3, "k_s": 700e3}, "self-zero-skyhook", grid)
    for i in (3950, 7429):
        ctrl = SelfZeroSkyhook(c_t.flat[i], w_fc.flat[i], zeta.flat[i])
        ref = assess_quarter_car(QuarterCar(m=30e3, k_s=700e3), ctrl).sensitivity_peak
        assert abs(res["sensitivity_peak"].flat[i] / ref - 1) < 1e-9


def test_extra_frequencies_a_few_ulp_apart_are_one():
    """A conjugate pair's |λ| and |Im λ| a few ulp apart (eigenvalues from anything but LAPACK's exact conjugates)
    were two grid points that pinched the refinement bracket shut: extra frequencies perturbed by 1e-15 relative
    left 208 of the benchmark's 10⁴ points up to 1 % low. Frequencies closer than the search's resolution are one."""
    c_t, w_fc, zeta = np.meshgrid(np.linspace(50e3, 400e3, 25), np.linspace(0.1, 4.0, 25), np.linspace(0.3, 1.5, 16),
                                  indexing="ij")
    N = c_t.size
    one = np.ones(N)
    cl = batch_family("self-zero-skyhook").build(30e3 * one, 700e3 * one, one, one,
                                                 {"c_t": c_t.ravel(), "w_fc": w_fc.ravel(), "zeta": zeta.ravel()})
    mb = modal_batch(cl.A)
    idx = np.flatnonzero(mb.stable)
    mag = np.abs(mb.lam[idx])
    extra = np.concatenate([mag, np.abs(mb.lam[idx].imag), cl.loop_extra_omega[idx]], axis=1)

    def peaks(ex: np.ndarray) -> np.ndarray:
        return sensitivity_peak_batch(lambda w, rows: cl.loop(w, idx[rows]), mag.min(axis=1) / 100,
                                      mag.max(axis=1) * 100, ex, (cl.loop_limits[0][idx], cl.loop_limits[1][idx]),
                                      sensitivity_sq=lambda w, rows: cl.sensitivity_sq(w, idx[rows])).peak

    base = peaks(extra)
    rng = np.random.default_rng(0)
    perturbed = peaks(extra * (1.0 + 1e-15 * rng.standard_normal(extra.shape)))
    assert np.max(np.abs(perturbed / base - 1.0)) < 1e-12
