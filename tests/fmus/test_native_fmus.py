"""Every native FMU as an importing tool sees it: FMPy's validation finds nothing, the sources it
lists are in sources/, it needs no execution tool, it carries one binary (this platform's), a build
from an empty cache gives the bytes of the session's build, `kernel = "numpy"` is refused naming the
python flavour, and a call out of order is an error the instance can be freed after."""
from __future__ import annotations

import os
import subprocess
import sys
import zipfile
from pathlib import Path
from xml.etree import ElementTree

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2Error

from fmus.native_build import library_suffix, platform_folder
from fmus.registry import FMUS

from support.build import ROOT, Instance
from support.validation import validate

NAMES = tuple(FMUS)
REFUSED = ('a native FMU computes with its compiled C model only; for kernel = "numpy" build the python flavour '
           "(python -m fmus.build --flavour python)")


@pytest.fixture(scope="module")
def fmus(registered_fmus) -> dict[str, Path]:
    """Every native FMU of the session's build."""
    return {n: registered_fmus / f"{n}.fmu" for n in NAMES}


def build_from_an_empty_cache(base: Path, names) -> dict[str, Path]:
    """These native FMUs, built by the CLI in a subprocess whose build cache (QUADLOAD_NATIVE_CACHE) is a
    fresh folder: compiled now, nothing from an earlier build."""
    env = {**os.environ, "QUADLOAD_NATIVE_CACHE": str(base / "cache" / "native")}
    r = subprocess.run([sys.executable, "-m", "fmus.build", "--out", str(base / "out"), "--only", *names], cwd=ROOT,
                       env=env, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    # the build went through the fresh cache (fmus.native_build.fmu_cache: <cache>/../fmus)
    assert sorted(p.name.split("_")[0] for p in (base / "cache" / "fmus").glob("*.fmu")) == sorted(names)
    return {n: base / "out" / f"{n}.fmu" for n in names}


def entries(fmu: Path) -> dict[str, bytes]:
    with zipfile.ZipFile(fmu) as z:
        return {i.filename: z.read(i) for i in z.infolist() if not i.is_dir()}


@pytest.mark.parametrize("name", NAMES)
def test_fmpy_validate_finds_no_problem(fmus, name):
    assert validate(fmus[name]) == []


@pytest.mark.parametrize("name", NAMES)
def test_source_files_are_listed_and_shipped(fmus, name):
    files = entries(fmus[name])
    cs = ElementTree.fromstring(files["modelDescription.xml"]).find("CoSimulation")
    listed = [f.get("name") for f in cs.findall("SourceFiles/File")]
    assert listed, "modelDescription lists no <SourceFiles>"
    shipped = {f.removeprefix("sources/") for f in files if f.startswith("sources/")}
    assert set(listed) <= shipped, f"listed but not in sources/: {sorted(set(listed) - shipped)}"
    # what a compiler needs is listed: every .c shipped, each once; the headers come along
    assert sorted(listed) == sorted(f for f in shipped if f.endswith(".c")) and len(set(listed)) == len(listed)
    assert "fmi2.c" in listed and "model_layout.h" in shipped
    assert not {"fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h"} & shipped  # the importer's


@pytest.mark.parametrize("name", NAMES)
def test_needs_no_execution_tool_and_has_only_this_platforms_binary(fmus, name):
    md = read_model_description(str(fmus[name]))
    assert md.coSimulation.needsExecutionTool is False and md.coSimulation.modelIdentifier == name
    binaries = [f for f in entries(fmus[name]) if f.startswith("binaries/")]
    assert platform_folder() == "linux64"  # the platform these tests run on
    assert binaries == [f"binaries/linux64/{name}{library_suffix()}"]


# the Plant carries every kernel source and the largest generated layout; every model is slow (11 s of compiling)
@pytest.mark.parametrize("names", [("Plant",), pytest.param(NAMES, marks=pytest.mark.slow, id="every model")],
                         ids=lambda names: ",".join(names))
def test_build_is_byte_reproducible(tmp_path, registered_fmus, names):
    """The session's build (from the ordinary cache: compiled by whichever earlier build of these
    sources came first, in another process and folder) and a build from an empty cache into another
    folder: the same bytes."""
    for name, fresh in build_from_an_empty_cache(tmp_path, names).items():
        assert fresh.read_bytes() == (registered_fmus / f"{name}.fmu").read_bytes(), \
            f"{name}: the build from an empty cache differs from the session's"


# the native FMUs with a `kernel` parameter: it defaults to "native", and "numpy" is refused
KERNELS = ("Plant", "PlantReduced", "Reference", "LoadController", "AttitudeController")


@pytest.mark.parametrize("name", KERNELS)
def test_kernel_numpy_is_refused_naming_the_python_flavour(fmus, open_fmu, name):
    f = open_fmu(fmus[name])
    assert f.vars["kernel"].start == "native"
    f.fmu.setupExperiment(startTime=0.0)
    f.set(kernel="numpy")
    f.fmu.enterInitializationMode()
    with pytest.raises(FMICallException) as e:
        f.fmu.exitInitializationMode()
    assert e.value.status == fmi2Error
    errors = [m for status, m in f.messages if status == fmi2Error]
    assert errors == [f"{name}.exit_initialization_mode failed: ParameterError: parameter 'kernel': {REFUSED}"]


def test_every_model_with_a_kernel_refuses_another_value(fmus, open_fmu):
    with_kernel = {n for n in NAMES
                   if "kernel" in {v.name for v in read_model_description(str(fmus[n])).modelVariables}}
    assert with_kernel == set(KERNELS)
    for name in KERNELS:
        f = open_fmu(fmus[name], "other")
        f.fmu.setupExperiment(startTime=0.0)
        f.set(kernel="fortran")
        f.fmu.enterInitializationMode()
        with pytest.raises(FMICallException) as e:
            f.fmu.exitInitializationMode()
        assert e.value.status == fmi2Error and "parameter 'kernel': 'fortran' is not one of native, numpy" \
            in f.messages[-1][1]


@pytest.mark.parametrize("name", NAMES)
def test_do_step_before_initialisation_is_an_error_and_the_instance_can_be_freed(fmus, tmp_path, name):
    unzipdir = Path(extract(str(fmus[name]), unzipdir=str(tmp_path / name)))
    f = Instance(fmus[name], unzipdir, "early")
    with pytest.raises(FMICallException) as e:
        f.fmu.doStep(0.0, 0.001)
    assert e.value.status == fmi2Error
    [(status, message)] = [(s, m) for s, m in f.messages if s >= fmi2Error]
    assert status == fmi2Error and message.startswith(f"{name}: fmi2DoStep is not allowed"), message
    f.close()
    # and the library serves a new instance through a whole run
    g = Instance(fmus[name], unzipdir, "after")
    g.init()
    g.fmu.doStep(0.0, 0.001)
    g.fmu.terminate()
    g.close()
