"""The folder a resource URI names (fmus/native/resource_uri.c, compiled alone with the test program
tests/hosts/resource_uris.c): every form FMI hosts write, Windows drive letters included, read by
their form on Linux as on Windows; a folder on another host as a UNC path where the build allows
it (QL_UNC_PATHS, Windows' default) and refused elsewhere; escapes that are no byte of a path refused."""
from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path
from urllib.parse import quote

import pytest

from support.native_hosts import HOSTS, ROOT, cc, wine64

MINGW = "x86_64-w64-mingw32-gcc"
NULL = "--null"   # the test program's word for a null pointer
USAGE = "(file:///path, file:/path or file://localhost/path)"
NOT_AN_ESCAPE = "is not a percent escape (a '%' and two hexadecimal digits)"
ELSEWHERE = "a folder on another host is reachable on Windows only (as a UNC path)"

EVERYWHERE = {
    "file:///a/b": "/a/b",
    "file:/a/b": "/a/b",
    "file://localhost/a/b": "/a/b",
    "FILE://LocalHost/a/b": "/a/b",
    "file:///a/b/": "/a/b",
    "file:///a/b//": "/a/b",
    "file:///": "/",
    "file:/": "/",
    "file:///tmp/a%20folder%20100%25%20f%C3%BCr": "/tmp/a folder 100% für",
    "file:///a%2Fb": "/a/b",
    "file:///C:/dir": "C:/dir",
    "file://localhost/C:/dir": "C:/dir",
    "file:/C:/dir": "C:/dir",
    "file:C:/dir": "C:/dir",
    "file:///c:/dir": "c:/dir",
    "file:///C%3A/dir": "C:/dir",
    "file:///z%3a/dir": "z:/dir",
    "file:///Z:/tmp/f%C3%BCr%20FMUs/resources/": "Z:/tmp/für FMUs/resources",
    "file:///C:/": "C:/",
    "file:///C:": "C:/",
    "file:///C://": "C:/",
    "file:///C:dir": "/C:dir",        # no drive's root: a name like any other
    "file:///CD:/x": "/CD:/x",
    "": "",
    NULL: "",
}
REFUSED = {
    "file:///a%zz": f"'%zz' {NOT_AN_ESCAPE}",
    "file:///a%4": f"'%4' {NOT_AN_ESCAPE}",
    "file:///a%": f"'%' {NOT_AN_ESCAPE}",
    "file:///a%g0/b": f"'%g0' {NOT_AN_ESCAPE}",
    "file:///a%00b": "'%00' is a NUL byte, which no path holds",
    "http://host/a": f"not a file: URI {USAGE}",
    "/plain/path": f"not a file: URI {USAGE}",
    "C:/dir": f"not a file: URI {USAGE}",
    "file:": f"names no absolute path {USAGE}",
    "file://": f"names no absolute path {USAGE}",
    "file://localhost": f"names no absolute path {USAGE}",
    "file:relative/dir": f"names no absolute path {USAGE}",
}
ANOTHER_HOST = {
    "file://server/share/x": "//server/share/x",
    "file://server/share/x/": "//server/share/x",
    "file://srv%20a/share": "//srv a/share",
}


def _results(program, uris) -> dict[str, tuple[str, str]]:
    r = subprocess.run([program, *uris], capture_output=True, text=True, timeout=30)
    assert r.returncode == 0 and not r.stderr, r.stderr
    lines = r.stdout.split("\n")[:-1]
    assert len(lines) == len(uris), r.stdout
    return {uri: tuple(line.split(" ", 1)) for uri, line in zip(uris, lines)}


@pytest.fixture(scope="module")
def results(tmp_path_factory) -> dict[str, dict[str, tuple[str, str]]]:
    """Build (this platform's default, or with UNC paths) -> URI -> ("path" or "refused", text)."""
    folder = tmp_path_factory.mktemp("resource_uris")
    sources = [HOSTS / "resource_uris.c", ROOT / "fmus" / "native" / "resource_uri.c"]
    uris = [*EVERYWHERE, *REFUSED, *ANOTHER_HOST]
    return {build: _results(cc(sources, folder / build, f"-I{ROOT / 'fmus' / 'native'}", "-pedantic", *flags), uris)
            for build, flags in (("default", ()), ("unc", ("-DQL_UNC_PATHS=1",)))}


@pytest.mark.parametrize("build", ["default", "unc"])
@pytest.mark.parametrize("uri", EVERYWHERE)
def test_a_file_uri_names_its_folder(results, build, uri):
    assert results[build][uri] == ("path", EVERYWHERE[uri])


@pytest.mark.parametrize("build", ["default", "unc"])
@pytest.mark.parametrize("uri", REFUSED)
def test_a_uri_that_names_no_local_folder_is_refused_with_the_reason(results, build, uri):
    assert results[build][uri] == ("refused", REFUSED[uri])


@pytest.mark.parametrize("uri", ANOTHER_HOST)
def test_a_folder_on_another_host_is_a_unc_path_where_the_build_allows_it(results, uri):
    assert results["unc"][uri] == ("path", ANOTHER_HOST[uri])
    host = uri.removeprefix("file://").split("/")[0]    # as the URI writes it
    assert results["default"][uri] == ("refused", f"names the host '{host}': {ELSEWHERE}")


def _wine() -> str:
    if shutil.which(MINGW) is None:
        pytest.fail(f"{MINGW} is not installed (Debian package gcc-mingw-w64-x86-64); scripts/setup.sh installs it "
                    "when run as root", pytrace=False)
    return wine64()


@pytest.mark.slow
def test_windows_reads_a_resource_in_a_non_ascii_folder(tmp_path):
    """Built with mingw-w64 and run under wine: the folder 'für ø 日本' named by a file:///Z:/... URI
    (wine's Z: is /) is opened through the UTF-16 calls, its file read, a folder in it refused."""
    wine = _wine()
    native = ROOT / "fmus" / "native"
    models = ROOT / "components" / "native" / "models"
    program = tmp_path / "resource_read.exe"
    cmd = [MINGW, "-std=c99", "-O2", "-Wall", "-Wextra", "-pedantic", "-Werror", f"-I{native}", f"-I{models}",
           HOSTS / "resource_read.c", native / "resource_uri.c", models / "text_file.c", "-o", program]
    r = subprocess.run(list(map(str, cmd)), capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    folder = tmp_path / "für ø 日本"
    folder.mkdir()
    (folder / "start_values.json").write_text('{"k": 1}', encoding="utf-8")
    (folder / "a folder").mkdir()
    uri = "file:///Z:" + quote(str(folder))

    def read(name):
        r = subprocess.run([wine, program, uri, name], capture_output=True, text=True, timeout=120,
                           env={**os.environ, "WINEDEBUG": "-all"})
        assert r.returncode == 0, r.stderr
        return r.stdout

    assert read("start_values.json") == 'read {"k": 1}\n'
    assert read("a folder") == "refused not a regular file: a folder\n"
    assert read("none.json") == "absent No such file or directory\n"
