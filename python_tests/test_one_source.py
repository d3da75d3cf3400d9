"""Every paper default and the case-2 factor are written once: in the variable declarations
(src/models/*/variables.rs, rendered into modelDescription/*.xml; case 2 is the plant's
`StudyCase` annotation there).

The literals searched for come from those declarations, so the test follows them: each parameter
start value with two or more significant digits (0.246, 86.4, ...; a value such as 2.0 or 0.05
is too common to tell apart from other numbers), and the case-2 factor where it scales a
parameter. Code elsewhere reads them from the declaration (Rust: `BallScrew::paper()`,
`ControllerParams::default()`, `plant::cases`; Python: the modelDescription). The files in
ALLOWED hold independent references (the paper's numbers written down again on purpose, to check
the declaration against); each says why.

The default communication step (the controller's declared sample period, one significant digit)
has its own search, in the tests and benchmarks only: a test reads it from the declaration
(Rust: `<model>::INFO.default_experiment.step_size` or `ControllerParams::default()`; Python:
`cosim.fmu.DEFAULT_STEP` or the `sample_period` start). STEP_ALLOWED counts, per file, the
literals that mean something else or check the declaration; each says why.
"""
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SCANNED = ["src", "tests", "benches", "sim", "cosim", "python_tests", "scripts"]
SUFFIXES = {".rs", ".py", ".c", ".sh"}
# The declaration itself: the start values and the case-2 factor.
DECLARATION = {"src/models/lugre_ball_screw/variables.rs", "src/models/friction_controller/variables.rs"}
# Where the paper's numbers stand again on purpose. "tests": only from the file's `#[cfg(test)]`
# module on (the code above it must read the declaration); "all": the whole file.
ALLOWED = {
    "python_tests/lugre_reference.py": ("all", "the independent Python LuGre simulator's own copy of Table 1"),
    "python_tests/test_model_description.py": ("all", "the interface contract as the paper and docs/interface.md "
                                               "state it, checked against the generated XML"),
    "python_tests/test_one_source.py": ("all", "this test"),
    "python_tests/identify_logs.py": ("all", "synthetic true plants of the identification tests, their own "
                                      "sets written out so that the fit is checked against known values"),
    "python_tests/test_identify.py": ("all", "a synthetic true plant of the identification test, written out "
                                      "so that the fit is checked against known values"),
    "src/plant/cases.rs": ("tests", "case 2 written out again, to check the declaration's"),
    "scripts/sampling_analysis.py": ("all", "the numpy analysis of docs/sampling.md, on the paper's numbers "
                                     "independently of the FMUs"),
    "src/plant/lugre.rs": ("tests", "values computed by hand from the paper's numbers"),
    "src/plant/ball_screw.rs": ("tests", "values computed by hand from the paper's numbers"),
    "src/control/laws.rs": ("tests", "eq. 11 evaluated by hand at the paper's numbers"),
    "src/control/observer.rs": ("tests", "the observer's pole sigma0/sigma1 by hand"),
    "src/control/rigid_shaft.rs": ("tests", "the closed form at the paper's J"),
    "src/control/bandwidth_cap.rs": ("tests", "the cap's figures by hand at the paper's J, Phi and PID gains"),
    "src/control/friction_map.rs": ("tests", "a map over the paper's node range and T_s, by hand"),
    "src/control/closed_loop_tests.rs": ("all", "expected errors and the first sample's z_hat by hand"),
}


# Where the tests and benchmarks look for the default step written as a number.
STEP_SCANNED = ["tests", "benches", "python_tests"]
# file -> (how many times the step's value stands there, why it may). A count, not the whole file:
# a new literal in a listed file fails as well.
STEP_ALLOWED = {
    "python_tests/test_model_description.py": (3, "the interface contract as docs/interface.md states it "
                                               "(DefaultExperiment, sample_period start), checked against the XML"),
    "python_tests/test_fmi3.py": (1, "the FMI 3.0 description's DefaultExperiment against the contract's figures"),
    "python_tests/lugre_reference.py": (1, "the independent Python LuGre simulator's own profile grid"),
    "python_tests/identify_logs.py": (2, "the synthetic logs' own sample period and their velocity filter's "
                                      "time constant, independent of the FMUs"),
    "python_tests/test_identify.py": (6, "synthetic logs at their own period, written out so that the fit is "
                                      "checked against known values"),
    "python_tests/hostile/fmi.py": (1, "the fallback step of a description without a DefaultExperiment"),
    "tests/dopri5.rs": (3, "the integrator's own tests at an arbitrary call length"),
    "tests/plant_accuracy.rs": (1, "a range of call lengths, 0.1 to 50 ms, that the accuracy must hold over"),
    "python_tests/test_accuracy.py": (1, "a range of communication steps, 0.1 to 50 ms, that the accuracy must "
                                      "hold over"),
    "tests/computation_delay.rs": (1, "the list of periods (2, 4, 8 ms) whose beta windows docs/controller.md "
                                   "tabulates"),
}


