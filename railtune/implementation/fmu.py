"""A digital controller as an FMI 2.0 co-simulation FMU, and the build of an FMU's C sources (issue 17, item 5).

:func:`fmu_sources` lays out the FMU of a :class:`~railtune.implementation.digital.DigitalController` or of a
multi-channel :class:`~railtune.implementation.digital_mimo.DigitalMatrix`:

* ``modelDescription.xml`` — FMI 2.0, co-simulation, model identifier = the C prefix; variables ``y`` (input,
  the measurement), ``u`` (output, the actuator command u = −K y, discrete) and ``sample_period`` (constant
  [s]) — a matrix's inputs and outputs by their names instead (:func:`fmu_variables`); the default
  experiment's step is one sample period; a deterministic GUID (a UUID-5 of the sections, the sample rate, the
  prefix and the fixed-point realisation, so the same design in the same arithmetic gives the same FMU);
* ``sources/`` — the C99 controller of :func:`railtune.implementation.ccode.c_sources` (or
  :func:`railtune.implementation.ccode_mimo.matrix_c_sources`) unchanged and the FMI
  wrapper ``fmi2_cs.c`` (its semantics are in its header comment: ``fmi2DoStep`` over a whole number of sample
  periods, the input held over the step, the state savable and serialisable).

:func:`build_fmu` compiles the sources listed in a model description for this platform and zips the folder.
The FMI 2.0 headers and the CMake project come from FMPy (``fmpy/c-code``: the headers of the FMI standard as
FMPy pins them; :func:`fmpy.build.create_cmake_settings` reads the model description), the CMake binary from
the ``cmake`` package (both pinned in ``requirements.lock``; a C compiler is the system's). FMPy is the
reference FMI implementation in Python and is what the tests simulate the FMU with, so the FMU is built the way
its importer expects.
"""

from __future__ import annotations

import subprocess
import tempfile
import uuid
from collections.abc import Mapping
from importlib import metadata, resources
from pathlib import Path
from typing import Any
from xml.sax.saxutils import quoteattr

import numpy as np

from railtune.errors import ParameterError, ToolchainError
from railtune.implementation.ccode import c_sources
from railtune.implementation.ccode_mimo import matrix_c_sources
from railtune.implementation.digital import DigitalController
from railtune.implementation.digital_mimo import DigitalMatrix, FixedPointMatrix
from railtune.implementation.fixedarith import FixedPointController

__all__ = ["fmu_sources", "fmu_guid", "build_fmu", "export_fmu", "FMU_VARIABLES", "fmu_variables"]

#: The exported FMU's variables: name → (value reference, causality, description) — a SISO controller's; a
#: multi-channel one's are :func:`fmu_variables`.
FMU_VARIABLES = {"y": (0, "input", "the measurement the controller reads"),
                 "u": (1, "output", "the actuator command u = -K y"),
                 "sample_period": (2, "local", "the sample period [s]")}

Controller = DigitalController | DigitalMatrix


def fmu_variables(dc: Controller) -> dict[str, tuple[int, str, str]]:
    """The FMU's variables of ``dc``: the measurements (inputs, value references from 0), the commands (outputs,
    next) and ``sample_period``; a SISO controller's are ``y``, ``u`` (:data:`FMU_VARIABLES`)."""
    if isinstance(dc, DigitalController):
        return dict(FMU_VARIABLES)
    names = [*dc.inputs, *dc.outputs, "sample_period"]
    if len(set(names)) != len(names):
        raise ParameterError("controller", names, "distinct measurement and command names")
    out = {name: (k, "input", f"measurement {k}, {name}") for k, name in enumerate(dc.inputs)}
    out.update({name: (len(dc.inputs) + k, "output", f"command {k}, {name} (u = -K y)")
                for k, name in enumerate(dc.outputs)})
    out["sample_period"] = (len(names) - 1, "local", FMU_VARIABLES["sample_period"][2])
    return out


def _sections(dc: Controller) -> np.ndarray:
    if isinstance(dc, DigitalController):
        return np.asarray(dc.sos, float)
    return np.vstack([np.r_[i, j, 0, 0, 0, 0][None] for i, j, _ in dc.entries]
                     + [e.sos for _, _, e in dc.entries]).astype(float)


