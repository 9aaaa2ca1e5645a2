"""An FMI 2.0 model-exchange FMU linearised at its initial state: ẋ = A x + B u, y = C x + D u (issue 17, item 6).

:func:`linearise_fmu` loads the FMU with FMPy (the reference FMI implementation in Python), applies the given
start values (its parameters), initialises it at t = 0 (event iteration included) and differentiates

    f(x, u) = the state derivatives,  g(x, u) = the named outputs

at the initial state x₀ and the inputs' start values u₀:

* ``"directional"`` — the FMU's own ``fmi2GetDirectionalDerivative``, one column per state and input (exact
  when the FMU's Jacobian is; FMI 2.0 §3.2.1);
* ``"finite-differences"`` — central differences, column j with the step h_j = step · max(|x₀ⱼ|, nominal_j)
  (the variable's ``nominal``, 1 when undeclared); the truncation error is O(h²) (zero for a linear model), the
  rounding error ≈ ε·|f|/h, so the default step ∛ε ≈ 6e-6 balances them (Nocedal & Wright, *Numerical
  Optimization*, 2nd ed., §8.1);
* ``"auto"`` — directional when the FMU declares ``providesDirectionalDerivative``, else finite differences.

A co-simulation-only FMU is refused: it integrates its states internally, so its derivatives are not available
and a linearisation from its step response would depend on the FMU's solver (no reliable linearisation).
Everything the user names is checked against the model description (a variable that does not exist, one of
another type, an actuator that is not an input); a file that is not an FMU, an FMU without a binary for this
platform, an FMU whose calls fail are each a :class:`~railtune.errors.ParameterError` naming ``fmu``.

When the initial point is not an equilibrium (max |ẋ₀| above 1e-9 relative to the state derivatives' scale) a
:class:`LinearisationWarning` says so: the model then holds for small deviations around that point only.
Results are cached per file (path, size, modification time) and settings, so a sweep linearises once per
process.
"""

from __future__ import annotations

import math
import shutil
import tempfile
import warnings
import zipfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from railtune.errors import ParameterError
from railtune.params import suggest

__all__ = ["FmuLinearisation", "linearise_fmu", "parse_start_values", "LinearisationWarning", "METHODS",
           "DEFAULT_STEP"]

METHODS = ("auto", "directional", "finite-differences")
#: The central differences' relative step: the cube root of the double precision ε.
DEFAULT_STEP = float(np.cbrt(np.finfo(float).eps))

_CACHE: dict[tuple, FmuLinearisation] = {}
_CACHE_SIZE = 32


class LinearisationWarning(UserWarning):
    """The FMU's initial point is not an equilibrium."""


