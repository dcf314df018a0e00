"""Untrusted files: a scenario is data only (no eval, exec or pickle anywhere in the sources that
read it), and an FMU archive whose entries would land outside its extraction folder (zip slip) or
that holds a symbolic link is refused, with a clear error, before anything is extracted."""
from __future__ import annotations

import ast
import os
import re
import stat
import zipfile
from pathlib import Path

import pytest

from orchestrator.archive import ArchiveError, check_archive, safe_extract
from orchestrator.errors import ScenarioError
from orchestrator.run import run_scenario

from support.build import ROOT
from support.scenarios import SCENARIOS

SOURCES = ("orchestrator", "components", "fmus")
CODE_FROM_DATA = {"eval", "exec", "compile", "__import__"}
UNSAFE_MODULES = {"pickle", "cPickle", "_pickle", "marshal", "shelve", "dill", "cloudpickle", "joblib", "yaml"}


def findings(path: Path) -> list[str]:
    """Calls that turn data into code or objects, found in the syntax tree (comments do not count)."""
    tree, out = ast.parse(path.read_text(encoding="utf-8"), str(path)), []
    for node in ast.walk(tree):
        where = f"{path.relative_to(ROOT)}:{getattr(node, 'lineno', 0)}"
        if isinstance(node, ast.Call):
            f = node.func
            if isinstance(f, ast.Name) and f.id in CODE_FROM_DATA or \
                    isinstance(f, ast.Attribute) and f.attr in CODE_FROM_DATA - {"compile"}:  # not re.compile
                out.append(f"{where}: call of {ast.unparse(f)}()")
            for kw in node.keywords:
                if kw.arg == "allow_pickle" and not (isinstance(kw.value, ast.Constant) and kw.value.value is False):
                    out.append(f"{where}: allow_pickle")
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module or ""]
            out += [f"{where}: import {n}" for n in names if n.split(".")[0] in UNSAFE_MODULES]
    return out


def test_no_eval_exec_or_pickle_in_the_sources():
    files = [p for d in SOURCES for p in sorted((ROOT / d).rglob("*.py"))]
    assert len(files) > 20
    assert [f for p in files for f in findings(p)] == []
    # and the same check finds them where they are
    probe = ROOT / "orchestrator" / "_probe_for_test.py"
    try:
        probe.write_text("import pickle\nfrom marshal import loads\nx = eval('1')\nnp.load(f, allow_pickle=True)\n")
        assert len(findings(probe)) == 4
    finally:
        probe.unlink()


def test_scenario_values_that_look_like_code_are_only_values(tmp_path, scenario_file):
    marker = tmp_path / "pwned"
    code = f"__import__('os').system('touch {marker}')"
    path = scenario_file(f"""
        stop_time = "{code}"
        step = 0.1
        [instances.x]
        model = "ToyIntegrator"
        """)
    with pytest.raises(ScenarioError, match=r"stop_time: must be a number of seconds, got \"__import__"):
        run_scenario(path, tmp_path / "out", (), "direct")
    path = scenario_file(f"""
        stop_time = 0.2
        step = 0.1
        description = "{code}"
        [instances.x]
        model = "ToyFaulty"
        parameters = {{ message = "{code}", fail_time = 0.1 }}
        """, name="msg")
    r = run_scenario(path, tmp_path / "out2", (), "direct")
    assert r.status == "failed" and code in r.error  # carried as text, never run
    assert not marker.exists()


def _evil_copy(src: Path, dst: Path, name: str, symlink: bool = False) -> Path:
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.infolist():
            zout.writestr(item, zin.read(item))
        info = zipfile.ZipInfo("placeholder")
        info.filename = name  # as written: ZipInfo would normalise some names
        if symlink:
            info.external_attr = (stat.S_IFLNK | 0o777) << 16
        zout.writestr(info, "/etc/passwd" if symlink else "evil")
    return dst


EVIL = [("../../evil", False), ("resources/../../../evil", False), ("/tmp/quadload_evil_abs", False),
        ("C:/evil", False), ("resources\\..\\..\\evil", False), ("resources/link", True)]


