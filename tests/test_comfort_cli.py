"""``railtune comfort`` on measured-data CSV files: indices, outputs, and one clear line for every bad file."""

from __future__ import annotations

import json
import tracemalloc
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from railtune.cli.main import main
from railtune.comfort.measured import comfort_from_csv, split_unit

KEYS = ("n_mv", "n_va", "n_vd", "cc_x_max", "cc_y_max", "cc_z_max", "p_de_max", "p_ct", "classification")


def _signals(n: int, fs: float, seed: int = 3) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    t = np.arange(n) / fs
    out = {"t": t}
    for name, scale, f in (("ax", 0.05, 0.8), ("ay", 0.15, 1.1), ("az", 0.25, 1.6)):
        out[name] = scale * (np.sin(2 * np.pi * f * t) + 0.5 * rng.standard_normal(n))
    return out


def _write(path: Path, cols: dict[str, np.ndarray]) -> Path:
    pd.DataFrame(cols).to_csv(path, index=False, float_format="%.9g")
    return path


def _run(capsys, *args: str) -> tuple[int, str, str]:
    code = main(["comfort", *args])
    out, err = capsys.readouterr()
    return code, out, err


def test_json_has_the_public_keys_and_the_outputs_exist(tmp_path, capsys) -> None:
    f = _write(tmp_path / "run.csv", _signals(200 * 60, 200.0))
    code, out, _ = _run(capsys, str(f), "--time", "t", "--x", "ax", "--y", "ay", "--z", "az", "--json",
                        "--out", str(tmp_path / "res"))
    assert code == 0
    data = json.loads(out)
    assert all(k in data for k in KEYS)
    assert data["n_va"] is None and data["p_ct"] is None      # no seat channels, no transitions
    assert 0 < data["n_mv"] < 5 and isinstance(data["classification"], str)
    assert any("300 s" in w for w in data["warnings"])          # < 5 min: warned, not refused
    names = {p.name for p in (tmp_path / "res").iterdir()}
    assert {"comfort.json", "windows.csv", "zones.csv", "continuous.csv", "psd.csv", "continuous.png", "psd.png",
            "scale.png", "report.html", "report.md", "manifest.json"} <= names
    windows = pd.read_csv(tmp_path / "res" / "windows.csv")
    assert len(windows) == 12 and {"xp_rms_m_s2", "yp_rms_m_s2", "zp_rms_m_s2"} <= set(windows.columns)


def test_units_in_g_give_the_same_indices(tmp_path, capsys) -> None:
    s = _signals(200 * 30, 200.0)
    a = _write(tmp_path / "si.csv", s)
    b = _write(tmp_path / "g.csv", {k: (v if k == "t" else v / 9.81) for k, v in s.items()})
    common = ["--time", "t", "--x", "ax", "--y", "ay", "--z", "az", "--json"]
    _, out_a, _ = _run(capsys, str(a), *common)
    _, out_b, _ = _run(capsys, str(b), *common, "--units", "g")
    assert json.loads(out_a)["n_mv"] == pytest.approx(json.loads(out_b)["n_mv"], rel=1e-7)


def test_header_units_are_read_and_gravity_offset_does_not_matter(tmp_path) -> None:
    s = _signals(200 * 30, 200.0)
    plain = _write(tmp_path / "plain.csv", s)
    annotated = _write(tmp_path / "annotated.csv", {"t": s["t"], "ax [m/s2]": s["ax"], "ay [m/s^2]": s["ay"],
                                                    "az [m/s²]": s["az"] + 9.81})
    ch = {"xp": "ax", "yp": "ay", "zp": "az"}
    r1 = comfort_from_csv(plain, "t", ch).to_json()
    r2 = comfort_from_csv(annotated, "t", ch).to_json()
    assert r1["n_mv"] == pytest.approx(r2["n_mv"], rel=1e-6)
    assert split_unit("az [g]") == ("az", "g") and split_unit("az") == ("az", None)


def test_irregular_times_are_resampled_with_a_warning(tmp_path) -> None:
    s = _signals(200 * 30, 200.0)
    jitter = s["t"] + np.random.default_rng(1).uniform(-1e-4, 1e-4, s["t"].size)
    jitter[0] = 0.0
    f = _write(tmp_path / "jit.csv", {**s, "t": jitter})
    ref = comfort_from_csv(_write(tmp_path / "ref.csv", s), "t", {"zp": "az"}).to_json()
    r = comfort_from_csv(f, "t", {"zp": "az"}, chunk_rows=1000).to_json()
    assert any("resampled" in w for w in r["warnings"])
    assert r["n_mv"] == pytest.approx(ref["n_mv"], rel=0.02)


def test_several_files_give_a_list_and_one_folder_each(tmp_path, capsys) -> None:
    a = _write(tmp_path / "a.csv", _signals(200 * 10, 200.0, 1))
    b = _write(tmp_path / "b.csv", _signals(200 * 10, 200.0, 2))
    code, out, _ = _run(capsys, str(a), str(b), "--time", "t", "--z", "az", "--json", "--out", str(tmp_path / "o"))
    assert code == 0 and len(json.loads(out)) == 2
    assert (tmp_path / "o" / "a" / "comfort.json").exists() and (tmp_path / "o" / "b" / "comfort.json").exists()


