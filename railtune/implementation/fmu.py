"""A digital controller as an FMI 2.0 co-simulation FMU, and the build of an FMU's C sources (issue 17, item 5).

:func:`fmu_sources` lays out the FMU of a :class:`~railtune.implementation.digital.DigitalController`:

* ``modelDescription.xml`` — FMI 2.0, co-simulation, model identifier = the C prefix; variables ``y`` (input,
  the measurement), ``u`` (output, the actuator command u = −K y, discrete) and ``sample_period`` (constant
  [s]); the default experiment's step is one sample period; a deterministic GUID (a UUID-5 of the sections,
  the sample rate and the prefix, so the same design gives the same FMU);
* ``sources/`` — the C99 controller of :func:`railtune.implementation.ccode.c_sources` unchanged and the FMI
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
from xml.sax.saxutils import escape, quoteattr

import numpy as np

from railtune.errors import ParameterError, ToolchainError
from railtune.implementation.ccode import c_sources
from railtune.implementation.digital import DigitalController
from railtune.implementation.fixedarith import FixedPointController

__all__ = ["fmu_sources", "fmu_guid", "build_fmu", "export_fmu", "FMU_VARIABLES"]

#: The exported FMU's variables: name → (value reference, causality, description).
FMU_VARIABLES = {"y": (0, "input", "the measurement the controller reads"),
                 "u": (1, "output", "the actuator command u = -K y"),
                 "sample_period": (2, "local", "the sample period [s]")}


def fmu_guid(dc: DigitalController, prefix: str) -> str:
    """A UUID-5 of the sections, the sample rate and the prefix, in braces (the same design, the same GUID)."""
    text = prefix + ":" + repr(float(dc.fs)) + ":" + np.asarray(dc.sos, float).tobytes().hex()
    return "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, "railtune:" + text)) + "}"


def _version() -> str:
    try:
        return metadata.version("railtune")
    except metadata.PackageNotFoundError:      # run from a source tree without installing
        return "(source tree)"


def _lit(x: float) -> str:
    return f"{float(x):.17g}"


def model_description(dc: DigitalController, meta: Mapping[str, Any], prefix: str, guid: str) -> str:
    """The FMI 2.0 co-simulation model description of the controller FMU (module docstring)."""
    period = 1.0 / dc.fs
    about = "; ".join(f"{k}: {v}" for k, v in meta.items())
    about += f"; {dc.method} at {dc.fs:g} Hz, {dc.n_sections} second-order sections"
    var = {name: (ref, caus, escape(doc)) for name, (ref, caus, doc) in FMU_VARIABLES.items()}
    return (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        f'<fmiModelDescription fmiVersion="2.0" modelName={quoteattr(prefix)} guid="{guid}"\n'
        f'  description={quoteattr("railtune digital controller: " + about)}\n'
        f'  generationTool="railtune {_version()}" variableNamingConvention="flat" numberOfEventIndicators="0">\n'
        f'  <CoSimulation modelIdentifier="{prefix}" canHandleVariableCommunicationStepSize="false"\n'
        '    canGetAndSetFMUstate="true" canSerializeFMUstate="true">\n'
        f'    <SourceFiles>\n      <File name="{prefix}.c"/>\n      <File name="fmi2_cs.c"/>\n    </SourceFiles>\n'
        '  </CoSimulation>\n'
        f'  <DefaultExperiment startTime="0" stepSize="{_lit(period)}"/>\n'
        '  <ModelVariables>\n'
        f'    <ScalarVariable name="y" valueReference="{var["y"][0]}" causality="input" variability="continuous"\n'
        f'      description="{var["y"][2]}">\n      <Real start="0"/>\n    </ScalarVariable>\n'
        f'    <ScalarVariable name="u" valueReference="{var["u"][0]}" causality="output" variability="discrete"\n'
        f'      initial="calculated" description="{var["u"][2]}">\n      <Real/>\n    </ScalarVariable>\n'
        f'    <ScalarVariable name="sample_period" valueReference="{var["sample_period"][0]}" causality="local"\n'
        f'      variability="constant" initial="exact" description="{var["sample_period"][2]}">\n'
        f'      <Real start="{_lit(period)}"/>\n    </ScalarVariable>\n'
        '  </ModelVariables>\n'
        '  <ModelStructure>\n'
        '    <Outputs>\n      <Unknown index="2" dependencies=""/>\n    </Outputs>\n'
        '    <InitialUnknowns>\n      <Unknown index="2" dependencies=""/>\n    </InitialUnknowns>\n'
        '  </ModelStructure>\n'
        '</fmiModelDescription>\n')


def fmu_sources(dc: DigitalController, meta: Mapping[str, Any] | None = None, prefix: str = "controller",
                fixed: FixedPointController | None = None) -> dict[str, str]:
    """Path inside the FMU → text: the model description and the C sources (module docstring); ``fixed``: the
    fixed-point C inside (its ``_step`` converts the double input and output)."""
    meta = dict(meta or {})
    c = c_sources(dc, meta, prefix, fixed=fixed)      # checks the prefix and the coefficients
    guid = fmu_guid(dc, prefix)
    wrapper = resources.files("railtune.implementation").joinpath("templates", "fmi2_cs.c").read_text("utf-8")
    wrapper = (wrapper.replace("@PREFIX@", prefix).replace("@GUID@", guid)
               .replace("@PERIOD@", _lit(1.0 / dc.fs)))
    return {"modelDescription.xml": model_description(dc, meta, prefix, guid),
            f"sources/{prefix}.h": c[f"{prefix}.h"], f"sources/{prefix}.c": c[f"{prefix}.c"],
            "sources/fmi2_cs.c": wrapper}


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


def export_fmu(dc: DigitalController, fmu_path: str | Path, meta: Mapping[str, Any] | None = None,
               prefix: str = "controller", fixed: FixedPointController | None = None) -> Path:
    """Write the co-simulation FMU of ``dc`` to ``fmu_path`` (built for this platform; the sources inside)."""
    files = fmu_sources(dc, meta, prefix, fixed)
    with tempfile.TemporaryDirectory(prefix="railtune-fmu-src-") as tmp:
        for name, text in files.items():
            target = Path(tmp) / name
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_text(text, encoding="utf-8")
        return build_fmu(tmp, fmu_path)
