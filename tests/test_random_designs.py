""""Unstable is an answer": random design points of every controller family, inside the declared bounds.

* 10⁵ points through the batched kernel (passive, skyhook, self-zero skyhook), vehicle parameters ±20 %;
* 10⁵ points through the batched Oustaloup approximants of the three fractional families (issue 19);
* a few hundred seeded points through ``assess_quarter_car`` for the fractional families (exact and
  approximant modes) and through ``assess_tilt`` for the PID, FO-PID and tilt with precedence;
* 5 600 side-view points: every family (batched where the kernel takes it).

No evaluation may raise; every metric of a stable point is finite; an unstable point has ``stable`` False
and every metric missing (NaN in the batch arrays, ``None`` in the dicts).

Bounds: the paper problems' design boxes (``studies/papers/fo_skyhook_2018/designs.py``,
``studies/papers/fo_skyhook_2018/fractional.py``, ``design/tilt.py`` PID_VARIABLES).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from railtune.controllers import PID, routh_hurwitz_wfc_max
from railtune.controllers.registry import make_controller
from railtune.metrics import METRIC_KEYS, TILT_METRIC_KEYS, assess_quarter_car, assess_tilt
from railtune.metrics.batch_fractional_exact import assess_fractional_exact_batch
from railtune.metrics.batch_quarter_car import assess_quarter_car_batch, batch_to_records
from railtune.metrics.quarter_car_metrics import VERTICAL_EXTRA_KEYS
from railtune.models import QUARTER_CAR_DEFAULTS, QuarterCar

CT_BAR = 190e3                      # the paper's gain scale c̄_t [N s/m]
SEED = 20260101                     # every draw below derives from this seed
N_BATCH = {"passive": 15_000, "skyhook": 40_000, "self-zero-skyhook": 45_000}
METRICS = [k for k in METRIC_KEYS if k != "stable"]


def _vehicle(rng: np.random.Generator, n: int) -> dict[str, np.ndarray]:
    """Vehicle parameters within ±20 % of the paper's (c_s, k_d within ×/÷ 2: passive only)."""
    out = {k: QUARTER_CAR_DEFAULTS[k] * rng.uniform(0.8, 1.2, n) for k in ("m", "k_s")}
    out["c_s"] = QUARTER_CAR_DEFAULTS["c_s"] * np.exp(rng.uniform(np.log(0.5), np.log(2.0), n))
    out["k_d"] = QUARTER_CAR_DEFAULTS["k_d"] * np.exp(rng.uniform(np.log(0.5), np.log(2.0), n))
    return out


def _batch_params(family: str, rng: np.random.Generator, n: int) -> dict[str, np.ndarray]:
    if family == "passive":
        return {}
    c_t = CT_BAR * rng.uniform(0.05, 2.0, n)                       # w_ig ∈ [0.05, 2] (optim-A/B)
    if family == "skyhook":
        return {"c_t": c_t}
    w_hi = routh_hurwitz_wfc_max(CT_BAR * 0.05, QUARTER_CAR_DEFAULTS["m"], QUARTER_CAR_DEFAULTS["k_s"], 0.55)
    return {"c_t": c_t, "w_fc": rng.uniform(0.1, w_hi, n), "zeta": rng.uniform(0.55, 1.0, n)}