def declared_step() -> float:
    """The controller's default experiment step, from its generated description."""
    root = ET.parse(ROOT / "modelDescription" / "FrictionController.xml").getroot()
    return float(root.find("DefaultExperiment").get("stepSize"))


def step_literals(path: Path, pattern: re.Pattern) -> list[str]:
    return [f"{number}: {line.strip()[:120]}" for number, line in enumerate(sampled_out(path), 1)
            if pattern.search(line)]


def sampled_out(path: Path) -> list[str]:
    """The lines of `path` without comments (a comment is not a literal); a Rust file's lines from
    its test module on are marked by a leading None when the allow-list wants them told apart."""
    lines = path.read_text(encoding="utf-8", errors="replace").splitlines()
    marker = "//" if path.suffix in (".rs", ".c") else "#"
    out = []
    for line in lines:
        cut = line.find(marker)
        while cut >= 0 and (line[:cut].count('"') % 2 or line[:cut].count("'") % 2 and marker == "#"):
            cut = line.find(marker, cut + 1)
        out.append(line if cut < 0 else line[:cut])
    return out


def significant_digits(text: str) -> int:
    mantissa = text.lower().split("e")[0].replace("-", "").replace(".", "")
    return len(mantissa.strip("0"))


def declared_start_values() -> dict[str, float]:
    """name -> start of every Real parameter of both FMUs, from the generated descriptions."""
    values = {}
    for model in ("LuGreBallScrew", "FrictionController"):
        root = ET.parse(ROOT / "modelDescription" / f"{model}.xml").getroot()
        for v in root.iter("ScalarVariable"):
            real = v.find("Real")
            if v.get("causality") == "parameter" and real is not None and real.get("start") is not None:
                values[f"{model}.{v.get('name')}"] = float(real.get("start"))
    return values


def distinctive_literals() -> dict[float, list[str]]:
    """value -> the parameters that start at it, for the values with >= 2 significant digits."""
    out: dict[float, list[str]] = {}
    for name, value in declared_start_values().items():
        if significant_digits(repr(value)) >= 2:
            out.setdefault(value, []).append(name)
    return out


def spellings(value: float) -> set[str]:
    """The ways a source file writes `value`: 0.246, 5682.0 / 5682, 1.662e5 / 166200.0."""
    forms = {repr(value), f"{value:g}", f"{value:e}".replace("e+0", "e").replace("e+", "e")}
    mantissa, _, exponent = f"{value:e}".partition("e")
    forms.add(f"{mantissa.rstrip('0').rstrip('.')}e{int(exponent)}")
    if value == int(value):
        forms |= {str(int(value)), f"{int(value)}.0"}
    return forms


def number_pattern(value: float) -> re.Pattern:
    alternatives = "|".join(sorted((re.escape(s) for s in spellings(value)), key=len, reverse=True))
    # Not part of a longer number or name (2.4.7.4 is no 4.7; 86.4e-3 is no 86.4); a type suffix
    # (4.7f64) is still the literal. Figure layout keywords (bottom=0.11) are no parameters.
    return re.compile(rf"(?<![\w.])(?<!left=)(?<!right=)(?<!top=)(?<!bottom=)(?:{alternatives})"
                      rf"(?![\d_]|[eE][-+]?\d|\.\d)")


def case2_factor() -> tuple[str, list[str]]:
    """The factor and the parameters of case 2 as the plant's description declares them."""
    root = ET.parse(ROOT / "modelDescription" / "LuGreBallScrew.xml").getroot()
    case = next(c for c in root.iter("StudyCase") if c.get("name") == "case2")
    return case.get("factor"), case.get("parameters").split()


# The typed fields of the case parameters (src/plant/lugre.rs), as Rust code names them.
FIELDS = {"T_c": "coulomb", "T_s": "stiction", "sigma0": "stiffness", "sigma1": "damping", "sigma2": "viscous"}


def factor_patterns() -> list[tuple[str, re.Pattern]]:
    """The factor where it scales a case parameter: a name mapped to it (`"T_c": 2.0`, `T_c=2.0`),
    or a product with it on a line about a case that names a case parameter (`2.0 * p.coulomb`)."""
    factor, names = case2_factor()
    f = rf"(?<![\w.]){re.escape(str(float(factor)).rstrip('0').rstrip('.'))}(?:\.0*)?(?![\w.])"
    parameter = "|".join(names + [FIELDS[n] for n in names if n in FIELDS])
    mapped = re.compile(rf"\b(?:{parameter})\b[\"']?\s*[:=]\s*{f}(?!\s*\*)")
    product = re.compile(rf"(?i)(?=.*\bcase)(?=.*\b(?:{parameter})\b).*(?:{f}\s*\*|\*\s*{f})")
    return [(f"the case-2 factor {factor} for a case parameter", mapped),
            (f"the case-2 factor {factor} scaling a case parameter", product)]