def test_p_ct_from_roll_rate_and_a_transition(tmp_path, capsys) -> None:
    s = _signals(200 * 20, 200.0)
    s["roll"] = np.deg2rad(3.0) * np.clip((s["t"] - 5) / 2.5, 0, 1) * 0 + np.where(
        (s["t"] > 5) & (s["t"] < 7.5), np.deg2rad(4.0), 0.0)
    f = _write(tmp_path / "curve.csv", s)
    code, out, _ = _run(capsys, str(f), "--time", "t", "--y", "ay", "--roll-rate", "roll", "--transition", "5:7.5",
                        "--json")
    assert code == 0
    p_ct = json.loads(out)["p_ct"]
    assert set(p_ct) == {"standing", "seated"} and p_ct["standing"] > 0


def _bad(tmp_path: Path, name: str, cols: dict) -> Path:
    return _write(tmp_path / name, cols)


def _bad_cases(tmp_path: Path):
    s = _signals(200 * 12, 200.0)
    back = s["t"].copy()
    back[700] = back[699] - 0.001
    nan = s["az"].copy()
    nan[300:340] = np.nan
    gap = s["t"].copy()
    gap[1000:] += 0.5
    yield "wrong column", _bad(tmp_path, "a.csv", s), ["--z", "accel_z"], "column='accel_z'"
    yield "non-monotonic time", _bad(tmp_path, "b.csv", {**s, "t": back}), ["--z", "az"], "strictly increasing"
    yield "NaN run", _bad(tmp_path, "c.csv", {**s, "az": nan}), ["--z", "az"], "40 NaN/inf values"
    yield "under 5 s", _bad(tmp_path, "d.csv", {k: v[:800] for k, v in s.items()}), ["--z", "az"], "5-s window"
    yield "mixed units", _bad(tmp_path, "e.csv", {"t": s["t"], "ay [g]": s["ay"], "az [m/s2]": s["az"]}), \
        ["--y", "ay", "--z", "az"], "mixed units"
    yield "units disagree", _bad(tmp_path, "f.csv", {"t": s["t"], "az [g]": s["az"]}), ["--z", "az", "--units",
                                                                                           "m/s2"], "header g"
    yield "gap", _bad(tmp_path, "g.csv", {**s, "t": gap}), ["--z", "az"], "a gap of 0.505 s"
    yield "rate too low", _bad(tmp_path, "h.csv", {k: v[::10] for k, v in s.items()}), ["--z", "az"], ">= 40 Hz"
    yield "text cell", None, ["--z", "az"], "numbers in every column"
    yield "no channel", _bad(tmp_path, "j.csv", s), [], "at least one of --x, --y, --z"
    yield "missing file", tmp_path / "nope.csv", ["--z", "az"], "an existing CSV file"
    yield "bad units flag", _bad(tmp_path, "k.csv", s), ["--z", "az", "--units", "mm/s2"], "--units='mm/s2'"
    yield "bad transition", _bad(tmp_path, "l.csv", s), ["--y", "ay", "--transition", "5-7"], "START:END"


def test_bad_files_get_one_clear_line_and_exit_2(tmp_path, capsys) -> None:
    text = tmp_path / "i.csv"
    text.write_text("t,az\n0,0.1\n0.005,abc\n0.01,0.2\n")
    for label, path, flags, needle in _bad_cases(tmp_path):
        path = text if path is None else path
        code, out, err = _run(capsys, str(path), "--time", "t", *flags)
        assert code == 2, (label, out, err)
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("railtune: error:"), (label, err)
        assert needle in lines[0], (label, lines[0])
        assert "Traceback" not in err


def test_memory_is_bounded_by_the_block_size(tmp_path) -> None:
    """Peak Python memory (tracemalloc) for a 5-min file is within 1.5× that of a 1-min file at 500 Hz, with
    20 000-row blocks: what is kept grows with duration / 0.1 s only."""
    peaks = []
    for minutes in (1, 5):
        f = _write(tmp_path / f"m{minutes}.csv", _signals(500 * 60 * minutes, 500.0))
        tracemalloc.start()
        comfort_from_csv(f, "t", {"xp": "ax", "yp": "ay", "zp": "az"}, chunk_rows=20_000)
        peaks.append(tracemalloc.get_traced_memory()[1])
        tracemalloc.stop()
    assert peaks[1] < 1.5 * peaks[0], peaks


# ---- a vehicle model instead of a file ----------------------------------------------------------------------