@pytest.mark.parametrize("family", ["passive", "skyhook", "self-zero-skyhook"])
def test_batched_random_points(family):
    rng = np.random.default_rng([SEED, list(N_BATCH).index(family)])
    n = N_BATCH[family]
    veh = _vehicle(rng, n)
    params = _batch_params(family, rng, n)
    res = assess_quarter_car_batch(veh, family, params)
    stable = res["stable"]
    assert stable.shape == (n,) and stable.dtype == bool
    for key in METRICS:
        vals = res[key]
        applies = family != "passive" or key != "sensitivity_peak"
        if applies:
            assert np.all(np.isfinite(vals[stable])), (key, np.count_nonzero(~np.isfinite(vals[stable])))
        else:
            assert np.all(np.isnan(vals))
        assert np.all(np.isnan(vals[~stable])), key
    s = stable
    assert np.all(res["ride_quality_pct_g"][s] > 0) and np.all(res["max_deflection_mm"][s] > 0)
    assert np.all((res["min_damping_pct"][s] > 0) & (res["min_damping_pct"][s] <= 100.0 + 1e-9))
    if family != "passive":
        assert np.all(res["sensitivity_peak"][s] >= 1.0 - 1e-9)      # |S| → 1 as ω → 0 and ω → ∞
    if family in ("passive", "skyhook"):
        assert stable.all()                                          # passive networks / positive damping
    else:
        # Routh–Hurwitz, eq. (4), at each point's own vehicle: stable iff ω_fc below the bound (points within
        # 1e-6 relative of the boundary are left out)
        bound = (-params["c_t"] + np.sqrt(params["c_t"] ** 2 + 16 * veh["k_s"] * veh["m"] * params["zeta"] ** 2)) \
            / (4 * veh["m"] * params["zeta"])
        clear = np.abs(params["w_fc"] / bound - 1.0) > 1e-6
        np.testing.assert_array_equal(stable[clear], (params["w_fc"] < bound)[clear])
        assert 0.2 < stable.mean() < 0.95                         # both answers occur in the box
    records = batch_to_records(res)
    assert len(records) == n
    for i in np.flatnonzero(~stable)[:50]:
        assert records[i] == dict.fromkeys(METRICS) | {"stable": False}


# ----------------------------------------------------------------------------------- single-point families
FRACTIONAL_BOXES = {
    # family: (fixed, {variable: (low, high)}) — papers/fo_skyhook_2018/fractional.FO_SCHEMES
    "fo-skyhook": ({}, {"n": (0.8, 1.6), "w_tig": (0.02, 1.0)}),
    "fo-integrator-skyhook": ({"k_t": CT_BAR}, {"w_fc": (0.5, 5.0), "zeta": (0.55, 1.0), "n": (0.55, 1.2)}),
    "fo-self-zero-skyhook": ({"k_t": CT_BAR}, {"w_fc": (1.0, 3.5), "zeta": (0.55, 0.875), "n": (0.55, 1.2)}),
}
FRACTIONAL_SAMPLES = [  # (family, approximation mode, number of points)
    ("fo-skyhook", "exact", 40), ("fo-skyhook", "oustaloup", 30), ("fo-skyhook", "refined-oustaloup", 30),
    ("fo-integrator-skyhook", "exact", 25), ("fo-integrator-skyhook", "oustaloup", 30),
    ("fo-integrator-skyhook", "refined-oustaloup", 30),
    ("fo-self-zero-skyhook", "exact", 15), ("fo-self-zero-skyhook", "oustaloup", 30),
]


def _sample_params():
    for f, m, n in FRACTIONAL_SAMPLES:
        yield pytest.param(f, m, n, id=f"{f}-{m}")


def _fractional_points(family: str, mode: str, n: int, seed: int):
    fixed, box = FRACTIONAL_BOXES[family]
    rng = np.random.default_rng(seed)
    for _ in range(n):
        p = dict(fixed)
        for name, (lo, hi) in box.items():
            p[name] = float(rng.uniform(lo, hi))
        if "w_tig" in p:                                       # k_t = k̄_t ω_tig^(1/n), paper §6.1
            p["k_t"] = CT_BAR * p.pop("w_tig") ** (1.0 / p["n"])
        if mode != "exact":
            lo = 10.0 ** rng.uniform(-3.0, -1.0)
            p.update(approx=mode, approx_order=float(rng.integers(1, 8)), band=f"{lo:g}:{10.0 ** rng.uniform(1, 3):g}")
        else:
            p["approx"] = "exact"
        yield p


