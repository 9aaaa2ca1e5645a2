"""The explorer's page: a Bokeh document over an :class:`~railtune.explore.session.ExploreSession`.

Bokeh (server, widgets and plots in one well-kept library; BokehJS is served by the app itself, so the page works
without internet) keeps the page and the Python objects in sync over one websocket: a slider move reaches Python
as one property change and the answer goes back as changed column data only.

* controller parameters: a slider (log-scaled where the range spans more than two decades) and a number box each;
  a slider position is rounded to six significant digits, the number box shows exactly the value evaluated
  (so ``railtune assess --set NAME=<box>`` gives the same metrics);
* vehicle and scenario parameters: number boxes in the side panel;
* a number box is checked in the page against the parameter's validity range (:meth:`Control.as_dict`): a bad
  value is refused there, with the range, and nothing reaches the model. A valid one travels on a hidden
  ``commit`` field as ``{"name", "value"}``;
* moves that arrive while a point is being computed are coalesced: the next computation takes the latest values;
* every axis range is explicit (:func:`next_range`): the frequency axes are the curves' grids, the others follow
  the data with 10 % padding and are kept while the data still fills 30 % of them. Auto-ranged axes cost ~100 ms
  of the page's redraw per move in headless Chromium (measured: 253 → 156 ms for the quarter car) and made the
  axes jump while a slider moved.
"""

from __future__ import annotations

import html
import json
import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from bokeh.layouts import column, gridplot, row
from bokeh.models import (
    Button,
    ColumnDataSource,
    CustomJS,
    Div,
    Range1d,
    Select,
    Slider,
    Span,
    TextInput,
)
from bokeh.plotting import figure

from railtune.explore.session import Control, ExploreSession
from railtune.explore.views import LOOP_W_RAD_S, PSD_F_HZ

__all__ = ["ExplorerPage", "VALIDATE_JS", "round_sig"]

#: The number box's check, run in the page: the valid range of the parameter (its declaration), nothing sent
#: when the value is refused.
VALIDATE_JS = """
const spec = SPEC;
const raw = box.value.trim();
const x = Number(raw);
let problem = null;
if (raw === "" || !Number.isFinite(x)) {
    problem = "not a number";
} else if ((spec.low_open ? x <= spec.low : x < spec.low) || (spec.high_open ? x >= spec.high : x > spec.high)) {
    problem = "out of range";
} else if (spec.integer && !Number.isInteger(x)) {
    problem = "not an integer";
}
if (problem === null && slider !== null) {      // the echo of a slider move (the server wrote the box): no commit
    const implied = spec.log ? Math.pow(10, slider.value) : slider.value;
    if (Math.abs(implied - x) <= 5e-6 * Math.abs(x)) { err.text = ""; err.visible = false; return; }
}
if (problem !== null) {
    err.text = `${spec.name} = ${raw} refused (${problem}): expected ${spec.range}`;
    err.visible = true;
    return;
}
err.text = "";
err.visible = false;
commit.value = JSON.stringify({name: spec.name, value: x, nonce: Math.random()});
"""

_CSS = """
<style>
.rt-metrics { border-collapse: collapse; font: 13px sans-serif; }
.rt-metrics td, .rt-metrics th { border-bottom: 1px solid #ddd; padding: 2px 8px; text-align: left; }
.rt-metrics td.value { text-align: right; font-variant-numeric: tabular-nums; }
.rt-pass { color: #1a7f37; font-weight: bold; } .rt-fail { color: #cf222e; font-weight: bold; }
.rt-unstable { color: #fff; background: #cf222e; padding: 2px 8px; font-weight: bold; }
</style>
"""


def round_sig(x: float, digits: int = 6) -> float:
    """``x`` to ``digits`` significant digits (what the number box shows, and what is evaluated)."""
    return float(f"{x:.{digits}g}") if math.isfinite(x) and x != 0.0 else float(x)