@pytest.mark.parametrize("name, symlink", EVIL, ids=[n for n, _ in EVIL])
def test_an_fmu_with_an_escaping_entry_is_refused_before_extraction(tmp_path, registered_fmus, scenario_file,
                                                                    quadload, monkeypatch, name, symlink):
    fmus = tmp_path / "fmus"
    fmus.mkdir()
    fmu = _evil_copy(registered_fmus / "ToyGain.fmu", fmus / "ToyGain.fmu", name, symlink)
    path = scenario_file("""
        stop_time = 0.1
        step = 0.1
        [instances.gain]
        model = "ToyGain"
        inputs = { u = 1.0, enabled = true }
        """)
    import orchestrator.backends.fmi as backend
    folders = []
    monkeypatch.setattr(backend.tempfile, "mkdtemp", lambda *a, **k: folders.append(a) or str(tmp_path / "x"))
    rc, _, err = quadload("run", path, "--fmus", fmus, "--out", tmp_path / "out")
    assert rc == 1
    problem = "is a symbolic link" if symlink else r"(contains '\.\.'|is an absolute path|contains a backslash)"
    assert re.fullmatch(rf"quadload: error: {re.escape(str(path))}: instances\.gain\.model: {re.escape(str(fmu))} is "
                        rf"not a usable FMU: {re.escape(str(fmu))}: entry {re.escape(repr(name))} {problem}.*nothing "
                        r"was extracted\n", err), err
    assert folders == []  # no extraction folder was even made
    assert not any(p.name == "evil" for p in tmp_path.parent.rglob("evil"))
    assert not Path("/tmp/quadload_evil_abs").exists()


def test_safe_extract_refuses_and_writes_nothing(tmp_path, registered_fmus):
    fmu = _evil_copy(registered_fmus / "ToyGain.fmu", tmp_path / "x.fmu", "a/../../evil")
    with pytest.raises(ArchiveError, match=r"entry 'a/\.\./\.\./evil' contains '\.\.'"):
        safe_extract(fmu, tmp_path / "into")
    assert not (tmp_path / "into").exists() and not (tmp_path / "evil").exists()
    good = safe_extract(registered_fmus / "ToyGain.fmu", tmp_path / "ok")
    assert (good / "modelDescription.xml").is_file()
    assert len(check_archive(registered_fmus / "ToyGain.fmu")) > 3


def test_an_archive_too_large_or_not_a_zip_is_refused(tmp_path, monkeypatch, registered_fmus):
    import orchestrator.archive as archive
    monkeypatch.setattr(archive, "MAX_TOTAL_BYTES", 1000)
    with pytest.raises(ArchiveError, match=r"expands to \d+ bytes, more than the 1000 allowed"):
        check_archive(registered_fmus / "ToyGain.fmu")
    junk = tmp_path / "junk.fmu"
    junk.write_bytes(b"not a zip")
    with pytest.raises(ArchiveError, match=r"not a readable zip archive"):
        check_archive(junk)


# -- hostile scenario, sweep and FMU files: one line each, at once -------------------------------
def _first_line_of(tmp_path, *argv) -> str:
    """The first line `quadload ARGV` prints on stderr, from a child that must exit 1 within 30 s (a hang
    watchdog: a FIFO read would block, /dev/zero fill the memory)."""
    from support import cli_children
    child = cli_children.quadload(*argv, logs=tmp_path / "logs" / str(len(list(tmp_path.glob("logs/*")))))
    assert child.wait(30) == 1, child.err()
    assert "Traceback" not in child.err()
    return child.err().splitlines()[0]