def _check_quarter_car(m: dict, deflection_may_be_unbounded: bool = False) -> None:
    # n_mv (issue 14) and the loop keys (issue 15): computed when asked, else None
    assert list(m) == [*METRIC_KEYS, *VERTICAL_EXTRA_KEYS]
    if m["stable"]:
        for k in METRICS:
            if k == "max_deflection_mm" and m[k] is None and deflection_may_be_unbounded:
                continue   # an exact fractional integrator of order 1/n > 1: the deflection grows without bound
            assert isinstance(m[k], float) and math.isfinite(m[k]), (k, m[k])
        assert m["ride_quality_pct_g"] > 0 and (m["max_deflection_mm"] or 1.0) > 0 and 0 < m["min_damping_pct"] <= 100
        assert m["sensitivity_peak"] >= 1.0 - 1e-9
    else:
        assert all(m[k] is None for k in METRICS), m


@pytest.mark.parametrize("family, mode, n", list(_sample_params()))
def test_fractional_random_points(family, mode, n):
    vehicle = QuarterCar()
    seed = SEED + FRACTIONAL_SAMPLES.index((family, mode, n))
    stable = 0
    for p in _fractional_points(family, mode, n, seed):
        m = assess_quarter_car(vehicle, make_controller(family, p)).as_dict()
        _check_quarter_car(m, deflection_may_be_unbounded=(family == "fo-skyhook" and mode == "exact"
                                                           and p["n"] < 1.0))
        stable += bool(m["stable"])
    assert stable >= 1


def test_tilt_pid_random_points():
    """PID_VARIABLES box of design/tilt.py: kp ∈ [1e-3, 1], ti ∈ [1e-3, 5] s, td ∈ [1e-3, 2] s."""
    rng = np.random.default_rng([SEED, 99])
    seen = set()
    for _ in range(60):
        kp, ti, td = rng.uniform(1e-3, 1.0), rng.uniform(1e-3, 5.0), rng.uniform(1e-3, 2.0)
        m = assess_tilt(PID(kp, ti, td)).as_dict()
        assert list(m) == [*TILT_METRIC_KEYS, "n_mv", "disk_margin_alpha", "complementary_sensitivity_peak",
                           "control_sensitivity_peak"]
        if m["stable"]:
            for k in (*TILT_METRIC_KEYS[:-1], "disk_margin_alpha", "complementary_sensitivity_peak",
                      "control_sensitivity_peak"):
                # margins may legitimately be None (no crossover: inf), every other metric is a number
                if m[k] is None:
                    assert k in ("gain_margin_db", "phase_margin_deg"), (k, kp, ti, td)
                else:
                    assert math.isfinite(float(m[k])), (k, m[k])
        else:
            assert all(m[k] is None for k in TILT_METRIC_KEYS[:-1])
        seen.add(m["stable"])
    assert seen == {True, False}


@pytest.mark.parametrize("n", [0.9, 0.976, 0.999])
def test_exact_deflection_unbounded_for_fractional_integrator_order_above_one(n):
    """tpCsky with n < 1: the deflection grows like t^(1/n − 1), however slowly (n = 0.976 was once reported as a
    finite 48.3 mm: |H_def| grows by only 25 % over four decades of ω); n = 1 (the integer skyhook) is bounded."""
    m = assess_quarter_car(QuarterCar(), make_controller("fo-skyhook", {"k_t": 2.2e4, "n": n})).as_dict()
    assert m["stable"] is True
    assert m["max_deflection_mm"] is None
    batch = assess_fractional_exact_batch(None, "fo-skyhook", {"k_t": np.full(2, 2.2e4), "n": np.array([n, 1.0])})
    assert np.isinf(batch["max_deflection_mm"][0]) and np.isfinite(batch["max_deflection_mm"][1])


# ------------------------------------------------------------- fractional families, batched approximants (issue 19)
#: 10⁵ points in all through the vectorised Oustaloup approximants (the paper's N = 3 on 0.01–100 rad/s), with
#: the vehicle's m and k_s within ±20 %
N_APPROX = {"fo-skyhook": 34_000, "fo-integrator-skyhook": 33_000, "fo-self-zero-skyhook": 33_000}


