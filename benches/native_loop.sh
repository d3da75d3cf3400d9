#!/usr/bin/env bash
# Native closed-loop benchmark: benches/native_loop.c (a C master, no Python) runs the plant and
# the controller of dist/ in the Gauss-Seidel loop through FMI 2.0 and through FMI 3.0 and prints
# ns per step for each, and their ratio. Prints figures; asserts nothing about time.
# Usage: bash benches/native_loop.sh   (after `cargo run --release --bin package`)
set -euo pipefail
cd "$(dirname "$0")/.."
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
gcc -O2 -Wall -Wextra -o "$work/native_loop" benches/native_loop.c -ldl
# Per version: unzip both FMUs and read binary path, token/GUID and value references.
args() {
    python3 - "$1" "$work/v$1" <<'PY'
import sys, zipfile, xml.etree.ElementTree as ET
version, out = sys.argv[1], sys.argv[2]
folder, platform = ("dist", "linux64") if version == "2" else ("dist/fmi3", "x86_64-linux")
words = []
for fmu, names in (("LuGreBallScrew", ("q", "qdot", "u")), ("FrictionController", ("q", "qdot", "u"))):
    zipfile.ZipFile(f"{folder}/{fmu}.fmu").extractall(f"{out}/{fmu}")
    root = ET.parse(f"{out}/{fmu}/modelDescription.xml").getroot()
    token = root.get("guid") or root.get("instantiationToken")
    vrs = {v.get("name"): v.get("valueReference") for v in root.iter() if v.get("valueReference") and v.get("name")}
    words += [f"{out}/{fmu}/binaries/{platform}/{fmu}.so", token]
    words.append(" ".join(vrs[n] for n in names))
plant_so, plant_token, plant_vrs, ctrl_so, ctrl_token, ctrl_vrs = words
print(version, plant_so, plant_token, ctrl_so, ctrl_token, plant_vrs, ctrl_vrs)
PY
}
fmi2=$("$work/native_loop" $(args 2))
fmi3=$("$work/native_loop" $(args 3))
echo "$fmi2"
echo "$fmi3"
python3 - "$fmi2" "$fmi3" <<'PY'
import re, sys
m2, m3 = (float(re.search(r"median (\d+) ns", s).group(1)) for s in sys.argv[1:])
c2, c3 = (re.search(r"checksum of u (\S+)", s).group(1) for s in sys.argv[1:])
print(f"FMI 3 / FMI 2 per step: {m3 / m2:.3f}; same trajectory: {c2 == c3}")
PY
