"""The documentation is current: docs/interface.md's variable tables match modelDescription/*.xml,
the README stays short and opens with the two commands, its fmpy example runs, its results table
is what the FMUs give, and every relative link in README.md and docs/*.md resolves."""
from __future__ import annotations

import importlib.util
import re
import shutil
import subprocess
import sys
from decimal import Decimal
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
DOCS = sorted((ROOT / "docs").glob("*.md"))
README_MAX_LINES = 250
COMMANDS = ["bash scripts/main.sh", "bash scripts/test.sh"]


def _load_interface_tables():
    spec = importlib.util.spec_from_file_location("interface_tables", ROOT / "scripts" / "interface_tables.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


IT = _load_interface_tables()


# ------------------------------------------------------------------ docs/interface.md from the XML
def test_interface_tables_are_current():
    current = IT.DOC.read_text(encoding="utf-8")
    assert IT.render(current) == current, (
        "docs/interface.md's variable tables differ from modelDescription/*.xml: "
        "run .venv/bin/python scripts/interface_tables.py")


def test_interface_tables_hold_every_variable_of_the_xml():
    # Independent of the renderer's table code: every ScalarVariable name of each XML appears
    # as the first cell of exactly one row inside its model's generated block.
    doc = IT.DOC.read_text(encoding="utf-8")
    for model in IT.MODELS:
        block = doc.split(IT.BEGIN.format(model=model))[1].split(IT.END.format(model=model))[0]
        rows = [line for line in block.splitlines() if line.startswith("|")][2:]   # after header, rule
        names = [row.split("|")[1].strip() for row in rows]
        xml = (IT.XML_DIR / f"{model}.xml").read_text(encoding="utf-8")
        assert names == re.findall(r'<ScalarVariable name="([^"]+)"', xml), model


def test_interface_tables_notice_a_changed_description(tmp_path):
    # The check can fail: a description changed in a copy of the XML changes the rendered text.
    for model in IT.MODELS:
        shutil.copy(IT.XML_DIR / f"{model}.xml", tmp_path / f"{model}.xml")
    xml = tmp_path / "FrictionController.xml"
    text = xml.read_text(encoding="utf-8")
    assert 'description="Measured position"' in text
    xml.write_text(text.replace('description="Measured position"', 'description="Measured position | x"'),
                   encoding="utf-8")
    current = IT.DOC.read_text(encoding="utf-8")
    fresh = IT.render(current, tmp_path)
    assert fresh != current
    assert "| q | input | continuous | Real | rad | 0.0 | Measured position \\| x |" in fresh


def test_interface_tables_refuse_a_document_without_markers():
    with pytest.raises(ValueError, match="LuGreBallScrew"):
        IT.render("# no markers here\n")


def test_interface_md_keeps_the_contract_versions():
    doc = IT.DOC.read_text(encoding="utf-8")
    for version in ("**v1**", "**v2**", "**v3**"):
        assert version in doc
    assert re.search(r"\*\*v3\*\* adds the controller parameter `input_timing`", doc)


# ------------------------------------------------------------------ README
def _fenced_blocks(text: str) -> list[tuple[str, list[str]]]:
    """(info string, lines) of every fenced code block, in order."""
    blocks, current, info = [], None, ""
    for line in text.splitlines():
        if line.startswith("```"):
            if current is None:
                current, info = [], line[3:].strip()
            else:
                blocks.append((info, current))
                current = None
        elif current is not None:
            current.append(line)
    assert current is None, "an unclosed fenced block"
    return blocks


def test_readme_is_at_most_250_lines():
    n = len(README.read_text(encoding="utf-8").splitlines())
    assert n <= README_MAX_LINES, f"README.md has {n} lines; move detail to docs/"


def test_readme_first_fenced_block_is_the_two_commands():
    info, lines = _fenced_blocks(README.read_text(encoding="utf-8"))[0]
    assert lines == COMMANDS, lines


def _results_table() -> list[dict]:
    """The rows of the README's results table, cells as printed."""
    text = README.read_text(encoding="utf-8")
    section = text.split("## Results of the paper's study", 1)[1].split("\n## ", 1)[0]
    rows = [line for line in section.splitlines() if line.startswith("|")]
    header = [c.strip() for c in rows[0].strip("|").split("|")]
    out = [dict(zip(header, (c.strip() for c in row.strip("|").split("|")))) for row in rows[2:]]
    assert len(out) == 6, out
    return out


def _agrees(value: float, printed: str) -> bool:
    # Within one unit of the last printed digit (the table rounds to 2-3 significant digits).
    unit = Decimal(10) ** Decimal(printed).as_tuple().exponent
    return abs(Decimal(repr(value)) - Decimal(printed)) <= unit


def test_readme_results_table_is_what_the_fmus_give(fmu_loader):
    fmu_loader("LuGreBallScrew"), fmu_loader("FrictionController")   # a clear failure if not built
    from cosim import closed_loop, run_metrics
    from cosim.fmu import DEFAULT_STEP
    modes = {"SMC": 0, "SOB": 1, "SOB+RFNR": 2}
    columns = {"RMS e": "rms_e", "peak e": "peak_e", "RMS e, 20-40 s": "rms_e_last",
               "peak e, 20-40 s": "peak_e_last", "RMS(z - z_hat)/RMS(z)": "rms_z_err_rel",
               "max du after 1 s": "peak_du_after_1s"}
    wrong = []
    for row in _results_table():
        metrics = run_metrics(closed_loop(stop=40.0, step=DEFAULT_STEP, mode=modes[row["mode"]], case=int(row["case"])))
        for column, key in columns.items():
            if not _agrees(metrics[key], row[column]):
                wrong.append(f"case {row['case']} {row['mode']} {column}: README {row[column]}, run {metrics[key]:.4g}")
    assert not wrong, "\n".join(wrong)


def test_readme_fmpy_example_runs(fmu_loader):
    fmu_loader("LuGreBallScrew"), fmu_loader("FrictionController")
    python = [lines for info, lines in _fenced_blocks(README.read_text(encoding="utf-8")) if info == "python"]
    assert python, "README.md has no python example"
    done = subprocess.run([sys.executable, "-c", "\n".join(python[0])], cwd=ROOT, capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "Warning" not in done.stdout + done.stderr, done.stdout + done.stderr
    # It prints the case-2 SOB+RFNR peak error of the second period: the table's figure.
    peak = float(re.search(r"peak \|e\| over 20-40 s: (\S+) rad", done.stdout).group(1))
    row = next(r for r in _results_table() if r["case"] == "2" and r["mode"] == "SOB+RFNR")
    assert _agrees(peak, row["peak e, 20-40 s"]), (peak, row)


# ------------------------------------------------------------------ links
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")


def _prose(text: str) -> str:
    """The text without fenced blocks and inline code, where brackets are not links."""
    text = re.sub(r"^```.*?^```", "", text, flags=re.DOTALL | re.MULTILINE)
    return re.sub(r"`[^`\n]*`", "", text)


def _anchors(path: Path) -> set[str]:
    """GitHub's heading anchors of a Markdown file: lower case, punctuation dropped, spaces to
    hyphens, repeats numbered."""
    seen: dict[str, int] = {}
    out = set()
    for line in _prose_keep_headings(path.read_text(encoding="utf-8")):
        slug = re.sub(r"[^\w\- ]", "", line.lower()).replace(" ", "-")
        n = seen.get(slug, 0)
        out.add(slug if n == 0 else f"{slug}-{n}")
        seen[slug] = n + 1
    return out


def _prose_keep_headings(text: str) -> list[str]:
    text = re.sub(r"^```.*?^```", "", text, flags=re.DOTALL | re.MULTILINE)
    return [m.group(1).replace("`", "").strip() for m in re.finditer(r"^#{1,6}\s+(.*)$", text, re.MULTILINE)]


def _links(path: Path) -> list[str]:
    return [m.group(1) for m in LINK.finditer(_prose(path.read_text(encoding="utf-8")))]


@pytest.mark.parametrize("page", [README, *DOCS], ids=lambda p: str(p.relative_to(ROOT)))
def test_relative_links_resolve(page):
    broken = []
    for target in _links(page):
        if re.match(r"^[a-z][a-z0-9+.-]*:", target):   # http:, https:, mailto:
            continue
        file, _, anchor = target.partition("#")
        resolved = (page.parent / file).resolve() if file else page
        if not resolved.exists():
            broken.append(f"{target}: no {resolved.relative_to(ROOT) if resolved.is_relative_to(ROOT) else resolved}")
        elif anchor and resolved.suffix == ".md" and anchor not in _anchors(resolved):
            broken.append(f"{target}: no heading #{anchor} in {resolved.relative_to(ROOT)}")
    assert not broken, "\n".join(broken)


def test_the_link_check_sees_links_and_anchors(tmp_path):
    # The checker itself: a link inside inline code is not one, a heading's anchor is found.
    page = tmp_path / "p.md"
    page.write_text("# A `code` heading: one (two)\n[x](q.md) `[y](z.md)`\n```\n[w](v.md)\n```\n")
    assert _links(page) == ["q.md"]
    assert _anchors(page) == {"a-code-heading-one-two"}


def test_docs_index_lists_every_page():
    listed = {Path(t).name for t in _links(ROOT / "docs" / "README.md") if t.endswith(".md")}
    missing = sorted(p.name for p in DOCS if p.name != "README.md" and p.name not in listed)
    assert not missing, f"docs/README.md does not list {missing}"
