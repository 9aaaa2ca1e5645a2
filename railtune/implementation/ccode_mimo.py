"""C99 source of a multi-channel digital controller (:class:`~railtune.implementation.digital_mimo.DigitalMatrix`).

Each nonzero entry K_ij is a complete SISO controller of :func:`railtune.implementation.ccode.c_sources` under the
prefix ``<prefix>_k<i>_<j>`` (its own ``.h``/``.c``, float or fixed point, unchanged); ``<prefix>.h`` and
``<prefix>.c`` join them:

* ``<prefix>_state`` holds one state per entry; ``<prefix>_init`` / ``_reset``;
* ``<prefix>_step(&s, y, u)`` reads the measurements ``y[<PREFIX>_N_INPUTS]`` and writes the commands
  ``u[<PREFIX>_N_OUTPUTS]`` (names in the header), u_i = Σ_j step_ij(y_j) added in increasing j, as
  :meth:`DigitalMatrix.step_output`, so the float output equals the Python simulation to rounding and the fixed
  point's is bit for bit :meth:`FixedPointMatrix.step_output`;
* ``test_vectors.csv`` — one column per measurement (``y_<name>``), then per command (``u_<name>``): each
  measurement its own seeded sequence (:func:`railtune.implementation.ccode.test_input`, seed + its index);
* ``<prefix>_check.c`` — reads the CSV, runs the controller, prints the largest error relative to each command's
  largest value and exits 1 above ``1e-9`` (0 for fixed point).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from railtune.implementation.ccode import C_TOLERANCE, c_comment, c_literal, c_sources, check_prefix, test_input
from railtune.implementation.digital_mimo import DigitalMatrix, FixedPointMatrix

__all__ = ["matrix_c_sources", "entry_prefix", "matrix_test_vectors"]


def entry_prefix(prefix: str, i: int, j: int) -> str:
    """The C prefix of entry (output ``i``, input ``j``)."""
    return f"{prefix}_k{i}_{j}"


def matrix_test_vectors(dm: DigitalMatrix, n: int = 2000, seed: int = 0, fixed: FixedPointMatrix | None = None
                        ) -> tuple[np.ndarray, np.ndarray]:
    """(y, u) (samples × inputs, samples × outputs): measurement j is :func:`test_input` with seed + j."""
    scale = None if fixed is None else fixed.full_scale
    y = np.column_stack([test_input(n, seed + j, scale) for j in range(len(dm.inputs))])
    return y, (dm if fixed is None else fixed).step_output(y)


def _header_block(dm: DigitalMatrix, meta: Mapping[str, Any], prefix: str, fixed: FixedPointMatrix | None) -> str:
    lines = [f"railtune digital controller, {len(dm.inputs)} measurements -> {len(dm.outputs)} commands", "",
             *(f"{key}: {val}" for key, val in meta.items()),
             f"sample rate: {dm.fs:.17g} Hz (call {prefix}_step once per sample)",
             f"discretisation: {dm.method}" + (f", prewarped at {dm.prewarp_hz:g} Hz" if dm.prewarp_hz else ""),
             "inputs y[j]: " + ", ".join(f"{j} {name}" for j, name in enumerate(dm.inputs)),
             "outputs u[i]: " + ", ".join(f"{i} {name}" for i, name in enumerate(dm.outputs)),
             "u[i] = sum over j of entry (i, j) run on y[j], added in increasing j (the vehicle's sign included):"]
    for n, (i, j, dc) in enumerate(dm.entries):
        z, p, k = dc.continuous
        lines.append(f"  {entry_prefix(prefix, i, j)}: K_{i}{j}(s) = {k:.10g}"
                     + (f", {len(z)} zeros, {len(p)} poles" if len(p) or len(z) else " (a static gain)")
                     + f"; {dc.n_sections} section(s)"
                     + ("" if fixed is None else f"; fixed-point error bound {fixed.entries[n].error_bound:.6g}"))
    if fixed is not None:
        lines += [f"fixed point: {fixed.word_bits}-bit words per entry (formats in each entry's header), full "
                  f"scale |y[j]| <= {fixed.full_scale:.17g}; the entries' commands are added in double precision",
                  "  error bound per output: " + ", ".join(f"{v:.6g}" for v in fixed.error_bound)
                  + "; rounding noise r.m.s.: " + ", ".join(f"{v:.6g}" for v in fixed.noise_rms)]
    lines += ["", "Usage:", f"  {prefix}_state s; double y[{len(dm.inputs)}], u[{len(dm.outputs)}]; "
              f"{prefix}_init(&s);", f"  every sample: {prefix}_step(&s, y, u);"]
    return c_comment(lines)


def matrix_c_sources(dm: DigitalMatrix, meta: Mapping[str, Any] | None = None, prefix: str = "controller",
                     n_vectors: int = 2000, seed: int = 0, fixed: FixedPointMatrix | None = None) -> dict[str, str]:
    """File name → text: the entries' controllers, the joining ``<prefix>.h``/``.c``, the test vectors and the
    check program (module docstring)."""
    check_prefix(prefix, 31 - len(entry_prefix("", 9, 9)))
    meta = dict(meta or {})
    P = prefix.upper()
    files: dict[str, str] = {}
    members, calls, includes = [], [], []
    for n, (i, j, dc) in enumerate(dm.entries):
        name = entry_prefix(prefix, i, j)
        part = c_sources(dc, {**meta, "entry": f"({i}, {j}) of {prefix}: {dm.outputs[i]} from {dm.inputs[j]}"},
                         name, n_vectors=0, fixed=None if fixed is None else fixed.entries[n])
        files[f"{name}.h"], files[f"{name}.c"] = part[f"{name}.h"], part[f"{name}.c"]
        includes.append(f'#include "{name}.h"\n')
        members.append(f"    {name}_state k{i}_{j};\n")
        calls.append((i, f"{name}_step(&s->k{i}_{j}, y[{j}])", f"k{i}_{j}"))
    guard = P + "_H"
    header = (_header_block(dm, meta, prefix, fixed) + f"#ifndef {guard}\n#define {guard}\n\n" + "".join(includes)
              + f"\n#define {P}_N_INPUTS {len(dm.inputs)}\n#define {P}_N_OUTPUTS {len(dm.outputs)}\n"
              f"#define {P}_FS_HZ {c_literal(dm.fs)}\n\n"
              f"typedef struct {{\n{''.join(members)}}} {prefix}_state;\n\n"
              f"void {prefix}_init({prefix}_state *s);\nvoid {prefix}_reset({prefix}_state *s);\n"
              f"void {prefix}_step({prefix}_state *s, const double y[{P}_N_INPUTS], double u[{P}_N_OUTPUTS]);\n"
              + (f"unsigned long {prefix}_saturations(const {prefix}_state *s);\n" if fixed is not None else "")
              + "\n#endif\n")
    body = "".join(f"    u[{i}] = 0.0;\n" for i in range(len(dm.outputs)))
    body += "".join(f"    u[{i}] += {call};\n" for i, call, _ in calls)
    source = (f'#include "{prefix}.h"\n\n'
              f"void {prefix}_reset({prefix}_state *s)\n{{\n"
              + "".join(f"    {entry_prefix(prefix, i, j)}_reset(&s->k{i}_{j});\n" for i, j, _ in dm.entries)
              + f"}}\n\nvoid {prefix}_init({prefix}_state *s)\n{{\n    {prefix}_reset(s);\n}}\n\n"
              f"void {prefix}_step({prefix}_state *s, const double y[{P}_N_INPUTS], double u[{P}_N_OUTPUTS])\n"
              f"{{\n{body}}}\n")
    if fixed is not None:
        source += (f"\nunsigned long {prefix}_saturations(const {prefix}_state *s)\n{{\n    return "
                   + " + ".join(f"s->{m}.saturations" for _, _, m in calls) + ";\n}\n")
    files[f"{prefix}.h"], files[f"{prefix}.c"] = header, source
    y, u = matrix_test_vectors(dm, n_vectors, seed, fixed)
    names = [f"y_{v}" for v in dm.inputs] + [f"u_{v}" for v in dm.outputs]
    files["test_vectors.csv"] = ",".join(names) + "\n" + "".join(
        ",".join(c_literal(v) for v in row) + "\n" for row in np.hstack([y, u]))
    files[f"{prefix}_check.c"] = _check_program(prefix, fixed is not None)
    return files


def _check_program(prefix: str, fixed: bool) -> str:
    P = prefix.upper()
    tolerance = 0.0 if fixed else C_TOLERANCE
    sat = f"    printf(\" (saturations %lu)\", {prefix}_saturations(&s));\n" if fixed else ""
    return (f'#include <math.h>\n#include <stdio.h>\n#include "{prefix}.h"\n\n'
            f"/* reads test_vectors.csv (y..., u...), runs {prefix}_step, prints the largest error relative to each\n"
            "   command's largest value */\n"
            "static int read_row(FILE *f, double *v, int n)\n{\n    int k;\n"
            '    for (k = 0; k < n; ++k)\n        if (fscanf(f, k == 0 ? "%lf" : ",%lf", &v[k]) != 1) return 0;\n'
            "    return 1;\n}\n\n"
            "int main(int argc, char **argv)\n{\n"
            '    const char *path = argc > 1 ? argv[1] : "test_vectors.csv";\n'
            '    FILE *f = fopen(path, "r");\n'
            f"    {prefix}_state s;\n    double v[{P}_N_INPUTS + {P}_N_OUTPUTS], u[{P}_N_OUTPUTS];\n"
            f"    double scale[{P}_N_OUTPUTS], worst[{P}_N_OUTPUTS], rel = 0.0;\n    char line[1024];\n    int i;\n"
            "    if (f == NULL) {\n        perror(path);\n        return 2;\n    }\n"
            "    if (fgets(line, sizeof line, f) == NULL) {\n        fclose(f);\n        return 2;\n    }\n"
            f"    for (i = 0; i < {P}_N_OUTPUTS; ++i) {{\n        scale[i] = 0.0;\n        worst[i] = 0.0;\n    }}\n"
            f"    {prefix}_init(&s);\n"
            f"    while (read_row(f, v, {P}_N_INPUTS + {P}_N_OUTPUTS)) {{\n"
            f"        {prefix}_step(&s, v, u);\n"
            f"        for (i = 0; i < {P}_N_OUTPUTS; ++i) {{\n"
            f"            double want = v[{P}_N_INPUTS + i], err = fabs(u[i] - want);\n"
            "            if (fabs(want) > scale[i]) scale[i] = fabs(want);\n"
            "            if (err > worst[i]) worst[i] = err;\n        }\n    }\n    fclose(f);\n"
            f"    for (i = 0; i < {P}_N_OUTPUTS; ++i) {{\n"
            "        double r = worst[i] / (scale[i] > 0.0 ? scale[i] : 1.0);\n"
            "        if (r > rel) rel = r;\n    }\n"
            '    printf("%.3e", rel);\n' + sat + '    printf("\\n");\n'
            f"    return rel > {tolerance:g} ? 1 : 0;\n}}\n")
