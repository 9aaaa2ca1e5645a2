"""Self-contained C99 source of a digital controller, with test vectors and a check program (issue 17).

:func:`c_sources` turns a :class:`~railtune.implementation.digital.DigitalController` into

* ``controller.h`` — the design it came from (a README block: family, parameters, vehicle, sample rate,
  method, K(s), the sections), the state type and ``<prefix>_init`` / ``_reset`` / ``_step``;
* ``controller.c`` — the coefficients as exact ``double`` literals (17 significant digits) and the step: each
  section in transposed direct form II, the same operations in the same order as :func:`scipy.signal.sosfilt`,
  so the float output equals the Python simulation to rounding; no allocation, no library beyond C99;
* ``test_vectors.csv`` — measurement y and command u = −K y per sample (a step then seeded noise), from
  :meth:`DigitalController.step_output`;
* ``controller_check.c`` — reads the CSV, runs the controller, prints the largest relative error and exits 1
  above ``1e-9`` (to run on the target's toolchain).
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import Any

import numpy as np

from railtune.errors import ParameterError
from railtune.implementation.ccode_fixed import fixed_declarations, fixed_header_lines, fixed_source
from railtune.implementation.digital import DigitalController
from railtune.implementation.fixedarith import FixedPointController

__all__ = ["c_sources", "test_vectors", "test_input", "C_TOLERANCE", "c_literal", "check_prefix", "c_comment"]

#: The check program's bound on the relative error of the float output (test vectors vs C).
C_TOLERANCE = 1e-9


def c_literal(x: float) -> str:
    """``x`` as a C double literal that reads back exactly (17 significant digits)."""
    s = f"{float(x):.17g}"
    return s if any(c in s for c in ".eEn") else s + ".0"


def check_prefix(prefix: str, longest: int = 31) -> str:
    """``prefix`` if it is a C identifier of at most ``longest`` characters (31: C99's significant length)."""
    if not re.fullmatch(rf"[A-Za-z_][A-Za-z0-9_]{{0,{longest - 1}}}", prefix):
        raise ParameterError("prefix", prefix, f"a C identifier of at most {longest} characters (letters, digits, "
                             "_; not starting with a digit)")
    return prefix


def test_vectors(dc: DigitalController, n: int = 2000, seed: int = 0,
                 fixed: FixedPointController | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(y, u): a unit step for the first quarter, then seeded Gaussian noise; u = −K y from rest. Fixed point:
    half the full scale, then uniform noise over the full scale (no input saturates), u its fixed arithmetic."""
    y = test_input(n, seed, None if fixed is None else fixed.full_scale)
    if not y.size:
        return y, y.copy()
    return y, (dc if fixed is None else fixed).step_output(y)


def test_input(n: int, seed: int, full_scale: float | None = None) -> np.ndarray:
    """The test vectors' measurement: a unit step for the first quarter, then seeded Gaussian noise; with a
    fixed-point ``full_scale``, half of it, then uniform noise over it (no input saturates)."""
    rng = np.random.default_rng(seed)
    if full_scale is not None:
        return full_scale * np.concatenate([np.full(n // 4, 0.5), rng.uniform(-1.0, 1.0, n - n // 4)])
    return np.concatenate([np.ones(n // 4), rng.standard_normal(n - n // 4)])


def _header_block(dc: DigitalController, meta: Mapping[str, Any], extra: list[str] | None = None) -> str:
    z, p, k = dc.continuous
    lines = ["railtune digital controller", "", *(f"{key}: {val}" for key, val in meta.items()),
             f"sample rate: {dc.fs:.17g} Hz (call {_name(meta)}_step once per sample)",
             f"discretisation: {dc.method}" + (f", prewarped at {dc.prewarp_hz:g} Hz" if dc.prewarp_hz else ""),
             "K(s) = k prod(s - z) / prod(s - p), rad/s:",
             f"  k = {k:.17g}",
             "  z = " + (", ".join(f"{complex(v):.10g}" for v in z) or "none"),
             "  p = " + (", ".join(f"{complex(v):.10g}" for v in p) or "none"),
             f"sections: {dc.n_sections} (transposed direct form II, rows b0 b1 b2 1 a1 a2 in z^-1)",
             "output: the actuator command u = -K y for the measurement y (the vehicle's feedback sign included)",
             *(extra or []), "", "Usage:", f"  {_name(meta)}_state s; {_name(meta)}_init(&s);",
             f"  every sample: u = {_name(meta)}_step(&s, y);"]
    return c_comment(lines)


def c_comment(lines: list[str]) -> str:
    """``lines`` as one C block comment (the generated headers' README block)."""
    return "/*\n" + "\n".join(f" * {x}".rstrip() for x in lines) + "\n */\n"


def _name(meta: Mapping[str, Any]) -> str:
    return str(meta.get("prefix", "controller"))


def c_sources(dc: DigitalController, meta: Mapping[str, Any] | None = None, prefix: str = "controller",
              n_vectors: int = 2000, seed: int = 0, fixed: FixedPointController | None = None) -> dict[str, str]:
    """File name → text of the C99 sources, the test vectors and the check program (module docstring);
    ``fixed``: the fixed-point arithmetic instead of doubles (:mod:`railtune.implementation.ccode_fixed`)."""
    check_prefix(prefix)
    if not np.all(np.isfinite(dc.sos)):
        raise ParameterError("controller", "non-finite section coefficients", "a controller with finite K(z)")
    meta = {**dict(meta or {}), "prefix": prefix}
    n = dc.n_sections
    guard = prefix.upper() + "_H"
    rows = ",\n".join("    {" + ", ".join(c_literal(v) for v in (r[0], r[1], r[2], r[4], r[5])) + "}" for r in dc.sos)
    header = (_header_block(dc, meta) + f"#ifndef {guard}\n#define {guard}\n\n"
              f"#define {prefix.upper()}_N_SECTIONS {n}\n#define {prefix.upper()}_FS_HZ {c_literal(dc.fs)}\n\n"
              f"typedef struct {{\n    double w[{prefix.upper()}_N_SECTIONS][2];\n}} {prefix}_state;\n\n"
              f"void {prefix}_init({prefix}_state *s);\n"
              f"void {prefix}_reset({prefix}_state *s);\n"
              f"double {prefix}_step({prefix}_state *s, double y);\n\n#endif\n")
    source = (f'#include "{prefix}.h"\n\n'
              f"/* b0, b1, b2, a1, a2 of each section (a0 = 1) */\n"
              f"static const double {prefix}_coef[{prefix.upper()}_N_SECTIONS][5] = {{\n{rows}\n}};\n"
              f"static const double {prefix}_output_sign = {c_literal(dc.output_sign)};\n\n"
              f"void {prefix}_reset({prefix}_state *s)\n{{\n    int i;\n"
              f"    for (i = 0; i < {prefix.upper()}_N_SECTIONS; ++i) {{\n        s->w[i][0] = 0.0;\n"
              f"        s->w[i][1] = 0.0;\n    }}\n}}\n\n"
              f"void {prefix}_init({prefix}_state *s)\n{{\n    {prefix}_reset(s);\n}}\n\n"
              f"double {prefix}_step({prefix}_state *s, double y)\n{{\n    int i;\n    double x = y;\n"
              f"    for (i = 0; i < {prefix.upper()}_N_SECTIONS; ++i) {{\n"
              f"        const double *c = {prefix}_coef[i];\n"
              f"        double out = c[0] * x + s->w[i][0];\n"
              f"        s->w[i][0] = c[1] * x - c[3] * out + s->w[i][1];\n"
              f"        s->w[i][1] = c[2] * x - c[4] * out;\n"
              f"        x = out;\n    }}\n    return {prefix}_output_sign * x;\n}}\n")
    if fixed is not None:
        header = (_header_block(dc, meta, fixed_header_lines(fixed)) + f"#ifndef {guard}\n#define {guard}\n\n"
                  + fixed_declarations(fixed, prefix) + "\n#endif\n")
        source = fixed_source(fixed, prefix, c_literal(dc.output_sign))
    tolerance = 0.0 if fixed is not None else C_TOLERANCE
    y, u = test_vectors(dc, n_vectors, seed, fixed)
    vectors = "y,u\n" + "".join(f"{c_literal(a)},{c_literal(b)}\n" for a, b in zip(y, u))
    check = (f'#include <math.h>\n#include <stdio.h>\n#include "{prefix}.h"\n\n'
             f"/* reads test_vectors.csv (y,u), runs {prefix}_step, prints the largest relative error */\n"
             "int main(int argc, char **argv)\n{\n"
             '    const char *path = argc > 1 ? argv[1] : "test_vectors.csv";\n'
             '    FILE *f = fopen(path, "r");\n'
             f"    {prefix}_state s;\n    double y, u, scale = 0.0, worst = 0.0;\n    char line[256];\n"
             "    if (f == NULL) {\n        perror(path);\n        return 2;\n    }\n"
             "    if (fgets(line, sizeof line, f) == NULL) {\n        fclose(f);\n        return 2;\n    }\n"
             f"    {prefix}_init(&s);\n"
             '    while (fscanf(f, "%lf,%lf", &y, &u) == 2) {\n'
             f"        double got = {prefix}_step(&s, y);\n"
             "        double err = fabs(got - u);\n"
             "        if (fabs(u) > scale) scale = fabs(u);\n"
             "        if (err > worst) worst = err;\n    }\n    fclose(f);\n"
             "    if (scale == 0.0) scale = 1.0;\n"
             + ('    printf("%.3e (saturations %lu)\\n", worst / scale, s.saturations);\n' if fixed is not None else
                '    printf("%.3e\\n", worst / scale);\n')
             + f"    return worst / scale > {tolerance:g} ? 1 : 0;\n}}\n")
    return {f"{prefix}.h": header, f"{prefix}.c": source, "test_vectors.csv": vectors,
            f"{prefix}_check.c": check}