def fmu_guid(dc: Controller, prefix: str, fixed: FixedPointController | FixedPointMatrix | None = None) -> str:
    """A UUID-5 of the sections, the sample rate, the prefix and the fixed-point realisation (its words, formats
    and integer coefficients), in braces: the same design, the same GUID; another arithmetic, another."""
    text = prefix + ":" + repr(float(dc.fs)) + ":" + _sections(dc).tobytes().hex()
    if fixed is not None:
        parts = fixed.entries if isinstance(fixed, FixedPointMatrix) else (fixed,)
        text += ":fixed:" + ";".join(
            repr((fp.word_bits, float(fp.full_scale), fp.frac_in, fp.frac_out, fp.frac_s1, fp.frac_s2,
                  fp.coefficients.frac_bits, fp.horizon_samples)) + np.asarray(fp.coefficients.integers).tobytes().hex()
            for fp in parts)
    return "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, "railtune:" + text)) + "}"


def _version() -> str:
    try:
        return metadata.version("railtune")
    except metadata.PackageNotFoundError:      # run from a source tree without installing
        return "(source tree)"


def _lit(x: float) -> str:
    return f"{float(x):.17g}"


def model_description(dc: Controller, meta: Mapping[str, Any], prefix: str, guid: str,
                      sources: list[str] | None = None) -> str:
    """The FMI 2.0 co-simulation model description of the controller FMU (module docstring); ``sources``: the C
    files to compile (default the controller's and the wrapper)."""
    period = 1.0 / dc.fs
    about = "; ".join(f"{k}: {v}" for k, v in meta.items())
    sections = (dc.n_sections if isinstance(dc, DigitalController)
                else sum(e.n_sections for _, _, e in dc.entries))
    about += f"; {dc.method} at {dc.fs:g} Hz, {sections} second-order sections"
    variables = fmu_variables(dc)
    files = "".join(f'      <File name="{f}"/>\n' for f in (sources or [f"{prefix}.c", "fmi2_cs.c"]))
    scalars, outputs = [], []
    for index, (name, (ref, causality, doc)) in enumerate(variables.items(), start=1):
        if causality == "input":
            scalars.append(f'    <ScalarVariable name={quoteattr(name)} valueReference="{ref}" causality="input" '
                           f'variability="continuous"\n      description={quoteattr(doc)}>\n'
                           '      <Real start="0"/>\n    </ScalarVariable>\n')
        elif causality == "output":
            outputs.append(index)
            scalars.append(f'    <ScalarVariable name={quoteattr(name)} valueReference="{ref}" causality="output" '
                           f'variability="discrete"\n      initial="calculated" description={quoteattr(doc)}>\n'
                           '      <Real/>\n    </ScalarVariable>\n')
        else:
            scalars.append(f'    <ScalarVariable name={quoteattr(name)} valueReference="{ref}" causality="local"\n'
                           f'      variability="constant" initial="exact" description={quoteattr(doc)}>\n'
                           f'      <Real start="{_lit(period)}"/>\n    </ScalarVariable>\n')
    unknowns = "".join(f'      <Unknown index="{k}" dependencies=""/>\n' for k in outputs)
    return (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        f'<fmiModelDescription fmiVersion="2.0" modelName={quoteattr(prefix)} guid="{guid}"\n'
        f'  description={quoteattr("railtune digital controller: " + about)}\n'
        f'  generationTool="railtune {_version()}" variableNamingConvention="flat" numberOfEventIndicators="0">\n'
        f'  <CoSimulation modelIdentifier="{prefix}" canHandleVariableCommunicationStepSize="false"\n'
        '    canGetAndSetFMUstate="true" canSerializeFMUstate="true">\n'
        f'    <SourceFiles>\n{files}    </SourceFiles>\n'
        '  </CoSimulation>\n'
        f'  <DefaultExperiment startTime="0" stepSize="{_lit(period)}"/>\n'
        '  <ModelVariables>\n' + "".join(scalars) + '  </ModelVariables>\n'
        '  <ModelStructure>\n'
        f'    <Outputs>\n{unknowns}    </Outputs>\n'
        f'    <InitialUnknowns>\n{unknowns}    </InitialUnknowns>\n'
        '  </ModelStructure>\n'
        '</fmiModelDescription>\n')