def test_model_run_gives_the_same_indices_and_the_spectral_value(tmp_path, capsys) -> None:
    """railtune comfort --model: a seeded run through the same pipeline; its N_MV near the spectral one (one 5-min
    zone of a Gaussian run scatters by ≈ 4 %, hence 10 %), the same JSON keys as a measured file."""
    code, out, _ = _run(capsys, "--model", "quarter-car", "--controller", "self-zero-skyhook", "--set", "c_t=79.61e3",
                        "w_fc=1.59", "--duration", "300", "--seed", "4", "--json", "--out", str(tmp_path / "qc"))
    assert code == 0
    data = json.loads(out)
    assert all(k in data for k in KEYS) and data["position"] == "body"
    assert data["n_mv"] == pytest.approx(data["n_mv_spectral"], rel=0.10)
    assert json.loads((tmp_path / "qc" / "comfort.json").read_text())["n_mv_spectral"] == data["n_mv_spectral"]
    code, out, _ = _run(capsys, "--model", "side-view", "--set", "track=ore-b176-low", "--duration", "60", "--json")
    assert code == 0 and [d["position"] for d in json.loads(out)] == ["centre", "front", "rear"]


def test_model_run_bad_requests(capsys, tmp_path) -> None:
    f = _write(tmp_path / "a.csv", _signals(200 * 10, 200.0))
    for argv, needle in ((["--model", "tilt", "--controller", "pid", "--set", "kp=0.2", "ti=0.2", "td=0.1",
                           "--track-file", str(f), "--track-distance", "t", "--track-z", "az", "--duration", "60"],
                          "duration_s=60.0 is invalid: expected at most"),
                         ([str(f), "--model", "quarter-car"], "no files with --model"),
                         ([], "one or more CSV files, or --model KIND"),
                         ([str(f), "--z", "az"], "--time=None is invalid"),
                         (["--model", "quarter-car", "--duration", "-5"], "duration_s=-5.0 is invalid"),
                         (["--model", "quarter-car", "--controller", "fo-skyhook"], "approx='exact' is invalid")):
        code, _, err = _run(capsys, *argv)
        assert code == 2 and len(err.strip().splitlines()) == 1 and needle in err, (argv, err)


def test_model_run_on_a_measured_track_geometry(tmp_path, capsys) -> None:
    """A measured track (here a seeded ORE B176 low realisation written as distance [m], z [mm]) drives the model
    instead of the spectrum: its N_MV near the model's spectral N_MV on ORE B176 low (10 %), and a run longer
    than the track is refused with the track's length named."""
    from railtune.track import TrackSpectrum

    r = TrackSpectrum("ore-b176-low").realisation(7, 20000.0, 0.25, 1.0, 200.0)
    path = tmp_path / "track.csv"
    pd.DataFrame({"s": r.x_m, "zmm": 1e3 * r.z_m}).to_csv(path, index=False)
    common = ["--model", "quarter-car", "--controller", "self-zero-skyhook", "--set", "c_t=79.61e3", "w_fc=1.59",
              "track=ore-b176-low", "--track-file", str(path), "--track-distance", "s", "--track-z", "zmm"]
    code, out, _ = _run(capsys, *common, "--duration", "300", "--json")
    assert code == 0
    data = json.loads(out)
    assert data["n_mv"] == pytest.approx(data["n_mv_spectral"], rel=0.10)
    code, out, err = _run(capsys, "--model", "side-view", "--track-file", str(path), "--track-distance", "s",
                          "--track-z", "zmm", "--duration", "120", "--json")
    assert code == 0 and len(json.loads(out)) == 3, err
    code, _, err = _run(capsys, *common, "--duration", "400")
    assert code == 2 and "duration_s=" in err and "the measured track's" in err


def test_tilt_model_run_gives_lateral_indices(capsys) -> None:
    """The end view: one Gaussian realisation of the lateral irregularity (300 s), the passenger lateral acceleration
    through W_d: N_MV within 10 % of the spectral value (one 5-min zone), C_C(y) and P_DE present, no z axis."""
    code, out, err = _run(capsys, "--model", "tilt", "--controller", "pid", "--set", "kp=0.1947", "ti=0.2064",
                          "td=0.1032", "--duration", "300", "--seed", "2", "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["position"] == "passenger" and data["cc_y_max"] is not None and data["cc_z_max"] is None
    assert data["p_de_max"] is not None
    assert data["n_mv"] == pytest.approx(data["n_mv_spectral"], rel=0.10)


def test_tilt_model_run_on_a_measured_alignment(tmp_path, capsys) -> None:
    """A measured lateral alignment (a seeded ORE B176 low alignment realisation, mm) drives the end view; the same
    end view on the ORE spectrum gives the spectral N_MV it is compared with (10 %, one 5-min zone)."""
    from railtune.track import TrackSpectrum

    r = TrackSpectrum("ore-b176-low", "alignment").realisation(11, 20000.0, 0.25, 1.0, 200.0)
    path = tmp_path / "alignment.csv"
    pd.DataFrame({"distance": r.x_m, "z": 1e3 * r.z_m}).to_csv(path, index=False)
    code, out, err = _run(capsys, "--model", "tilt", "--controller", "pid", "--set", "kp=0.1947", "ti=0.2064",
                          "td=0.1032", "track=ore-b176-low", "--track-file", str(path), "--duration", "300", "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["n_mv"] == pytest.approx(data["n_mv_spectral"], rel=0.10)