def test_a_scenario_nested_hundreds_of_levels_deep_is_one_line(tmp_path):
    deep = tmp_path / "deep.toml"
    deep.write_text("a = " + "[" * 500 + "]" * 500 + "\n")  # deeper than tomllib can read
    assert _first_line_of(tmp_path, "check", deep) == (f"quadload: error: {deep}: not read: nested more than 32 "
                                                       "levels deep (arrays and tables within each other)")
    deep.write_text("[instances.x]\nmodel = \"ToyGain\"\nparameters = { k = " + "[" * 100 + "]" * 100 + " }\n")
    assert _first_line_of(tmp_path, "check", deep) == (f"quadload: error: {deep}: instances.x.parameters.k...: nested "
                                                       "more than 32 levels deep (arrays and tables within each other)")
    text = "x=" + "[" * 600 + "]" * 600
    assert _first_line_of(tmp_path, "check", SCENARIOS / "toy_loop.toml", "--set", text) == \
        f"quadload: error: --set: {text}: nested more than 32 levels deep (arrays and tables within each other)"


def test_a_scenario_or_sweep_file_that_is_a_device_a_fifo_a_folder_or_huge_is_refused_unread(tmp_path):
    fifo = tmp_path / "fifo.toml"
    os.mkfifo(fifo)
    huge = tmp_path / "huge.toml"
    with open(huge, "wb") as f:  # sparse: no disk used
        f.truncate(16 * 2**20 + 1)
    link = tmp_path / "zero.toml"
    link.symlink_to("/dev/zero")
    for path, says in ((Path("/dev/zero"), "cannot read: not a regular file: a character device"),
                       (link, "cannot read: not a regular file: a character device"),
                       (fifo, "cannot read: not a regular file: a FIFO"),
                       (tmp_path, "cannot read: not a regular file: a folder"),
                       (huge, "cannot read: 16777217 bytes, more than the limit of a scenario file = 16777216")):
        assert _first_line_of(tmp_path, "run", path, "--out", tmp_path / "out") == f"quadload: error: {path}: {says}"
    assert _first_line_of(tmp_path, "study", fifo, "--out", tmp_path / "study") == \
        f"quadload: error: {fifo}: cannot read: not a regular file: a FIFO"
    sweep = tmp_path / "sw.toml"
    sweep.write_text(f'base = "{Path("/dev/zero")}"\n[grid]\n"gain.k" = [1.0]\n')
    assert _first_line_of(tmp_path, "study", sweep, "--out", tmp_path / "study") == (
        f"quadload: error: {sweep}: base: cannot read the base scenario: /dev/zero: cannot read: not a regular file: "
        "a character device")
    assert not (tmp_path / "out").exists() and not (tmp_path / "study").exists()


def _with_description(src: Path, dst: Path, description: bytes) -> Path:
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.infolist():
            zout.writestr(item, description if item.filename == "modelDescription.xml" else zin.read(item))
    return dst


_MODEL = (b'<fmiModelDescription fmiVersion="2.0" modelName="%s" guid="x"><CoSimulation modelIdentifier="ToyGain"/>'
          b'<ModelVariables/><ModelStructure/></fmiModelDescription>')
XXE = b'<?xml version="1.0"?>\n<!DOCTYPE m [<!ENTITY xxe SYSTEM "file:///etc/passwd">]>\n' + _MODEL % b"&xxe;"
LAUGHS = (b'<?xml version="1.0"?>\n<!DOCTYPE m [<!ENTITY lol0 "lol">'
          + b"".join(b'<!ENTITY lol%d "%s">' % (k, b"&lol%d;" % (k - 1) * 10) for k in range(1, 10))
          + b"]>\n" + _MODEL % b"&lol9;")