@dataclass(frozen=True, eq=False)
class FmuLinearisation:
    """The linear model of an FMU: matrices, the FMU's state names, the point and how it was found."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    x0: np.ndarray
    u0: np.ndarray
    xdot0: np.ndarray
    method: str
    model_name: str


def parse_start_values(text: str, name: str = "start") -> dict[str, float]:
    """``"m=40e3; k_s=7e5"`` (``;`` or ``,`` between assignments) → {name: value}; a malformed entry raises."""
    out: dict[str, float] = {}
    for part in [p.strip() for p in text.replace(",", ";").split(";") if p.strip()]:
        key, eq, value = part.partition("=")
        try:
            number = float(value)
        except ValueError:
            number = math.nan
        if not eq or not key.strip() or not math.isfinite(number):
            raise ParameterError(name, text, "assignments NAME=VALUE (finite numbers) separated by ';'",
                                 f"cannot read {part!r}")
        out[key.strip()] = number
    return out


def _model_description(path: Path):
    from fmpy import read_model_description

    if not path.is_file():
        raise ParameterError("fmu", str(path), "an existing FMU file (.fmu)")
    if not zipfile.is_zipfile(path):
        raise ParameterError("fmu", str(path), "an FMU: a ZIP archive with modelDescription.xml",
                             "this file is not a ZIP archive")
    with zipfile.ZipFile(path) as zf:
        if "modelDescription.xml" not in zf.namelist():
            raise ParameterError("fmu", str(path), "an FMU: a ZIP archive with modelDescription.xml",
                                 "the archive has no modelDescription.xml")
    try:
        md = read_model_description(str(path), validate=False)
    except Exception as exc:  # FMPy raises plain Exceptions (XML syntax, schema) on a broken description
        raise ParameterError("fmu", str(path), "an FMU with a readable modelDescription.xml", str(exc)) from None
    if md.fmiVersion != "2.0":
        raise ParameterError("fmu", str(path), "an FMI 2.0 FMU", f"this one is FMI {md.fmiVersion}")
    if md.modelExchange is None:
        raise ParameterError("fmu", str(path), "a model-exchange FMU",
                             "this one is co-simulation only: its solver hides the state derivatives, so there is "
                             "no reliable linearisation")
    return md


def _variables(md, path: Path, names: Mapping[str, str], causality: str | None) -> list:
    """The model variables named by ``names`` (option → variable name), checked: Real, and of ``causality``."""
    by_name = {v.name: v for v in md.modelVariables}
    fitting = [v.name for v in md.modelVariables
               if v.type == "Real" and (causality is None or v.causality == causality)]
    kind = f"a Real {causality} variable" if causality else "a Real variable"
    out = []
    for option, var_name in names.items():
        var = by_name.get(var_name)
        if var is None or var.type != "Real" or (causality is not None and var.causality != causality):
            found = "" if var is None else f"{var_name!r} is a {var.type} {var.causality} variable"
            raise ParameterError(option, var_name, f"{kind} of the FMU {path.name}: " + ", ".join(fitting[:20]),
                                 found or suggest(var_name, fitting) or "no such variable")
        out.append(var)
    return out


def _key(path: Path, inputs, outputs, start, method, step) -> tuple:
    st = path.stat()
    return (str(path.resolve()), st.st_size, st.st_mtime_ns, tuple(inputs.items()), tuple(outputs.items()),
            tuple(sorted(start.items())), method, step)


def linearise_fmu(path: str | Path, inputs: Mapping[str, str], outputs: Mapping[str, str],
                  start: Mapping[str, float] | None = None, method: str = "auto",
                  step: float = DEFAULT_STEP) -> FmuLinearisation:
    """The FMU at ``path`` linearised at its initial state (module docstring).

    ``inputs`` and ``outputs`` map the caller's signal names (which also name the parameter in an error) to the
    FMU's variable names; the returned model's inputs and outputs are the caller's names, in that order."""
    path = Path(path)
    if method not in METHODS:
        raise ParameterError("linearisation", method, "one of " + ", ".join(METHODS))
    if not (math.isfinite(step) and 0.0 < step <= 0.1):
        raise ParameterError("fd_step", step, "a relative step in (0, 0.1]")
    start = dict(start or {})
    md = _model_description(path)
    key = _key(path, inputs, outputs, start, method, step)
    if key in _CACHE:
        return _CACHE[key]
    u_vars = _variables(md, path, inputs, "input")
    y_vars = _variables(md, path, outputs, None)
    settable = {v.name: v for v in md.modelVariables if v.causality in ("parameter", "input") and v.type == "Real"}
    for name in start:
        if name not in settable:
            raise ParameterError("start", name, f"a Real parameter or input of the FMU {path.name}: "
                                 + ", ".join(list(settable)[:20]), suggest(name, list(settable)) or "")
    s_vars = [settable[name] for name in start]
    directional = bool(md.modelExchange.providesDirectionalDerivative)
    if method == "directional" and not directional:
        raise ParameterError("linearisation", method, "auto or finite-differences",
                             "this FMU does not provide directional derivatives")
    use = "directional" if method in ("auto", "directional") and directional else "finite-differences"
    result = _linearise(path, md, u_vars, y_vars, {v.valueReference: start[v.name] for v in s_vars}, use, step)
    result = FmuLinearisation(*result[:4], result[4], tuple(inputs), tuple(outputs), *result[5:], use,
                              md.modelName)
    if len(_CACHE) >= _CACHE_SIZE:
        _CACHE.pop(next(iter(_CACHE)))
    _CACHE[key] = result
    scale = max(1.0, float(np.max(np.abs(result.A @ result.x0), initial=0.0)))
    if result.xdot0.size and float(np.max(np.abs(result.xdot0))) > 1e-9 * scale:
        warnings.warn(LinearisationWarning(
            f"fmu={path.name}: the initial point is not an equilibrium (max |dx/dt| = "
            f"{float(np.max(np.abs(result.xdot0))):.3g}); the linear model holds near that point only"), stacklevel=3)
    return result


