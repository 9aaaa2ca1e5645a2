"""The fixed-point C99 controller (``railtune export c --fixed W``): the arithmetic of
:class:`~railtune.implementation.fixedarith.FixedPointController` in integers, bit for bit.

``<prefix>_step_q(&s, y_q)`` takes the measurement as a W-bit integer in the input's Q format
(``<PREFIX>_FRAC_IN`` fraction bits, e.g. straight from the ADC) and returns the command in the last section's
format (``<PREFIX>_FRAC_OUT``); ``<prefix>_step(&s, y)`` converts a double in and out (rounding half up,
saturating). Words are ``int32_t``, products and sums ``int64_t``; each stored value is rounded half up and
saturated, and ``s.saturations`` counts saturations (the header's error bound holds while it is 0). Left shifts
are written as multiplications and right shifts of negative sums as floor divisions, so the code has no
implementation-defined or undefined behaviour in C99.
"""

from __future__ import annotations

from railtune.implementation.fixedarith import FixedPointController

__all__ = ["fixed_header_lines", "fixed_declarations", "fixed_source"]


def fixed_header_lines(fp: FixedPointController) -> list[str]:
    """The README block's lines on the fixed-point realisation."""
    horizon = ("unbounded runs" if fp.horizon_samples is None
               else f"runs of at most {fp.horizon_samples} samples (horizon_s)")
    return [f"fixed point: {fp.word_bits}-bit words (int32_t), 64-bit accumulators, rounding half up, saturation",
            f"  input full scale |y| <= {fp.full_scale:.17g} in Q format with {fp.frac_in} fraction bits",
            "  per section (b, a, out, s1, s2 fraction bits): " + "; ".join(
                f"{i}: {fb} {fa} {fo} {f1} {f2}" for i, ((fb, fa), fo, f1, f2)
                in enumerate(zip(fp.coefficients.frac_bits, fp.frac_out, fp.frac_s1, fp.frac_s2))),
            f"  error bound |u_fixed - u| <= {fp.error_bound:.6g} (u: the same sections with these coefficients in",
            f"  exact arithmetic); rounding noise r.m.s. {fp.noise_rms:.6g} (independent uniform roundings)",
            f"  l1 scaling: no overflow for {horizon}; the bound holds while s.saturations == 0"]


def fixed_declarations(fp: FixedPointController, prefix: str) -> str:
    P = prefix.upper()
    frac_out = fp.frac_out[-1] if fp.frac_out else fp.frac_in
    return (f"#include <stdint.h>\n\n#define {P}_N_SECTIONS {len(fp.sos)}\n#define {P}_WORD_BITS {fp.word_bits}\n"
            f"#define {P}_FRAC_IN {fp.frac_in}\n#define {P}_FRAC_OUT {frac_out}\n"
            f"\ntypedef struct {{\n    int32_t s[{P}_N_SECTIONS][2];\n    unsigned long saturations;\n}} "
            f"{prefix}_state;\n\n"
            f"void {prefix}_init({prefix}_state *s);\nvoid {prefix}_reset({prefix}_state *s);\n"
            f"int32_t {prefix}_step_q({prefix}_state *s, int32_t y_q);\n"
            f"double {prefix}_step({prefix}_state *s, double y);\n")