def next_range(current: tuple[float, float] | None, arrays: list[Any], log: bool = False
               ) -> tuple[float, float] | None:
    """The axis range for ``arrays``: ``current`` while it holds them and they fill 30 % of it, else their span
    padded by 10 % (in decades when ``log``); ``None`` when there is nothing finite (positive when ``log``)."""
    parts = [np.asarray(a, float).ravel() for a in arrays if a is not None and len(a)]
    data = np.concatenate(parts) if parts else np.empty(0)
    data = data[np.isfinite(data) & (data > 0)] if log else data[np.isfinite(data)]
    if data.size == 0:
        return None
    lo, hi = (np.log10(data.min()), np.log10(data.max())) if log else (float(data.min()), float(data.max()))
    pad = 0.1 * (hi - lo) if hi > lo else (0.5 if log else max(abs(hi) * 0.1, 1e-9))
    want = (lo - pad, hi + pad)
    if current is not None:
        cur = (math.log10(current[0]), math.log10(current[1])) if log and min(current) > 0 else current
        inner = (lo, hi)                           # the data itself must fit; the padding may shrink
        if cur[0] <= inner[0] and cur[1] >= inner[1] and want[1] - want[0] >= 0.3 * (cur[1] - cur[0]):
            return current
    return (10.0 ** want[0], 10.0 ** want[1]) if log else (float(want[0]), float(want[1]))


def _slider_position(c: Control, value: float) -> float:
    return math.log10(value) if c.log else value


def _figure(title: str, x_axis: str = "log", y_axis: str = "linear", x_label: str = "", y_label: str = "",
            name: str = "", x_range: tuple[float, float] = (0.0, 1.0)) -> Any:
    f = figure(title=title, x_axis_type=x_axis, y_axis_type=y_axis, height=260, width=420, name=name,
               tools="pan,wheel_zoom,box_zoom,reset,save", toolbar_location="above", x_range=Range1d(*x_range),
               y_range=Range1d(1.0, 10.0) if y_axis == "log" else Range1d(0.0, 1.0))
    f.xaxis.axis_label, f.yaxis.axis_label = x_label, y_label
    return f


