#!/usr/bin/env bash
# Native closed-loop benchmark: benches/native_loop.c (a C master, no Python) runs the plant and
# the controller of dist/ in the Gauss-Seidel loop through FMI 2.0 and through FMI 3.0 and prints
# ns per step for each, and their ratio. Prints figures; asserts nothing about time.
# With valgrind installed it also counts the instructions per step (callgrind; deterministic,
# so it compares builds on a noisy machine where wall time cannot). Given BASELINE_DIST (the
# dist/ of another build, e.g. an older commit's), it measures that build's FMI 2 loop the same
# way, alternating runs, and prints the ratios.
# Usage: bash benches/native_loop.sh [BASELINE_DIST]   (after `cargo run --release --bin package`)
set -euo pipefail
cd "$(dirname "$0")/.."
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
gcc -O2 -Wall -Wextra -o "$work/native_loop" benches/native_loop.c -ldl
# Per version: unzip both FMUs and read binary path, token/GUID, value references and the
# communication step (the controller's DefaultExperiment).
args() {
    python3 - "$1" "$work/v$1${2:+b}" "${2:-dist}" <<'PY'
import sys, zipfile, xml.etree.ElementTree as ET
version, out, dist = sys.argv[1], sys.argv[2], sys.argv[3]
folder, platform = (dist, "linux64") if version == "2" else (f"{dist}/fmi3", "x86_64-linux")
words = []
for fmu, names in (("LuGreBallScrew", ("q", "qdot", "u")), ("FrictionController", ("q", "qdot", "u"))):
    zipfile.ZipFile(f"{folder}/{fmu}.fmu").extractall(f"{out}/{fmu}")
    root = ET.parse(f"{out}/{fmu}/modelDescription.xml").getroot()
    token = root.get("guid") or root.get("instantiationToken")
    vrs = {v.get("name"): v.get("valueReference") for v in root.iter() if v.get("valueReference") and v.get("name")}
    words += [f"{out}/{fmu}/binaries/{platform}/{fmu}.so", token]
    words.append(" ".join(vrs[n] for n in names))
    step = root.find("DefaultExperiment").get("stepSize")
plant_so, plant_token, plant_vrs, ctrl_so, ctrl_token, ctrl_vrs = words
print(version, plant_so, plant_token, ctrl_so, ctrl_token, plant_vrs, ctrl_vrs, step)
PY
}
a2=$(args 2); a3=$(args 3)
fmi2=$("$work/native_loop" $a2)
fmi3=$("$work/native_loop" $a3)
echo "$fmi2"
echo "$fmi3"
python3 - "$fmi2" "$fmi3" <<'PY'
import re, sys
m2, m3 = (float(re.search(r"median (\d+) ns", s).group(1)) for s in sys.argv[1:])
c2, c3 = (re.search(r"checksum of u (\S+)", s).group(1) for s in sys.argv[1:])
print(f"FMI 3 / FMI 2 per step: {m3 / m2:.3f}; same trajectory: {c2 == c3}")
PY
steps=35000  # ROUNDS * STEPS of native_loop.c
instructions() {  # instructions per step of one run (loading and instantiation included, < 2 %)
    valgrind --tool=callgrind --callgrind-out-file=/dev/null "$work/native_loop" "$@" 2>&1 \
        | awk -v n=$steps '/refs:/ { gsub(",", "", $NF); printf "%.0f", $NF / n }'
}
if command -v valgrind >/dev/null; then
    echo "instructions per step (callgrind): FMI 2 $(instructions $a2), FMI 3 $(instructions $a3)"
fi
if [ -n "${1:-}" ]; then
    b2=$(args 2 "$1")
    # Alternate the two builds and keep each one's minimum: the fairest wall-time ratio on a
    # machine whose load comes and goes.
    best() { grep -o "min [0-9]* ns" | grep -o "[0-9]*"; }
    now=999999; base=999999
    for _ in 1 2 3 4 5; do
        x=$("$work/native_loop" $a2 | best); [ "$x" -lt "$now" ] && now=$x
        x=$("$work/native_loop" $b2 | best); [ "$x" -lt "$base" ] && base=$x
    done
    echo "FMI 2, this build / baseline ($1): min $now ns / $base ns = $(python3 -c "print(f'{$now/$base:.3f}')")"
    if command -v valgrind >/dev/null; then
        i_now=$(instructions $a2); i_base=$(instructions $b2)
        echo "instructions per step, this build / baseline: $i_now / $i_base = $(python3 -c "print(f'{$i_now/$i_base:.3f}')")"
    fi
fi