def _linearise(path: Path, md, u_vars: Sequence, y_vars: Sequence, start: Mapping[int, float], use: str,
               step: float):
    import fmpy
    from fmpy.fmi2 import FMU2Model

    if fmpy.platform not in fmpy.supported_platforms(str(path)):
        raise ParameterError("fmu", str(path), f"an FMU with a binary for this platform ({fmpy.platform})",
                             "it has: " + (", ".join(fmpy.supported_platforms(str(path))) or "none"))
    x_vars = [d.variable.derivative for d in md.derivatives]
    dx_refs = [d.variable.valueReference for d in md.derivatives]
    u_refs = [v.valueReference for v in u_vars]
    y_refs = [v.valueReference for v in y_vars]
    nx = len(x_vars)
    tmp = tempfile.mkdtemp(prefix="railtune-fmu-")
    fmu = None
    try:
        fmpy.extract(str(path), unzipdir=tmp)
        fmu = FMU2Model(guid=md.guid, unzipDirectory=tmp, modelIdentifier=md.modelExchange.modelIdentifier,
                        instanceName="railtune_linearise")
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        if start:
            fmu.setReal(list(start), list(start.values()))
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        for _ in range(100):
            if not fmu.newDiscreteStates()[0]:
                break
        fmu.enterContinuousTimeMode()
        x0 = np.zeros(nx)
        if nx:
            fmu.getContinuousStates(x0.ctypes.data_as(_real_pointer()), nx)
        u0 = np.array(fmu.getReal(u_refs), float)
        dx = np.zeros(nx)

        def evaluate(x: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            if nx:
                xc = np.ascontiguousarray(x, float)
                fmu.setContinuousStates(xc.ctypes.data_as(_real_pointer()), nx)
            fmu.setReal(u_refs, list(map(float, u)))
            if nx:
                fmu.getDerivatives(dx.ctypes.data_as(_real_pointer()), nx)
            return dx.copy(), np.array(fmu.getReal(y_refs), float)

        f0, _ = evaluate(x0, u0)
        if use == "directional":
            jac = _directional(fmu, dx_refs + y_refs, [v.valueReference for v in x_vars] + u_refs)
        else:
            jac = _central(evaluate, x0, u0, [_nominal(v) for v in (*x_vars, *u_vars)], step)
        evaluate(x0, u0)
        fmu.terminate()
    except ParameterError:
        raise
    except Exception as exc:  # an FMI call that returned an error status, or a binary that does not load
        raise ParameterError("fmu", str(path), "an FMU whose model equations evaluate",
                             f"{type(exc).__name__}: {exc}") from None
    finally:
        if fmu is not None:
            try:
                fmu.freeInstance()
            except Exception:  # noqa: BLE001 - nothing left to release
                pass
        shutil.rmtree(tmp, ignore_errors=True)
    if not np.all(np.isfinite(jac)):
        raise ParameterError("fmu", str(path), "an FMU with a finite Jacobian at its initial point")
    A, B = jac[:nx, :nx], jac[:nx, nx:]
    C, D = jac[nx:, :nx], jac[nx:, nx:]
    return A, B, C, D, tuple(v.name for v in x_vars), x0, u0, f0


def _nominal(var) -> float:
    """The variable's declared ``nominal`` (FMPy keeps it as text), 1 when undeclared or unusable."""
    try:
        value = abs(float(var.nominal))
    except (TypeError, ValueError):
        return 1.0
    return value if math.isfinite(value) and value > 0.0 else 1.0


def _real_pointer():
    import ctypes

    return ctypes.POINTER(ctypes.c_double)


def _directional(fmu, unknown: list[int], known: list[int]) -> np.ndarray:
    """Columns ∂(ẋ, y)/∂(x_j or u_j) from the FMU's directional derivatives (one seed per column)."""
    cols = [np.array(fmu.getDirectionalDerivative(unknown, [ref], [1.0]), float) for ref in known]
    return np.column_stack(cols) if cols else np.zeros((len(unknown), 0))


def _central(evaluate, x0: np.ndarray, u0: np.ndarray, nominals: Sequence, step: float) -> np.ndarray:
    """Columns ∂(ẋ, y)/∂(x_j or u_j) by central differences (module docstring for the step)."""
    point = np.concatenate([x0, u0])
    nx = x0.size
    cols = []
    for j, nominal in enumerate(nominals):
        h = step * max(abs(point[j]), nominal)
        hi, lo = point.copy(), point.copy()
        hi[j] += h
        lo[j] -= h
        f_hi, y_hi = evaluate(hi[:nx], hi[nx:])
        f_lo, y_lo = evaluate(lo[:nx], lo[nx:])
        cols.append(np.concatenate([f_hi - f_lo, y_hi - y_lo]) / (hi[j] - lo[j]))
    return np.column_stack(cols)