class ExplorerPage:
    """One browser tab: widgets and figures bound to a session (module docstring)."""

    def __init__(self, session: ExploreSession, save_design: Callable[[ExploreSession], str],
                 add_to_report: Callable[[ExploreSession], str]) -> None:
        self.session = session
        self._save, self._report = save_design, add_to_report
        self._pending = False
        self._echo: dict[str, float] = {}
        self.evaluations = 0
        self.doc: Any = None
        self.commit = TextInput(value="", visible=False, name="commit", css_classes=["rt-commit"])
        self.commit.on_change("value", self._on_commit)
        self.sliders: dict[str, Slider] = {}
        self.boxes: dict[str, TextInput] = {}
        self.errors: dict[str, Div] = {}
        self.metrics = Div(text="", name="metrics", width=430, css_classes=["rt-metrics-table"])
        self.status = Div(text="", name="status", width=430, css_classes=["rt-status"])
        self.message = Div(text="", name="message", width=430, css_classes=["rt-message"])
        self.sources = {k: ColumnDataSource(data=dict(x=[], y=[])) for k in
                        ("mag", "phase", "sens", "pole", "zero", "resp", "resp0", "psd", "psd0", "psdb", "approx")}
        self.band = ColumnDataSource(data=dict(x=[], lo=[], hi=[]))

    # ------------------------------------------------------------------ building
    def _control_widgets(self, c: Control) -> Any:
        label = f"{c.name} [{c.unit}]" if c.unit not in ("-", "") else c.name
        box = TextInput(value=f"{c.value:.6g}", title=label, width=130, name=f"box-{c.name}",
                        css_classes=[f"rt-box-{c.name}"])
        err = Div(text="", visible=False, name=f"error-{c.name}", styles={"color": "#cf222e"}, width=300,
                  css_classes=[f"rt-error-{c.name}"])
        self.boxes[c.name], self.errors[c.name] = box, err
        if c.owner != "controller":                # a setting, a vehicle or a scenario value: a number box
            self._validate(c, box, err, None)
            return column(box, err)
        lo, hi = _slider_position(c, c.slider_low), _slider_position(c, c.slider_high)
        slider = Slider(start=lo, end=hi, value=min(max(_slider_position(c, c.value), lo), hi),
                        step=(hi - lo) / 400.0, title=("log10 " if c.log else "") + label, width=260,
                        name=f"slider-{c.name}", show_value=False, css_classes=[f"rt-slider-{c.name}"])
        slider.on_change("value", lambda attr, old, new, name=c.name: self._on_slider(name, new))
        self.sliders[c.name] = slider
        self._validate(c, box, err, slider)
        return column(row(slider, box), err)

    def _choice_widget(self, name: str, options: tuple[str, ...], value: str) -> Any:
        sel = Select(title=name, value=value, options=list(options), width=200, name=f"select-{name}",
                     css_classes=[f"rt-select-{name}"])
        err = Div(text="", visible=False, styles={"color": "#cf222e"}, width=300, css_classes=[f"rt-error-{name}"])
        self.errors[name] = err
        sel.on_change("value", lambda attr, old, new, name=name: self._change(name, new))
        return column(sel, err)

    def _validate(self, c: Control, box: TextInput, err: Div, slider: Slider | None) -> None:
        box.js_on_change("value", CustomJS(args=dict(box=box, err=err, commit=self.commit, slider=slider),
                                           code=VALIDATE_JS.replace("SPEC", json.dumps(c.as_dict()))))

    def _figures(self) -> Any:
        s = self.sources
        loop_w = (float(LOOP_W_RAD_S[0]), float(LOOP_W_RAD_S[-1]))
        psd_f = (float(PSD_F_HZ[0]), float(PSD_F_HZ[-1]))
        mag = _figure("loop L = K G", y_label="|L| [dB]", name="fig-loop-mag", x_range=loop_w)
        mag.line("x", "y", source=s["mag"], line_width=2)
        mag.add_layout(Span(location=0.0, dimension="width", line_dash="dashed", line_color="gray"))
        phase = _figure("phase of L", x_label="ω [rad/s]", y_label="∠L [deg]", name="fig-loop-phase",
                        x_range=loop_w)
        phase.line("x", "y", source=s["phase"], line_width=2)
        phase.add_layout(Span(location=-180.0, dimension="width", line_dash="dashed", line_color="gray"))
        sens = _figure("sensitivity |S| = |1/(1 + L)|", x_label="ω [rad/s]", y_label="|S|", name="fig-sens",
                       x_range=loop_w)
        self.band_renderer = sens.varea("x", "lo", "hi", source=self.band, fill_alpha=0.25, fill_color="orange",
                                        legend_label="perturbed plants")
        sens.line("x", "y", source=s["sens"], line_width=2, legend_label="nominal")
        sens.legend.location = "top_left"
        poles = _figure("closed-loop poles (×), zeros of L (○)", x_axis="linear", x_label="Re [1/s]",
                        y_label="Im [rad/s]", name="fig-poles")
        poles.scatter("x", "y", source=s["pole"], marker="x", size=9, line_width=2)
        poles.scatter("x", "y", source=s["zero"], marker="circle", size=8, fill_color=None, line_color="firebrick")
        poles.add_layout(Span(location=0.0, dimension="height", line_color="gray"))
        evaluation = self.session.assessment().evaluation.name
        resp_title, resp_label = (("passenger lateral acceleration on the curve", "[%g]") if evaluation == "tilt"
                                  else ("suspension deflection on the gradient entry", "[mm]"))
        resp = _figure(resp_title, x_axis="linear", x_label="t [s]", y_label=resp_label, name="fig-response")
        resp.line("x", "y", source=s["resp0"], line_color="gray", line_dash="dashed",
                  legend_label="non-tilting" if evaluation == "tilt" else "passive")
        resp.line("x", "y", source=s["resp"], line_width=2, legend_label="design")
        psd = _figure("acceleration PSD", y_axis="log", x_label="f [Hz]", y_label="[(m/s²)²/Hz]", name="fig-psd",
                      x_range=psd_f)
        psd.line("x", "y", source=s["psd0"], line_color="gray", line_dash="dashed", legend_label="reference")
        psd.line("x", "y", source=s["psd"], line_width=2, legend_label="design")
        psd.line("x", "y", source=s["psdb"], line_color="green", legend_label="bending part")
        approx = _figure("fractional approximant error |K̂/K − 1|", y_axis="log", x_label="ω [rad/s]",
                         y_label="[%]", name="fig-approx", x_range=loop_w)
        approx.line("x", "y", source=s["approx"], line_width=2)
        self.approx_figure = approx
        s = self.sources
        #: figure → (x axis from these sources or fixed, y axis from these sources, log y)
        pz = [s["pole"], s["zero"]]
        self.axes = [(mag, None, [s["mag"]], False), (phase, None, [s["phase"]], False),
                     (sens, None, [s["sens"], self.band], False), (poles, pz, pz, False),
                     (resp, [s["resp"], s["resp0"]], [s["resp"], s["resp0"]], False),
                     (psd, None, [s["psd"], s["psd0"], s["psdb"]], True), (approx, None, [s["approx"]], True)]
        # one toolbar for all figures: each toolbar of its own is a shadow DOM the page restyles on every redraw
        return gridplot([[mag, sens], [phase, poles], [resp, psd], [approx, None]], merge_tools=True,
                        toolbar_location="right")

    def build(self, doc: Any) -> None:
        """Lay the page out in ``doc`` and draw the first point."""
        self.doc = doc
        controls = self.session.controls()
        save = Button(label="save design", name="save", button_type="primary", width=140, css_classes=["rt-save"])
        save.on_click(lambda: self._action(self._save, "saved"))
        report = Button(label="add to report", name="report", width=140, css_classes=["rt-report"])
        report.on_click(lambda: self._action(self._report, "added to"))
        a = self.session.assessment()
        head = Div(text=_CSS + f"<h2>railtune explore — {html.escape(self.session.kind)} / "
                   f"{html.escape(self.session.family)}</h2><p>{html.escape(self.session.title)}</p>"
                   + "".join(f"<p>goal: {html.escape(g)}</p>" for g in self.session.goal_text()), width=860)
        choices = self.session.choices()
        ctrl = column(Div(text=f"<b>controller</b> {html.escape(a.family.description)}"),
                      *[self._control_widgets(c) for c in controls if c.owner in ("controller", "setting")],
                      *[self._choice_widget(n, o, v) for n, owner, o, v in choices if owner == "controller"])
        side = column(Div(text="<b>vehicle and track</b>"),
                      *[self._choice_widget(n, o, v) for n, owner, o, v in choices if owner != "controller"],
                      *[self._control_widgets(c) for c in controls if c.owner in ("vehicle", "scenario")], width=330)
        left = column(ctrl, row(save, report), self.message, self.metrics, self.status, self.commit)
        doc.title = f"railtune explore: {self.session.kind}"
        doc.add_root(column(head, row(left, self._figures(), side)))
        self.refresh()

    # ------------------------------------------------------------------ events
    def _on_slider(self, name: str, position: float) -> None:
        if self._echo.get(name) == position:
            self._echo.pop(name)
            return
        c = self.session.control(name)
        value = round_sig(10.0 ** position if c.log else position)
        if value == self.session.values.get(name):
            return
        self._change(name, value)

    def _on_commit(self, attr: str, old: str, new: str) -> None:
        if not new:
            return
        msg = json.loads(new)
        name, value = msg["name"], float(msg["value"])
        c = self.session.control(name)
        if c.param.kind == "int":
            value = int(value)
        if name in self.sliders:                   # move the slider to the typed value (widening its range)
            s = self.sliders[name]
            pos = _slider_position(c, value)
            s.start, s.end = min(s.start, pos), max(s.end, pos)
            if abs(s.value - pos) > s.step / 2:       # not the echo of a slider move (rounded to 6 digits)
                self._echo[name] = pos
                s.value = pos
        if value != self.session.values.get(name, c.value):
            self._change(name, value)

    def _change(self, name: str, value: Any) -> None:
        try:
            self.session.set(name, value)
        except Exception as exc:                   # a combination the page cannot check alone (the model's own)
            self.errors[name].text = html.escape(str(exc))
            self.errors[name].visible = True
            return
        self.errors[name].visible = False
        if name in self.boxes:
            self.boxes[name].value = f"{value:.6g}"
        if not self._pending:
            self._pending = True
            self.doc.add_next_tick_callback(self.refresh)

    def _action(self, act: Callable[[ExploreSession], str], verb: str) -> None:
        try:
            path = act(self.session)
        except Exception as exc:
            self.message.text = f"<span class='rt-fail'>{html.escape(str(exc))}</span>"
            return
        self.message.text = f"{verb} <code>{html.escape(path)}</code>"

    # ------------------------------------------------------------------ drawing
    def refresh(self) -> None:
        """Compute the current point (metrics and curves) and send what changed."""
        self._pending = False
        t0 = time.perf_counter()
        if self.doc is not None:
            self.doc.hold("combine")               # one message, one redraw in the page
        try:
            self._refresh(t0)
        finally:
            if self.doc is not None:
                self.doc.unhold()

    def _refresh(self, t0: float) -> None:
        rows = self.session.metric_rows()
        curves = self.session.curves()
        self.evaluations += 1
        stable = self.session.stable()
        body = []
        for key, unit, value, verdict in rows:
            shown = value if stable or key == "stable" else "unstable"
            badge = f"<span class='rt-{verdict}'>{verdict}</span>" if verdict else ""
            body.append(f"<tr data-metric='{key}'><td>{key}</td><td class='value'>{html.escape(shown)}</td>"
                        f"<td>{html.escape(unit)}</td><td>{badge}</td></tr>")
        banner = "" if stable else "<p><span class='rt-unstable' data-metric='verdict'>unstable</span></p>"
        self.metrics.text = (_CSS + banner + "<table class='rt-metrics'><tr><th>metric</th><th>value</th>"
                             "<th>unit</th><th>goal</th></tr>" + "".join(body) + "</table>")
        self._draw(curves)
        ms = 1e3 * (time.perf_counter() - t0)
        self.status.text = (f"<span data-evaluations='{self.evaluations}'>evaluation {self.evaluations}: "
                            f"{ms:.0f} ms in Python</span>")

    def _draw(self, c: dict[str, Any]) -> None:
        def put(key: str, x: str, y: str) -> None:
            src = self.sources[key]
            new = dict(x=c[x], y=c[y]) if x in c and y in c else dict(x=[], y=[])
            if all(new[k] is src.data.get(k) for k in ("x", "y")):
                return                             # the plant's curves (memoised): nothing to send or redraw
            src.data = new

        put("mag", "w", "loop_mag_db")
        put("phase", "w", "loop_phase_deg")
        put("sens", "w", "sens_mag")
        put("pole", "pole_re", "pole_im")
        put("zero", "zero_re", "zero_im")
        resp, resp0 = (("accel_pct_g", "accel_passive_pct_g") if "accel_passive_pct_g" in c
                       else ("deflection_mm", "deflection_passive_mm"))
        put("resp", "t", resp)
        put("resp0", "t", resp0)
        put("psd", "psd_f", "psd")
        put("psd0", "psd_f", "psd_passive")
        put("psdb", "psd_f", "psd_bending")
        put("approx", "approx_w", "approx_mag_err_pct")
        self.approx_figure.visible = "approx_mag_err_pct" in c
        if "sens_band_low" in c:
            self.band.data = dict(x=c["w"], lo=c["sens_band_low"], hi=c["sens_band_high"])
        else:
            self.band.data = dict(x=[], lo=[], hi=[])
        self.band_renderer.visible = "sens_band_low" in c
        for fig, xs, ys, log in self.axes:
            for rng, sources, is_log in ((fig.x_range, xs, False), (fig.y_range, ys, log)):
                if sources is None:
                    continue
                on_x = rng is fig.x_range
                cols = [src.data[k] for src in sources for k in src.data if (k == "x") == on_x]
                new = next_range((rng.start, rng.end), cols, is_log)
                if new is not None and new != (rng.start, rng.end):
                    rng.start, rng.end = new
