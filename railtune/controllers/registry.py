"""The controller-family registry: every family, declared once (:class:`~railtune.controllers.family.Family`).

    from railtune.controllers.registry import FAMILIES, family, families_for, make_controller

    family("self-zero-skyhook").table()            # the parameter table (docs, CLI help)
    families_for("tilt")                           # ['pid', 'zn-original', ..., 'fopid', 'precedence', ...]
    make_controller("skyhook", {"c_t": 150e3})     # defaults filled in, names and ranges checked

Built-in families are declared in :func:`_builtin_families` (one entry each); other packages add theirs with
:func:`register_family`, usually from a ``railtune.plugins`` entry point (:mod:`railtune.registry`).
``QUARTER_CAR_FAMILIES`` is the first wave's name → family mapping for the quarter car, kept for scripts.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from railtune.controllers.family import Family
from railtune.controllers.fractional_skyhook import parse_band
from railtune.errors import ParameterError
from railtune.registry import Registry, as_mapping

__all__ = ["Family", "FAMILIES", "register_family", "family", "families_for", "make_controller",
           "QUARTER_CAR_FAMILIES", "TILT_FAMILIES", "parse_band"]


#: The evaluations whose vehicles the skyhook families fit (a local skyhook per bogie on the side view).
SKYHOOK_EVALUATIONS = ("vertical", "side-view")


def _builtin_families() -> None:
    from railtune.controllers import fopid, fractional_skyhook, pid, precedence, published, skyhook, ultimate
    from railtune.models.quarter_car_batch import passive_batch
    from railtune.params import parameters_of

    fr = fractional_skyhook

    def fractional(name: str, cls: type, description: str, defaults: Mapping[str, Any],
                   reference: Mapping[str, Any], extra: tuple = ()) -> Family:
        approx = (*fr.APPROXIMATION_PARAMS, *extra)
        settings = tuple(p.name for p in approx)

        def build(p: dict[str, Any], vehicle: Any = None) -> Any:
            numeric = {k: v for k, v in p.items() if k not in settings}
            return cls(**numeric, approx=fr.Approximation.from_settings(**{k: p[k] for k in settings}))

        def batch(m, k_s, c_s, k_d, params, settings_=None):
            return fr.fractional_quarter_car_batch(name, m, k_s, c_s, k_d, params, settings_ or {})

        def exact(params: Mapping[str, Any], s: Any) -> Any:
            return fr.exact_response_batch(name, params, s)

        return Family(name, description, ("quarter-car",), (*parameters_of(cls), *approx), build,
                      defaults=defaults, measured="zm_ddot", batch={"quarter-car": batch},
                      evaluations=SKYHOOK_EVALUATIONS, exact_response=exact, reference=reference, settings=settings)

    register_family(Family("passive", "passive damper c_s in series with k_d (Fig. 1(a))", ("quarter-car",), (),
                           lambda p, vehicle=None: None, batch={"quarter-car": passive_batch},
                           evaluations=SKYHOOK_EVALUATIONS))
    register_family(Family("skyhook", "pure skyhook f = −c_t ż_m (pCsky)", ("quarter-car",),
                           parameters_of(skyhook.PureSkyhook), lambda p, vehicle=None: skyhook.PureSkyhook(**p),
                           measured="zm_dot", batch={"quarter-car": skyhook.skyhook_quarter_car_batch},
                           realisation_batch=skyhook.skyhook_realisation_batch,
                           reference={"c_t": 190e3}, evaluations=SKYHOOK_EVALUATIONS))
    register_family(Family("self-zero-skyhook", "practical skyhook, self-zero integrator with 2nd-order HPF (iCsky)",
                           ("quarter-car",), parameters_of(skyhook.SelfZeroSkyhook),
                           lambda p, vehicle=None: skyhook.SelfZeroSkyhook(**p), defaults={"c_t": 190e3},
                           measured="zm_ddot", batch={"quarter-car": skyhook.self_zero_quarter_car_batch},
                           realisation_batch=skyhook.self_zero_realisation_batch,
                           reference={"c_t": 79.61e3, "w_fc": 1.59, "zeta": 0.707}, evaluations=SKYHOOK_EVALUATIONS))
    register_family(fractional("fo-skyhook", fr.FractionalSkyhook,
                               "fractional skyhook k_t s^(-1/n) on body acceleration (tpCsky)",
                               {"k_t": 42286.7, "n": 1.14}, {"k_t": 42286.7, "n": 1.14}))
    register_family(fractional("fo-integrator-skyhook", fr.FractionalIntegratorSkyhook,
                               "fractional integrator with 2nd-order HPF (tiCsky)", {"k_t": 190e3},
                               {"k_t": 190e3, "n": 0.8, "w_fc": 1.5, "zeta": 0.707}))
    register_family(fractional("fo-self-zero-skyhook", fr.FractionalSelfZeroSkyhook,
                               "fractional self-zero integrator (s/(s^2+2 zeta w_fc s+w_fc^2))^(1/n) (tifCsky)",
                               {"k_t": 190e3}, {"k_t": 190e3, "n": 0.71, "w_fc": 2.02, "zeta": 0.62},
                               extra=(fr.APPROX_MARGIN_PARAM,)))

    from railtune.models.side_view import ModalSkyhook

    def build_modal(p: dict[str, Any], vehicle: Any = None) -> Any:
        lc = getattr(vehicle, "l_c", None)
        return ModalSkyhook(**p) if lc is None else ModalSkyhook(**p, l_c=lc)

    register_family(Family("modal-skyhook", "modal skyhook: bounce force -c_z z_B' and pitch moment -c_theta "
                           "theta_B' from the body velocities above the bogies", ("side-view",),
                           tuple(q for q in parameters_of(ModalSkyhook) if q.name != "l_c"), build_modal,
                           measured="zm_dot", needs_vehicle=True,
                           reference={"c_z": 380e3, "c_theta": 380e3 * 9.5 ** 2}))

    def build_pid(p: dict[str, Any], vehicle: Any = None) -> Any:
        kp = p["kp"]
        ti = p["ti"] if "ti" in p else kp / p["ki"]
        td = p["td"] if "td" in p else p["kd"] / kp
        return pid.PID(kp=kp, ti=ti, td=td, N=p["N"])

    register_family(Family("pid", "PID with filtered derivative kp (1 + 1/(ti s) + td s/(s/N + 1)), eq. (10)",
                           ("tilt",), parameters_of(pid.PID), build_pid, alternatives={"ki": "ti", "kd": "td"},
                           reference={"kp": 0.1947, "ti": 0.2064, "td": 0.1032}))

    def zn(variant: str) -> Family:
        def build(p: dict[str, Any], vehicle: Any = None) -> Any:
            if vehicle is None:
                from railtune.models.tilt import TiltEndView

                vehicle = TiltEndView()
            k_u, T_u = ultimate.ultimate_gain(vehicle.loop_plant())
            return pid.ziegler_nichols(k_u, T_u, variant, N=p["N"])

        n_param = next(q for q in parameters_of(pid.PID) if q.name == "N")
        return Family(f"zn-{variant}", f"Ziegler–Nichols PID ({variant}) from the loop plant's ultimate gain (§4.1)",
                      ("tilt",), (n_param,), build, needs_vehicle=True, reference={"N": 1000.0})

    register_family(zn("original"))
    register_family(zn("detuned"))

    from railtune.params import Param

    rows = tuple(published.TABLE4_ROWS)
    register_family(Family("table4", "a printed Table 4 controller of tilt-pid-2017", ("tilt",),
                           (Param("row", "CF8", "-", "Table 4 row", "tilt-pid-2017 Table 4", kind="choice",
                                  choices=rows),),
                           lambda p, vehicle=None: published.table4_pid(p["row"]), reference={"row": "CF8"}))
    register_family(Family("fopid", "fractional-order PID kp [1 + s^(-lam)/ti + td s^mu N/(s + N)] (Oustaloup)",
                           ("tilt",), parameters_of(fopid.FOPID), lambda p, vehicle=None: fopid.FOPID(**p),
                           reference={"kp": 0.1947, "ti": 0.2064, "td": 0.1032}))

    register_family(Family("precedence", "tilt with precedence: low-passed cant deficiency measured one vehicle "
                           "ahead, previewed, scaled (kappa) and followed by the local servo loop", ("tilt",),
                           parameters_of(precedence.PrecedenceTilt),
                           lambda p, vehicle=None: precedence.PrecedenceTilt(**p),
                           settings=("filter_type", "leading", "lag_compensation"),
                           reference={"cutoff_hz": 0.5, "filter_order": 2}, aliases=("tilt-precedence",)))
    register_family(Family("non-tilting", "the non-tilting vehicle (delta_ti = 0): the reference at its reduced "
                           "speed", ("tilt",), (), lambda p, vehicle=None: None))


#: Every controller family by name (built-ins and plugins).
FAMILIES: Registry[Family] = Registry("controller family", _builtin_families, error_name="controller")


def register_family(fam: Family, replace: bool = False) -> Family:
    """Add a family (from a plugin, a notebook or a test); its declaration is checked first."""
    if not isinstance(fam, Family):
        from railtune.errors import ParameterTypeError

        raise ParameterTypeError("family", fam, "a railtune.controllers.family.Family")
    return FAMILIES.register(fam.name, fam, fam.aliases, replace=replace)


def family(name: str) -> Family:
    """The family declared under ``name`` (or an alias); unknown names list the valid ones."""
    return FAMILIES.get(name)


def families_for(vehicle_kind: str) -> list[str]:
    """Names of the families that fit vehicles of ``vehicle_kind`` (declared for it, or for its evaluation and
    its measurements), in declaration order."""
    from railtune.models.registry import VEHICLES

    cls = VEHICLES.get(vehicle_kind) if vehicle_kind in VEHICLES else None
    return [n for n, f in FAMILIES.items() if f.fits(vehicle_kind) or (cls is not None and f.fits_vehicle(cls))]


def make_controller(name: str, params: Mapping[str, Any] | None = None,
                    families: Mapping[str, Family] | None = None, vehicle: Any = None) -> Any:
    """Build a controller of family ``name`` from ``params`` (defaults filled in; unknown names refused).

    Returns ``None`` for the passive vehicle. ``families`` restricts the lookup (default: the registry).
    """
    if families is not None:
        if name not in families:
            raise ParameterError("controller", name, "one of " + ", ".join(families))
        fam = families[name]
    else:
        fam = family(name)
    return fam.make(params or {}, vehicle)


class _FamilyView(Mapping[str, Family]):
    """A live read-only view of the registry restricted to one vehicle kind (the first wave's dicts)."""

    def __init__(self, kind: str) -> None:
        self.kind = kind

    def _data(self) -> dict[str, Family]:
        return as_mapping(FAMILIES, lambda f: f.fits(self.kind))

    def __getitem__(self, key: str) -> Family:
        return self._data()[key]

    def __iter__(self):
        return iter(self._data())

    def __len__(self) -> int:
        return len(self._data())

    def __repr__(self) -> str:
        return f"families for {self.kind}: {list(self._data())}"


#: Families of the quarter car (a view of :data:`FAMILIES`).
QUARTER_CAR_FAMILIES: Mapping[str, Family] = _FamilyView("quarter-car")
#: Families of the tilt vehicle (a view of :data:`FAMILIES`).
TILT_FAMILIES: Mapping[str, Family] = _FamilyView("tilt")