@pytest.mark.parametrize("family", list(N_APPROX))
def test_fractional_approximant_batched_random_points(family):
    from railtune.metrics.quarter_car_evaluator import VerticalEvaluator

    rng = np.random.default_rng([SEED, 7, list(N_APPROX).index(family)])
    n = N_APPROX[family]
    fixed, box = FRACTIONAL_BOXES[family]
    cols = {k: QUARTER_CAR_DEFAULTS[k] * rng.uniform(0.8, 1.2, n) for k in ("m", "k_s")}
    cols.update({name: rng.uniform(lo, hi, n) for name, (lo, hi) in box.items()})
    if "w_tig" in cols:
        cols["k_t"] = CT_BAR * cols.pop("w_tig") ** (1.0 / cols["n"])
    settings = {"approx": "oustaloup", "approx_order": 3, "band": "0.01:100"}
    res = VerticalEvaluator().assess_points(family, cols, {**fixed, **settings})
    stable = res["stable"]
    assert stable.shape == (n,) and 0 < stable.sum()
    for key in METRICS:
        assert np.all(np.isfinite(res[key][stable])), (key, np.count_nonzero(~np.isfinite(res[key][stable])))
        assert np.all(np.isnan(res[key][~stable])), key
    assert np.all(res["sensitivity_peak"][stable] >= 1.0 - 1e-9)
    assert np.all((res["min_damping_pct"][stable] > 0) & (res["min_damping_pct"][stable] <= 100.0 + 1e-9))
    # the batch is the single-point path: 12 points re-assessed one by one
    for i in rng.choice(n, 12, replace=False):
        p = {**fixed, **settings, **{k: float(v[i]) for k, v in cols.items() if k not in ("m", "k_s")}}
        m = assess_quarter_car(QuarterCar(m=float(cols["m"][i]), k_s=float(cols["k_s"][i])),
                               make_controller(family, p)).as_dict()
        assert m["stable"] == bool(stable[i])
        for key in METRICS if m["stable"] else ():
            assert res[key][i] == pytest.approx(m[key], rel=1e-7), (key, i)


# ------------------------------------------------------------------------- the side view (issue 13, issue 19)
SIDE_VIEW_BOXES = {
    "skyhook": {"c_t": (1e4, 4e5)},
    "self-zero-skyhook": {"c_t": (1e4, 4e5), "w_fc": (0.2, 6.0), "zeta": (0.4, 1.0)},
    "modal-skyhook": {"c_z": (0.0, 8e5), "c_theta": (0.0, 7e7)},
}


@pytest.mark.parametrize("family", list(SIDE_VIEW_BOXES))
def test_side_view_random_points(family):
    """1 500 points per rational family through the side view's batched kernel, body mass and secondary stiffness
    within ±20 %: no evaluation raises, stable points have finite metrics, unstable ones none."""
    from railtune.metrics.side_view import SIDE_VIEW_METRIC_KEYS, SideViewEvaluator

    rng = np.random.default_rng([SEED, 13, list(SIDE_VIEW_BOXES).index(family)])
    n = 1500
    ev = SideViewEvaluator()
    base = ev.vehicle.values()
    cols = {k: base[k] * rng.uniform(0.8, 1.2, n) for k in ("m_c", "k_s")}
    cols.update({name: rng.uniform(lo, hi, n) for name, (lo, hi) in SIDE_VIEW_BOXES[family].items()})
    res = ev.assess_points(family, cols, {})
    stable = res["stable"]
    assert stable.shape == (n,) and stable.any()
    for key in (k for k in SIDE_VIEW_METRIC_KEYS if k != "stable"):
        assert np.all(np.isfinite(res[key][stable])), (key, np.count_nonzero(~np.isfinite(res[key][stable])))
        assert np.all(np.isnan(res[key][~stable])), key
    if family == "self-zero-skyhook":
        assert 0.05 < stable.mean() < 0.99                        # both answers occur in the box
    else:
        assert stable.all()                                        # skyhook dampers on a passive structure


