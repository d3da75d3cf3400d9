"""The release as a user gets it: dist/SHA256SUMS written by the package command, the Python
package's metadata, and `python -m cosim --fmus DIR` run from another folder on a copy of the FMUs
(the FMU folder is not tied to the checkout)."""
from __future__ import annotations

import hashlib
import importlib.metadata
import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import cosim
from cosim.loop import DIST, ROOT


def test_package_command_writes_the_checksums_of_the_release():
    # `cargo run --release --bin package` alone (not scripts/main.sh) writes dist/SHA256SUMS, in
    # sha256sum's format; the digests are recomputed here with hashlib, not with the Rust code.
    sums = (DIST / "SHA256SUMS").read_text()
    listed = {}
    for line in sums.splitlines():
        digest, name = line.split("  ", 1)
        assert len(digest) == 64 and digest == digest.lower(), line
        listed[name] = digest
    assert set(listed) == {"LuGreBallScrew.fmu", "FrictionController.fmu", "fmi3/LuGreBallScrew.fmu",
                           "fmi3/FrictionController.fmu", "BallScrewServo.ssp"}
    for name, digest in listed.items():
        assert hashlib.sha256((DIST / name).read_bytes()).hexdigest() == digest, name
    assert "sha256sum" not in (ROOT / "scripts" / "main.sh").read_text()  # one writer of the sums


def test_metadata_declares_the_real_dependencies_and_one_version():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    names = {d.split(">")[0].split("=")[0].strip().lower() for d in project["dependencies"]}
    # scipy: the identification's least squares (python -m cosim identify, the study's row).
    assert names == {"fmpy", "numpy", "matplotlib", "scipy"}
    assert {"test", "sweep"} <= set(project["optional-dependencies"])
    assert project["dynamic"] == ["version"]
    assert importlib.metadata.version("cosim") == cosim.__version__


def run_cli(args, cwd, env=None):
    return subprocess.run([sys.executable, "-m", "cosim", *args], cwd=cwd, capture_output=True, text=True,
                          env={**os.environ, **(env or {})}, timeout=120)


def fmus_copy_and_workdir(tmp_path):
    """The two FMUs copied to a folder of their own, and an unrelated working directory."""
    copy = tmp_path / "fmus"
    copy.mkdir()
    for name in ("LuGreBallScrew.fmu", "FrictionController.fmu"):
        shutil.copy(DIST / name, copy / name)
    elsewhere = tmp_path / "work"
    elsewhere.mkdir()
    return copy, elsewhere


def test_fmus_folder_from_the_option_and_the_environment(tmp_path):
    copy, elsewhere = fmus_copy_and_workdir(tmp_path)
    done = run_cli(["--fmus", str(copy), "run", "--mode", "SOB", "--stop", "1", "--out", "run.csv"], elsewhere)
    assert done.returncode == 0, done.stderr
    assert (elsewhere / "run.csv").is_file() and "RMS e" in done.stdout
    done = run_cli(["run", "--stop", "1", "--out", "env.csv"], elsewhere, {"FRICTIONFMU_DIST": str(copy)})
    assert done.returncode == 0, done.stderr
    # A folder without the FMUs: a usage error that says how to point at them, no traceback.
    missing = tmp_path / "empty"
    missing.mkdir()
    done = run_cli(["--fmus", str(missing), "run", "--stop", "1"], elsewhere)
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert "--fmus DIR or FRICTIONFMU_DIST" in done.stderr and str(missing) in done.stderr
    assert str(ROOT) not in done.stderr


def test_fmus_option_after_the_subcommand(tmp_path, capsys):
    from cosim.cli import build_parser, main
    parser = build_parser()
    subcommands = next(a for a in parser._actions if a.dest == "command").choices
    assert {"run", "study", "sensing", "bench", "identify", "sweep"} <= set(subcommands)
    for name in subcommands:
        assert parser.parse_args([name, "--fmus", "D"]).fmus == "D", name
        assert parser.parse_args(["--fmus", "D", name]).fmus == "D", name
        assert parser.parse_args([name]).fmus is None, name
    # On the command line, after the subcommand: the folder is used (a run on the copy; a usage
    # error naming the empty folder, not the checkout's dist/).
    copy, elsewhere = fmus_copy_and_workdir(tmp_path)
    done = run_cli(["run", "--fmus", str(copy), "--stop", "1", "--out", "after.csv"], elsewhere)
    assert done.returncode == 0, done.stderr
    assert (elsewhere / "after.csv").is_file() and "RMS e" in done.stdout
    missing = tmp_path / "empty"
    missing.mkdir()
    done = run_cli(["run", "--stop", "1", "--fmus", str(missing)], elsewhere)
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert str(missing) in done.stderr and str(ROOT) not in done.stderr
    # Two different folders, or one given to main() after cosim chose its folder at import: an
    # error rather than a folder silently ignored.
    done = run_cli(["--fmus", str(copy), "run", "--fmus", str(missing), "--stop", "1"], elsewhere)
    assert done.returncode == 2 and "--fmus" in done.stderr and "Traceback" not in done.stderr
    try:
        main(["run", "--fmus", str(copy), "--stop", "1"])
    except SystemExit as exc:
        assert exc.code == 2
    else:
        raise AssertionError("main() ran with an --fmus folder it does not use")
    assert "FMU folder in use" in capsys.readouterr().err
