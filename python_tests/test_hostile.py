"""Hostile-caller tests of both FMUs (dist/LuGreBallScrew.fmu, dist/FrictionController.fmu) and
of their FMI 3.0 archives (dist/fmi3/*.fmu): one suite, hostile/probes.py, run for the model keys
plant, ctrl (FMI 2.0) and plant3, ctrl3 (FMI 3.0); probes.ONE_VERSION lists the few that apply to
one version only, and why.

Every probe runs in a subprocess (python_tests/hostile/probe.py), many per process, risky ones
alone, so that a segfault, abort or hang is a test failure instead of killing pytest. Expected
answers are those of the standard of the version (hostile/table.py, hostile/table3.py): refused
calls return Error (or Discard where the standard says so) with a logged message and leave the
instance usable; nothing crashes, hangs or disturbs another instance.
"""
import collections
import pathlib
import sys

import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from hostile import fmi, probes, runner  # noqa: E402

GROUPS = collections.defaultdict(list)
for _name, _p in probes.PROBES.items():
    GROUPS[_p.group].append(_name)

MAIN_TIMEOUT = 90
ISOLATED_TIMEOUT = 60  # generous: a hang still fails, a slow CI machine does not


@pytest.fixture(scope="session")
def fmu_root(tmp_path_factory):
    for archive in fmi.missing_archives():
        pytest.fail(f"{archive} missing: build it with `cargo run --release --bin package` in the checkout", pytrace=False)
    return fmi.extract_all(tmp_path_factory.mktemp("hostile_fmus"))


@pytest.fixture(scope="session")
def group_runs(fmu_root):
    runs = []
    for group, names in GROUPS.items():
        isolated = len(names) == 1 and names[0] == group
        runs.append(runner.Run(group, [runner.PYTHON, str(runner.HERE / "probe.py"), str(fmu_root), *names],
                               ISOLATED_TIMEOUT if isolated else MAIN_TIMEOUT))
    done = runner.run_all(runs)
    total = sum(r.seconds for r in done)
    print(f"\nhostile: {len(probes.PROBES)} probes in {len(done)} subprocesses, "
          f"{sum(x.get('checks', 0) for r in done for x in r.records)} checks, {total:.1f} s of subprocess time")
    return {r.label: r for r in done}


@pytest.mark.parametrize("name", sorted(probes.PROBES))
def test_probe(group_runs, name):
    run = group_runs[probes.PROBES[name].group]
    record = next((r for r in run.records if r["probe"] == name), None)
    if record is None:
        pytest.fail(f"{name}: no result: {run.describe()}", pytrace=False)
    if record.get("skipped"):
        pytest.skip(record["skipped"])
    failures = record["failures"]
    more = record["n_failures"] - len(failures)
    assert record["ok"], (f"{name}: {record['n_failures']} of {record['checks']} checks failed:\n  "
                          + "\n  ".join(f[:600] for f in failures) + (f"\n  ... and {more} more" if more > 0 else ""))


def test_no_subprocess_crashed(group_runs):
    """Every probe subprocess exits 0 within its timeout (a crash after the last probe counts too)."""
    bad = [r.describe() for r in group_runs.values() if r.timed_out or r.returncode != 0]
    assert not bad, "\n\n".join(bad)
