#!/usr/bin/env bash
# Memcheck of both packaged FMUs, FMI 2.0 and FMI 3.0: scripts/valgrind_loop.c (one small C master
# for both versions, its first argument the version; no Python under valgrind) dlopen()s
# binaries/linux64/<id>.so of each unpacked dist/*.fmu and binaries/x86_64-linux/<id>.so of each
# dist/fmi3/*.fmu and loops instantiate / initialise / steps with set-get of the Real (Float64)
# variables / FMU state get-serialise-deserialise-set (when the modelDescription says the FMU can) /
# reset / terminate / free, with a few refused calls for the error paths (FMI 3.0: eventModeUsed
# alternating, nValues, fmi3DoStep's four out-pointers).
# Fails on any memcheck error (invalid read/write, uninitialised use, ...) and on definitely lost
# bytes. Usage: scripts/valgrind.sh [ITERATIONS [STEPS]]   (defaults 50 and 300; FMI 3.0 runs
# half the iterations, its loop covers more functions per iteration)
# Needs gcc, valgrind, python3 (stdlib only); scripts/system-deps.sh installs the first two.
set -euo pipefail
cd "$(dirname "$0")/.."
iterations=${1:-50}
steps=${2:-300}
for f in dist/LuGreBallScrew.fmu dist/FrictionController.fmu dist/fmi3/LuGreBallScrew.fmu dist/fmi3/FrictionController.fmu; do
    [ -f "$f" ] || { echo "$f is missing: run 'cargo run --release --quiet --bin package'" >&2; exit 1; }
done
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
gcc -O1 -g -Wall -Wextra -o "$work/valgrind_loop" scripts/valgrind_loop.c -ldl -lm

# Per FMU: unzip, then read from its modelDescription the identifier, GUID (FMI 3.0: the
# instantiationToken), the capability flags, and the value references of the Real (FMI 3.0:
# Float64) inputs and outputs (and of `mode`, cycled 0,1,2). FMI 2.0 takes a resource URI, FMI 3.0
# a resource path ending in a separator.
describe() {
    python3 - "$1" "$2" <<'PY'
import sys, zipfile, xml.etree.ElementTree as ET
fmu, out = sys.argv[1], sys.argv[2]
zipfile.ZipFile(fmu).extractall(out)
root = ET.parse(f"{out}/modelDescription.xml").getroot()
cs = root.find("CoSimulation")
ident = cs.get("modelIdentifier")
if root.get("fmiVersion") == "3.0":
    state = "1" if cs.get("canSerializeFMUState") == "true" and cs.get("canGetAndSetFMUState") == "true" else "0"
    variables = list(root.find("ModelVariables"))
    reals = [(v.get("name"), v.get("valueReference"), v.get("causality")) for v in variables if v.tag == "Float64"]
    binary, token, resources = f"{out}/binaries/x86_64-linux/{ident}.so", root.get("instantiationToken"), f"{out}/resources/"
else:
    state = "1" if cs.get("canSerializeFMUstate") == "true" and cs.get("canGetAndSetFMUstate") == "true" else "0"
    variables = list(root.iter("ScalarVariable"))
    reals = [(v.get("name"), v.get("valueReference"), v.get("causality")) for v in variables if v.find("Real") is not None]
    binary, token, resources = f"{out}/binaries/linux64/{ident}.so", root.get("guid"), f"file://{out}/resources"
ins = ",".join(vr for _, vr, c in reals if c == "input") or "-"
outs = ",".join(vr for _, vr, c in reals if c == "output") or "-"
mode = [v.get("valueReference") for v in variables if v.get("name") == "mode"]
extra = f"{mode[0]} 0,1,2" if mode else ""
print(f"{binary} {token} {resources} {state} {ins} {outs} {extra}")
PY
}

status=0
passed=0
failed=0
iterations3=$(( (iterations + 1) / 2 ))
for fmu in LuGreBallScrew FrictionController fmi3/LuGreBallScrew fmi3/FrictionController; do
    name=${fmu//\//-}   # fmi3-LuGreBallScrew
    case $fmu in
        fmi3/*) version=3 n=$iterations3 ;;
        *) version=2 n=$iterations ;;
    esac
    read -r so guid uri state ins outs int_vr int_values <<<"$(describe "dist/$fmu.fmu" "$work/$name")"
    log="$work/$name.valgrind.log"
    start=$(date +%s%N)
    if valgrind --tool=memcheck --leak-check=full --errors-for-leak-kinds=definite \
        --error-exitcode=1 --log-file="$log" \
        "$work/valgrind_loop" "$version" "$so" "$guid" "$uri" "$n" "$steps" "$state" "$ins" "$outs" \
        ${int_vr:+"$int_vr" "$int_values"}; then
        result=ok
        passed=$((passed + 1))
    else
        result=FAILED
        failed=$((failed + 1))
        status=1
    fi
    ms=$(( ($(date +%s%N) - start) / 1000000 ))
    seconds=$(printf '%d.%03d' $((ms / 1000)) $((ms % 1000)))
    errors=$(grep -o 'ERROR SUMMARY: [0-9]* errors' "$log" | grep -o '[0-9]*' | head -1)
    definite=$(grep -o 'definitely lost: [0-9,]* bytes' "$log" | grep -o '[0-9,]*' | head -1)
    invalid=$(grep -c 'Invalid \(read\|write\|free\)' "$log" || true)
    echo "valgrind $name: $result, ${errors:-?} errors, ${invalid} invalid accesses, definitely lost ${definite:-0} bytes, ${seconds} s"
    if [ "$result" != ok ]; then
        sed -n '1,200p' "$log" >&2
    fi
done
# The plain closing line CI reads, as this script runs last in scripts/test.sh.
echo "valgrind: $passed passed, $failed failed"
exit $status