@pytest.mark.parametrize("kind", ["not a zip", "XXE", "billion laughs"])
def test_info_on_a_bad_fmu_says_what_run_says_in_one_line(tmp_path, registered_fmus, quadload, scenario_file, kind):
    fmus = tmp_path / "fmus"
    fmus.mkdir()
    fmu = fmus / "ToyGain.fmu"
    if kind == "not a zip":
        fmu.write_bytes(b"not a zip")
    else:
        _with_description(registered_fmus / "ToyGain.fmu", fmu, XXE if kind == "XXE" else LAUGHS)
    said = {"not a zip": f"{fmu}: not a readable zip archive (File is not a zip file)",
            "XXE": "Entity 'xxe' not defined, line 3, column 55 (modelDescription.xml, line 3)",
            "billion laughs": "Maximum entity amplification factor exceeded, see xmlCtxtSetMaxAmplification., line 3, "
                              "column 56 (modelDescription.xml, line 3)"}[kind]
    rc, _, err = quadload("info", fmu)
    assert rc == 1 and err.splitlines() == [f"quadload: error: {fmu} is not a usable FMU: {said}"]
    path = scenario_file('stop_time = 0.1\nstep = 0.1\n[instances.gain]\nmodel = "ToyGain"\n')
    rc, _, err = quadload("run", path, "--fmus", fmus, "--out", tmp_path / "out")
    assert rc == 1 and err.splitlines() == [f"quadload: error: {path}: instances.gain.model: {fmu} is not a usable "
                                            f"FMU: {said}"]


def _hostile_tables(tmp_path) -> dict[str, str]:
    """Path -> what quadload says of it after "PATH: " (a device, a FIFO, a folder, a private file)."""
    fifo = tmp_path / "fifo.csv"
    os.mkfifo(fifo)
    unreadable = "cannot be read as a CSV table ({})"
    shadow = Path("/etc/shadow")
    said = {"/dev/zero": unreadable.format("not a regular file: a character device"),
            str(fifo): unreadable.format("not a regular file: a FIFO"),
            str(tmp_path): unreadable.format("not a regular file: a folder")}
    if shadow.exists():
        said[str(shadow)] = ("field 1 of the header is not a column name; allowed: time, F1, F2, F3, M1, M2, M3"
                             if os.access(shadow, os.R_OK) else unreadable.format("Permission denied"))
    return said


def _limited(limit: int):
    def apply():
        import resource
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    return apply


def test_a_table_file_that_is_a_device_a_fifo_a_folder_or_private_ends_check_and_run_cleanly(tmp_path, registered_fmus):
    """`quadload check` and `run` of a Disturbance whose table.file is /dev/zero, a FIFO nobody writes, a
    folder or /etc/shadow: exit 1 with the problem named, nothing of the file in stderr or summary.json,
    each under a 30 s hang watchdog and an address space of 1 GiB (what filled the memory or blocked)."""
    import subprocess
    import sys
    import time
    tables = _hostile_tables(tmp_path)
    secrets = [Path("/etc/shadow").read_text().split(":")[0] + ":"] if os.access("/etc/shadow", os.R_OK) else []
    children = []
    for k, path in enumerate(tables):
        scenario = tmp_path / f"s{k}.toml"
        scenario.write_text(f'stop_time = 0.01\nstep = 0.005\nfmu_dir = "{registered_fmus}"\n'
                            f'[instances.disturbance]\nmodel = "Disturbance"\n'
                            f'parameters = {{ profile = "table", "table.file" = "{path}" }}\n')
        for command in ("check", "run"):
            argv = [sys.executable, "-m", "orchestrator", command, str(scenario)]
            argv += ["--out", str(tmp_path / f"out{k}")] if command == "run" else []
            children.append((path, command, k, time.monotonic(),
                             subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                              cwd=ROOT, preexec_fn=_limited(2**30))))
    for path, command, k, started, child in children:
        out, err = child.communicate(timeout=30)
        print(f"\n{command} {path}: {time.monotonic() - started:.2f} s")
        where = f'disturbance.table.file = "{path}" (set in {tmp_path / f"s{k}.toml"}: ' \
                'instances.disturbance.parameters."table.file")'
        first = f"{where}: {path}: {tables[path]}"
        assert child.returncode == 1 and "Traceback" not in err, err
        if command == "check":
            assert err.splitlines()[:2] == ["quadload: error: 1 parameter problem:", f"  {first}"], err
        else:
            assert err.splitlines()[0] == f"quadload: run failed: {first}", err
            summary = (tmp_path / f"out{k}" / "summary.json").read_text()
            assert '"status": "failed"' in summary and not any(s in summary for s in secrets)
        assert not any(s in err + out for s in secrets)