def source_files():
    for top in SCANNED:
        for path in sorted((ROOT / top).rglob("*")):
            rel = path.relative_to(ROOT).as_posix()
            if path.suffix in SUFFIXES and path.is_file() and rel not in DECLARATION and "/target/" not in rel:
                yield rel, path


def hits(rel: str, path: Path, patterns: list[tuple[str, re.Pattern]]):
    scope = ALLOWED.get(rel, (None, ""))[0]
    if scope == "all":
        return []
    lines = sampled_out(path)
    found = []
    in_tests = False
    for number, line in enumerate(lines, 1):
        if path.suffix == ".rs" and line.strip() == "#[cfg(test)]":
            in_tests = True
        if scope == "tests" and in_tests:
            continue
        for what, pattern in patterns:
            if pattern.search(line):
                found.append(f"{rel}:{number}: {what}: {line.strip()[:120]}")
    return found


def test_the_literals_come_from_the_declaration():
    literals = distinctive_literals()
    # The declaration has such values, both FMUs' (a test that searched for nothing would pass).
    assert {"LuGreBallScrew.J", "LuGreBallScrew.sigma0", "FrictionController.pid_kp"} <= {
        n for names in literals.values() for n in names}
    assert all(significant_digits(repr(v)) >= 2 for v in literals)
    patterns = [(f"{v!r} (the start of {', '.join(names)})", number_pattern(v)) for v, names in literals.items()]
    found = [h for rel, path in source_files() for h in hits(rel, path, patterns)]
    assert not found, ("paper defaults written outside the declaration (read them from it, or add the file to "
                       "ALLOWED with the reason it is an independent reference):\n" + "\n".join(found))


def test_the_case2_factor_comes_from_the_declaration():
    factor, names = case2_factor()
    assert float(factor) != 1.0 and {"T_c", "sigma0"} <= set(names)
    found = [h for rel, path in source_files() for h in hits(rel, path, factor_patterns())]
    assert not found, ("the case-2 factor written outside the plant's declaration (read it from there):\n"
                       + "\n".join(found))


def test_the_default_step_comes_from_the_declaration():
    step = declared_step()
    pattern = number_pattern(step)
    # The search finds what it looks for (a test that searched for nothing would pass).
    assert pattern.search(f"closed_loop(stop=1.0, step={step!r})") and pattern.search(f"h = -{step!r}")
    found, counted = [], {}
    for top in STEP_SCANNED:
        for path in sorted((ROOT / top).rglob("*")):
            rel = path.relative_to(ROOT).as_posix()
            if path.suffix in SUFFIXES and path.is_file() and "/target/" not in rel:
                lines = step_literals(path, pattern)
                counted[rel] = len(lines)
                if len(lines) != STEP_ALLOWED.get(rel, (0, ""))[0]:
                    found += [f"{rel}:{line}" for line in lines] or [f"{rel}: none left"]
    assert not found, (f"the default step {step!r} written as a number in the tests or benchmarks, or "
                       "STEP_ALLOWED's count out of date (read the step from the declaration, or count the "
                       "literal in STEP_ALLOWED with the reason it means something else):\n" + "\n".join(found))
    assert set(STEP_ALLOWED) <= set(counted), set(STEP_ALLOWED) - set(counted)


@pytest.mark.parametrize("text,value,matches", [
    ("J = 0.246", 0.246, True), ("x = 4.7f64", 4.7, True), ("2.4.7.4", 4.7, False), ("86.4e-3", 86.4, False),
    ("kp: 5682.0,", 5682.0, True), ("ki = 1.662e5", 166200.0, True), ("0.1108", 0.11, False),
    ("bottom=0.11", 0.11, False), ("(0.11, 1)", 0.11, True),
])
def test_the_number_pattern(text, value, matches):
    assert bool(number_pattern(value).search(text)) == matches


@pytest.mark.parametrize("text,matches", [
    ('CASE2 = {"T_c": 2.0, "T_s": 2.0}', True), ("case 2: LuGreParams { coulomb: 2.0 * p.coulomb, ..p }", True),
    ("friction doubled (case 2): dict(T_c=2 * T_c)", True), ("assert a <= 2.0 * b  # case 1", False),
    ('("sigma0 x2", LuGreParams { stiffness: 3.0 * d.stiffness, ..d })', False),
])
def test_the_factor_patterns(text, matches):
    assert any(p.search(text) for _, p in factor_patterns()) == matches


def test_comments_are_not_literals(tmp_path):
    rust = tmp_path / "a.rs"
    rust.write_text('let x = 1; // J = 0.246\nlet s = "a // b";\n')
    assert sampled_out(rust) == ["let x = 1; ", 'let s = "a // b";']
