"""The cross-built binaries inside the FMI 2.0 archives really work.

A small C master (tests/foreign/closed_loop.c) is compiled natively, for Windows x86_64
(mingw-w64, run under wine) and for Linux aarch64 (run under qemu-user), and runs the closed loop
for 20 s at 4 ms on the binaries of each platform; the foreign runs are compared with the linux64
run (within 1e-9 relative, and whether bit identical is printed). The exports of every foreign
binary are those of the linux64 one, and nothing is imported beyond the C runtime and the system.
scripts/system-deps.sh installs the cross compilers, wine64 and qemu-user.
"""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
MASTER = ROOT / "tests" / "foreign" / "closed_loop.c"
WINE = shutil.which("wine64") or ("/usr/lib/wine/wine64" if Path("/usr/lib/wine/wine64").exists() else None)
ARM_SYSROOT = "/usr/aarch64-linux-gnu"

PLATFORMS = {
    "linux64": {"cc": "gcc", "suffix": "so", "run": []},
    "win64": {"cc": "x86_64-w64-mingw32-gcc", "suffix": "dll", "run": [WINE]},
    "aarch64-linux": {"cc": "aarch64-linux-gnu-gcc", "suffix": "so", "run": ["qemu-aarch64", "-L", ARM_SYSROOT]},
}
# What a binary may import: the C runtime and the operating system.
WINDOWS_SYSTEM = re.compile(r"^(kernel32|msvcrt|ntdll|bcryptprimitives|userenv|ws2_32|advapi32|api-ms-win-[a-z0-9-]+)\.dll$", re.I)
LINUX_SYSTEM = {"libc.so.6", "libm.so.6", "libgcc_s.so.1", "libdl.so.2", "libpthread.so.0", "ld-linux-aarch64.so.1"}


def tool(name):
    if name is None or shutil.which(name) is None and not Path(str(name)).exists():
        pytest.fail(f"{name} is missing: scripts/system-deps.sh installs it", pytrace=False)
    return name


@pytest.fixture(scope="module")
def unpacked(tmp_path_factory):
    out = tmp_path_factory.mktemp("foreign")
    fmus = {}
    for fmu in ("LuGreBallScrew", "FrictionController"):
        archive = ROOT / "dist" / f"{fmu}.fmu"
        if not archive.is_file():
            pytest.fail(f"{archive} is missing: run `cargo run --release --bin package`", pytrace=False)
        zipfile.ZipFile(archive).extractall(out / fmu)
        root = ET.parse(out / fmu / "modelDescription.xml").getroot()
        vrs = {v.get("name"): v.get("valueReference") for v in root.iter("ScalarVariable")}
        fmus[fmu] = {"dir": out / fmu, "guid": root.get("guid"), "vrs": vrs,
                     "step": root.find("DefaultExperiment").get("stepSize")}
    return out, fmus


def binary(fmus, fmu, platform):
    path = fmus[fmu]["dir"] / "binaries" / platform / f"{fmu}.{PLATFORMS[platform]['suffix']}"
    if not path.is_file():
        pytest.fail(f"{path.name} for {platform} is not in the archive (the package command said why)", pytrace=False)
    return path