def fixed_source(fp: FixedPointController, prefix: str, sign: str) -> str:
    P = prefix.upper()
    rows = ",\n".join("    {" + ", ".join(f"{int(v)}" for v in r) + "}" for r in fp.coefficients.integers)
    fmt = []
    for i, ((fb, fa), fo, f1, f2) in enumerate(zip(fp.coefficients.frac_bits, fp.frac_out, fp.frac_s1, fp.frac_s2)):
        fx = fp.frac_in if i == 0 else fp.frac_out[i - 1]
        ao, a1, a2 = fp.accumulator_fracs(i)
        fmt.append("    {" + ", ".join(str(v) for v in (fb + fx, fa + fo, f1, f2, ao, a1, a2, fo)) + "}")
    lim = 1 << (fp.word_bits - 1)
    return (f'#include <math.h>\n#include "{prefix}.h"\n\n'
            f"#define WORD_MAX {lim - 1}\n#define WORD_MIN (-{lim - 1} - 1)\n\n"
            "/* b0, b1, b2, a1, a2 of each section as integers (numerator and denominator in their own formats) */\n"
            f"static const int32_t {prefix}_coef[{P}_N_SECTIONS][5] = {{\n{rows}\n}};\n"
            "/* fraction bits: b*x, a*out, s1, s2, the three sums (out, s1', s2'), out */\n"
            f"static const int {prefix}_fmt[{P}_N_SECTIONS][8] = {{\n" + ",\n".join(fmt) + "\n};\n\n"
            "static int64_t align(int64_t v, int shift)\n{\n    return v * ((int64_t)1 << shift);\n}\n\n"
            f"static int32_t store({prefix}_state *s, int64_t acc, int shift)\n{{\n    int64_t v;\n"
            "    if (shift > 0) {\n        int64_t t = acc + ((int64_t)1 << (shift - 1));\n"
            "        int64_t d = (int64_t)1 << shift;\n"
            "        v = t >= 0 ? t / d : -((-t + d - 1) / d);    /* floor(t / 2^shift) */\n"
            "    } else {\n        v = align(acc, -shift);\n    }\n"
            "    if (v > WORD_MAX) {\n        s->saturations++;\n        return WORD_MAX;\n    }\n"
            "    if (v < WORD_MIN) {\n        s->saturations++;\n        return WORD_MIN;\n    }\n"
            "    return (int32_t)v;\n}\n\n"
            f"void {prefix}_reset({prefix}_state *s)\n{{\n    int i;\n"
            f"    for (i = 0; i < {P}_N_SECTIONS; ++i) {{\n        s->s[i][0] = 0;\n        s->s[i][1] = 0;\n    }}\n"
            "    s->saturations = 0;\n}\n\n"
            f"void {prefix}_init({prefix}_state *s)\n{{\n    {prefix}_reset(s);\n}}\n\n"
            f"int32_t {prefix}_step_q({prefix}_state *s, int32_t y_q)\n{{\n    int i;\n    int32_t x = y_q;\n"
            f"    for (i = 0; i < {P}_N_SECTIONS; ++i) {{\n"
            f"        const int32_t *c = {prefix}_coef[i];\n        const int *f = {prefix}_fmt[i];\n"
            "        int32_t out = store(s, align((int64_t)c[0] * x, f[4] - f[0]) + align(s->s[i][0], f[4] - f[2]),"
            " f[4] - f[7]);\n"
            "        int32_t s1 = store(s, align((int64_t)c[1] * x, f[5] - f[0])\n"
            "                           - align((int64_t)c[3] * out, f[5] - f[1])\n"
            "                           + align(s->s[i][1], f[5] - f[3]), f[5] - f[2]);\n"
            "        int32_t s2 = store(s, align((int64_t)c[2] * x, f[6] - f[0])\n"
            "                           - align((int64_t)c[4] * out, f[6] - f[1]), f[6] - f[3]);\n"
            "        s->s[i][0] = s1;\n        s->s[i][1] = s2;\n        x = out;\n    }\n    return x;\n}\n\n"
            f"double {prefix}_step({prefix}_state *s, double y)\n{{\n"
            f"    double r = floor(y * {float(2.0 ** fp.frac_in)!r} + 0.5);\n    int32_t q;\n"
            "    if (!(r < (double)WORD_MAX + 1.0) || !(r >= (double)WORD_MIN)) {\n"
            "        s->saturations++;\n        q = r > 0 ? WORD_MAX : WORD_MIN;\n"
            "    } else {\n        q = (int32_t)r;\n    }\n"
            f"    return {sign} * ldexp((double){prefix}_step_q(s, q), -{P}_FRAC_OUT);\n}}\n")