SIDE_VIEW_MORE = {  # family: (fixed, {variable: (low, high)}, points) — vehicle passive parameters ×/÷ 2 for passive
    "passive": ({}, {}, 200),
    "fo-skyhook": ({"approx": "oustaloup"}, {"k_t": (1e4, 2e5), "n": (0.8, 1.6)}, 300),
    "fo-integrator-skyhook": ({"approx": "oustaloup"}, {"k_t": (1e4, 3e5), "n": (0.55, 1.2), "w_fc": (0.5, 5.0)}, 300),
    "fo-self-zero-skyhook": ({"approx": "oustaloup"}, {"k_t": (1e4, 3e5), "n": (0.55, 1.2), "w_fc": (1.0, 3.5)}, 300),
}


@pytest.mark.parametrize("family", list(SIDE_VIEW_MORE))
def test_side_view_passive_and_fractional_random_points(family):
    """The side view's other families: passive (damper and end stiffness ×/÷ 2) and the fractional ones through
    their Oustaloup approximants, body mass within ±20 %."""
    from railtune.metrics.side_view import SIDE_VIEW_METRIC_KEYS, SideViewEvaluator

    fixed, box, n = SIDE_VIEW_MORE[family]
    rng = np.random.default_rng([SEED, 19, list(SIDE_VIEW_MORE).index(family)])
    ev = SideViewEvaluator()
    base = ev.vehicle.values()
    cols = {"m_c": base["m_c"] * rng.uniform(0.8, 1.2, n)}
    if family == "passive":
        cols.update({k: base[k] * np.exp(rng.uniform(np.log(0.5), np.log(2.0), n)) for k in ("c_s", "k_d")})
    cols.update({name: rng.uniform(lo, hi, n) for name, (lo, hi) in box.items()})
    res = ev.assess_points(family, cols, fixed)
    stable = res["stable"]
    assert stable.any()
    for key in (k for k in SIDE_VIEW_METRIC_KEYS if k != "stable"):
        if family == "passive" and key in ("sensitivity_peak", "actuator_force_rms_kn"):
            assert np.all(np.isnan(res[key]))                      # no loop, no actuator
            continue
        assert np.all(np.isfinite(res[key][stable])), (key, np.count_nonzero(~np.isfinite(res[key][stable])))
        assert np.all(np.isnan(res[key][~stable])), key
    if family == "passive":
        assert stable.all()


def test_tilt_fopid_and_precedence_random_points():
    """FO-PID (Oustaloup, the paper's band) and tilt with precedence at seeded points of their boxes."""
    rng = np.random.default_rng([SEED, 17])
    seen = set()
    for _ in range(150):
        p = {"kp": rng.uniform(1e-3, 1.0), "ti": rng.uniform(1e-2, 5.0), "td": rng.uniform(0.0, 2.0),
             "lam": rng.uniform(0.5, 1.5), "mu": rng.uniform(0.0, 1.5)}
        m = assess_tilt(make_controller("fopid", p)).as_dict()
        _check_tilt(m)
        seen.add(m["stable"])
    assert seen == {True, False}
    for _ in range(40):
        p = {"cutoff_hz": rng.uniform(0.05, 2.0), "filter_order": int(rng.integers(1, 5)),
             "preview_m": rng.uniform(0.0, 50.0), "tilt_ratio": rng.uniform(0.3, 1.0)}
        _check_tilt(assess_tilt(make_controller("precedence", p)).as_dict())


def _check_tilt(m: dict) -> None:
    if m["stable"]:
        for k, v in m.items():
            assert v is None or isinstance(v, bool) or math.isfinite(float(v)), (k, v)
        assert m["pct_standing"] is not None and m["peak_lateral_accel_pct_g"] is not None
    else:
        assert all(m[k] is None for k in TILT_METRIC_KEYS[:-1])