def run_loop(unpacked, platform, mode):
    out, fmus = unpacked
    spec = PLATFORMS[platform]
    exe = out / f"master-{platform}{'.exe' if platform == 'win64' else ''}"
    if not exe.exists():
        subprocess.run([tool(spec["cc"]), "-O2", "-o", str(exe), str(MASTER)] + (["-ldl"] if platform == "linux64" else []),
                       check=True, capture_output=True)
    plant, ctrl = fmus["LuGreBallScrew"], fmus["FrictionController"]
    paths = [binary(fmus, "LuGreBallScrew", platform), binary(fmus, "FrictionController", platform)]
    if platform == "win64":
        paths = ["Z:" + str(p).replace("/", "\\") for p in paths]
    vrs = [plant["vrs"][n] for n in ("q", "qdot", "z", "u")] + [ctrl["vrs"][n] for n in ("q", "qdot", "u", "mode")]
    command = [tool(c) if i == 0 else c for i, c in enumerate(spec["run"])] + [str(exe), str(paths[0]), plant["guid"],
                                                                                str(paths[1]), ctrl["guid"], str(mode), *vrs,
                                                                                ctrl["step"]]
    env = {**os.environ, "WINEDEBUG": "-all", "WINEPREFIX": str(out / "wine")}
    done = subprocess.run(command, capture_output=True, text=True, timeout=600, env=env)
    assert done.returncode == 0, f"{platform}: exit {done.returncode}: {done.stderr[-2000:]}"
    rows = [[float.fromhex(x) for x in line.split()] for line in done.stdout.splitlines()]
    return np.array(rows)


@pytest.mark.parametrize("platform", ["win64", "aarch64-linux"])
@pytest.mark.parametrize("mode", [0, 2])
def test_foreign_closed_loop_equals_linux64(unpacked, platform, mode):
    native = run_loop(unpacked, "linux64", mode)
    foreign = run_loop(unpacked, platform, mode)
    assert native.shape == foreign.shape == (5001, 5)
    assert np.all(np.isfinite(foreign))
    scale = np.max(np.abs(native), axis=0)
    relative = np.max(np.abs(foreign - native), axis=0) / np.where(scale > 0, scale, 1.0)
    identical = np.array_equal(foreign.view(np.uint64), native.view(np.uint64))
    print(f"{platform}, mode {mode}: max relative difference per column (t, q, qdot, z, u) "
          f"{np.array2string(relative, precision=2)}; bit identical: {identical}")
    assert np.all(relative <= 1e-9), relative
    # The loop really ran: the controller tracks the paper's reference (|q| up to 0.2 rad).
    assert 0.15 < scale[1] < 0.25


def exports_and_imports(path, platform):
    if platform == "win64":
        text = subprocess.run([tool("x86_64-w64-mingw32-objdump"), "-p", str(path)], capture_output=True, text=True, check=True).stdout
        imports = set(re.findall(r"DLL Name: (\S+)", text))
        table = text[text.find("[Ordinal/Name Pointer] Table"):]
        exports = set(re.findall(r"\]\s+(fmi[23]\w+)", table))
    else:
        readelf = "readelf" if platform == "linux64" else "aarch64-linux-gnu-readelf"
        dynamic = subprocess.run([tool(readelf), "-d", "--dyn-syms", "-W", str(path)], capture_output=True, text=True, check=True).stdout
        imports = set(re.findall(r"\(NEEDED\)\s+Shared library: \[([^\]]+)\]", dynamic))
        exports = {line.split()[-1] for line in dynamic.splitlines()
                   if " FUNC " in line and " GLOBAL " in line and " UND " not in line and line.split()[-1].startswith("fmi")}
    return exports, imports


@pytest.mark.parametrize("platform", ["win64", "aarch64-linux"])
@pytest.mark.parametrize("fmu", ["LuGreBallScrew", "FrictionController"])
def test_foreign_exports_and_imports(unpacked, platform, fmu):
    _, fmus = unpacked
    native, _ = exports_and_imports(binary(fmus, fmu, "linux64"), "linux64")
    exports, imports = exports_and_imports(binary(fmus, fmu, platform), platform)
    assert len([n for n in native if n.startswith("fmi2")]) >= 34 and len([n for n in native if n.startswith("fmi3")]) >= 75
    assert exports == native, f"missing {sorted(native - exports)[:5]}, extra {sorted(exports - native)[:5]}"
    if platform == "win64":
        foreign = [i for i in imports if not WINDOWS_SYSTEM.match(i)]
    else:
        foreign = sorted(imports - LINUX_SYSTEM)
    assert not foreign, f"{fmu} for {platform} imports {foreign}"
