"""``railtune describe [KIND] [--controller FAMILY]`` and ``railtune plugins``: what the registries hold.

Everything printed comes from the declarations (:mod:`railtune.params` fields of the vehicles, scenarios and
controller families; the registries of :mod:`railtune.registry`): the same names, units, defaults and
ranges the ``--set`` checks, the study files and the docs use.
"""

from __future__ import annotations

from collections.abc import Sequence

from railtune.params import REQUIRED, Param

__all__ = ["describe_text", "plugins_text", "reference_markdown"]


def _default(p: Param) -> str:
    if p.default is REQUIRED:
        return "(required)"
    if p.default is None:
        return "-"
    if isinstance(p.default, float):
        return f"{p.default:g}"
    return str(p.default)


def _table(title: str, params: Sequence[Param]) -> list[str]:
    if not params:
        return []
    rows = [(p.name + "".join(f" | {a}" for a in p.aliases), _default(p), p.unit, p.range_text(), p.doc)
            for p in params]
    widths = [max(len(r[i]) for r in rows) for i in range(4)]
    out = [title]
    for r in rows:
        out.append("  " + "  ".join(r[i].ljust(widths[i]) for i in range(4)) + "  " + r[4])
    return out + [""]


def describe_text(kind: str | None = None, family: str | None = None) -> str:
    """The text of ``railtune describe`` (module docstring)."""
    from railtune.controllers.registry import FAMILIES, families_for
    from railtune.metrics.registry import evaluation_of
    from railtune.models.registry import VEHICLES, vehicle_class
    from railtune.params import parameters_of
    from railtune.spec import family_for

    if kind is None:
        lines = ["vehicle kinds (railtune assess KIND --controller FAMILY --set NAME=VALUE ...):"]
        for name, cls in VEHICLES.items():
            lines.append(f"  {name:<12} {cls.title}  [evaluation {cls.evaluation}; provider {VEHICLES.provider(name)}]")
            lines.append(f"  {'':<12} families: " + ", ".join(families_for(name)))
        lines.append("")
        lines.append("controller families:")
        for name, fam in FAMILIES.items():
            lines.append(f"  {name:<22} {fam.description}")
        return "\n".join(lines) + "\n"
    cls = vehicle_class(kind)
    ev = evaluation_of(cls)
    scen = parameters_of(ev.scenario)
    names = {p.name for p in scen}
    lines = [f"{kind}: {cls.title}", ""]
    lines += _table(f"scenario ({ev.name} evaluation):", scen)
    lines += _table("vehicle parameters:", [p for p in cls.parameters() if p.name not in names])
    lines += _table("vehicle options:", cls.options())
    if ev.name == "vertical":
        from railtune.implementation.sampled import IMPLEMENTATION_PARAMS

        lines += _table("digital implementation (fs > 0: the sampled-data loop):", IMPLEMENTATION_PARAMS)
    lines.append("metrics: " + ", ".join(f"{m.key} [{m.unit}]" for m in ev.metrics))
    lines.append("")
    if family is None:
        lines.append("controller families: " + ", ".join(families_for(kind)))
    else:
        fam = family_for(kind, family)
        lines += _table(f"controller {fam.name}: {fam.description}", fam.params)
        if fam.alternatives:
            lines.append("  alternatives: " + ", ".join(f"{a} for {t}" for a, t in fam.alternatives.items()))
    return "\n".join(lines).rstrip() + "\n"


def reference_markdown() -> str:
    """``railtune describe --markdown``: every vehicle, scenario, controller family and metric of the registries
    as Markdown tables — ``docs/parameters.md`` is this text (a test keeps them equal)."""
    from railtune.controllers.registry import FAMILIES, families_for
    from railtune.metrics.registry import EVALUATIONS
    from railtune.models.registry import VEHICLES
    from railtune.params import param_table, parameters_of

    out = ["# Parameters, families and metrics", "",
           "Generated from the declarations by `railtune --no-plugins describe --markdown > docs/parameters.md`;",
           "`tests/test_docs.py` fails when this file and the declarations differ. Every name below is a",
           "`--set NAME=VALUE` of the CLI and a key of its study-file section; aliases are older names still",
           "accepted.", ""]
    out += ["## Evaluations and their scenarios", ""]
    for name, ev in EVALUATIONS.items():
        out += [f"### `{name}`: {ev.description}", "", f"Scenario `{ev.scenario.__name__}`:", "",
                param_table(parameters_of(ev.scenario)), "", "| metric | unit | better | meaning |",
                "|---|---|---|---|"]
        out += [f"| `{m.key}` | {m.unit} | {m.better} | " + m.doc.replace("|", "\\|") + " |" for m in ev.metrics]
        out.append("")
    out += ["## Vehicles", ""]
    for name, cls in VEHICLES.items():
        out += [f"### `{name}`: {cls.title}", "", f"Evaluation `{cls.evaluation}`; controller families: "
                + ", ".join(f"`{f}`" for f in families_for(name)) + ".", ""]
        for group in ("actuators", "measurements", "disturbances"):
            out.append(f"- {group}: " + ", ".join(f"`{s.name}` [{s.unit}] {s.doc}" for s in getattr(cls, group)))
        out += ["", param_table(cls.parameters()), ""]
        if cls.options():
            out += ["Options:", "", param_table(cls.options()), ""]
    from railtune.implementation.sampled import IMPLEMENTATION_PARAMS

    out += ["## Digital implementation", "",
            "`fs` > 0 assesses the sampled-data loop (zero-order hold, the controller "
            "discretised by `c2d`, an optional computation delay) of a vertical vehicle "
            "(`railtune.implementation.sampled`), the side view (`railtune.implementation.sampled_side_view`) or the "
            "tilt vehicle (`railtune.implementation.sampled_tilt`).", "",
            param_table(IMPLEMENTATION_PARAMS), ""]
    out += ["## Controller families", ""]
    for name, fam in FAMILIES.items():
        out += [f"### `{name}`: {fam.description}", "", "Vehicles: " + ", ".join(f"`{v}`" for v in fam.vehicles)
                + (f"; measures `{fam.measured}`" if fam.measured else "") + ".", ""]
        if fam.params:
            out += [fam.table(), ""]
        if fam.alternatives:
            out += ["Alternatives: " + ", ".join(f"`{a}` for `{t}`" for a, t in fam.alternatives.items()) + ".", ""]
    return "\n".join(out).rstrip() + "\n"


def plugins_text() -> str:
    """The text of ``railtune plugins``: every entry point of the ``railtune.plugins`` group."""
    from railtune.registry import DISABLE_ENV, ENTRY_POINT_GROUP, plugin_records, plugins_disabled

    if plugins_disabled():
        return f"plugin autoloading is off ({DISABLE_ENV} is set, or --no-plugins)\n"
    recs = plugin_records()
    if not recs:
        return f"no plugins installed (entry-point group {ENTRY_POINT_GROUP!r})\n"
    lines = []
    for r in recs:
        lines.append(f"{r.name} = {r.value}  ({r.distribution} {r.version})")
        if r.error:
            lines.append(f"  failed to load: {r.error}")
        for item in r.registered:
            lines.append(f"  registered {item}")
    return "\n".join(lines) + "\n"