def fmu_sources(dc: Controller, meta: Mapping[str, Any] | None = None, prefix: str = "controller",
                fixed: FixedPointController | FixedPointMatrix | None = None) -> dict[str, str]:
    """Path inside the FMU → text: the model description and the C sources (module docstring); ``fixed``: the
    fixed-point C inside (its ``_step`` converts the double input and output)."""
    meta = dict(meta or {})
    if isinstance(dc, DigitalController):
        c = c_sources(dc, meta, prefix, fixed=fixed)      # checks the prefix and the coefficients
        step = f"(u)[0] = {prefix}_step((s), (y)[0])"
        n_in, n_out = 1, 1
        inputs = "y (value reference 0)"
    else:
        c = matrix_c_sources(dc, meta, prefix, n_vectors=0, fixed=fixed)
        step = f"{prefix}_step((s), (y), (u))"
        n_in, n_out = len(dc.inputs), len(dc.outputs)
        inputs = ", ".join(f"{name} ({k})" for k, name in enumerate(dc.inputs)) + " (value references)"
    code = sorted(name for name in c if name.endswith((".c", ".h")) and name != f"{prefix}_check.c")
    guid = fmu_guid(dc, prefix, fixed)
    wrapper = resources.files("railtune.implementation").joinpath("templates", "fmi2_cs.c").read_text("utf-8")
    wrapper = (wrapper.replace("@PREFIX@", prefix).replace("@GUID@", guid).replace("@STEP@", step)
               .replace("@INPUTS@", inputs.replace('"', "'"))
               .replace("@N_IN@", str(n_in)).replace("@N_OUT@", str(n_out)).replace("@PERIOD@", _lit(1.0 / dc.fs)))
    sources = [f"{prefix}.c", *(n for n in code if n.endswith(".c") and n != f"{prefix}.c"), "fmi2_cs.c"]
    return {"modelDescription.xml": model_description(dc, meta, prefix, guid, sources),
            **{f"sources/{name}": c[name] for name in code}, "sources/fmi2_cs.c": wrapper}


def _run(command: list[str], what: str) -> None:
    try:
        done = subprocess.run(command, capture_output=True, text=True, timeout=600, check=False)
    except (OSError, subprocess.TimeoutExpired) as exc:
        raise ToolchainError(f"{what} could not run: {exc}") from None
    if done.returncode != 0:
        tail = " | ".join((done.stdout + done.stderr).strip().splitlines()[-6:])
        raise ToolchainError(f"{what} failed (exit {done.returncode}; a C compiler and make are needed): {tail}")


def build_fmu(folder: str | Path, fmu_path: str | Path) -> Path:
    """Compile the sources of the unzipped FMU ``folder`` into its ``binaries/<platform>/`` and zip the folder
    as ``fmu_path`` (module docstring); a failing compiler raises :class:`~railtune.errors.ToolchainError`."""
    import cmake
    import fmpy
    from fmpy.build import create_cmake_settings
    from fmpy.util import create_zip_archive

    folder = Path(folder)
    if not (folder / "modelDescription.xml").is_file():
        raise ParameterError("folder", str(folder), "an unzipped FMU (a folder with modelDescription.xml)")
    cmake_bin = str(Path(cmake.CMAKE_BIN_DIR) / "cmake")
    project = str(Path(fmpy.__file__).parent / "c-code")
    with tempfile.TemporaryDirectory(prefix="railtune-fmu-") as build:
        create_cmake_settings(folder, build)
        _run([cmake_bin, "-S", project, "-B", build], "CMake (configure)")
        _run([cmake_bin, "--build", build, "--target", "install", "--config", "Release"], "CMake (build)")
    fmu_path = Path(fmu_path)
    create_zip_archive(fmu_path, folder)
    return fmu_path


def export_fmu(dc: Controller, fmu_path: str | Path, meta: Mapping[str, Any] | None = None,
               prefix: str = "controller", fixed: FixedPointController | FixedPointMatrix | None = None) -> Path:
    """Write the co-simulation FMU of ``dc`` to ``fmu_path`` (built for this platform; the sources inside)."""
    files = fmu_sources(dc, meta, prefix, fixed)
    with tempfile.TemporaryDirectory(prefix="railtune-fmu-src-") as tmp:
        for name, text in files.items():
            target = Path(tmp) / name
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_text(text, encoding="utf-8")
        return build_fmu(tmp, fmu_path)
