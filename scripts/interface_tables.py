"""Write the variable tables of docs/interface.md from the committed FMI 2.0 model descriptions.

    .venv/bin/python scripts/interface_tables.py          # rewrite the tables in docs/interface.md
    .venv/bin/python scripts/interface_tables.py --check  # exit 1 if they are not current

modelDescription/<FMU>.xml is rendered by build.rs from the variable declaration, so it is the one
source of names, causalities, units, start values and descriptions; the document only quotes it.
Each table sits between two marker comments,

    <!-- BEGIN GENERATED interface_tables.py: LuGreBallScrew -->
    ...
    <!-- END GENERATED interface_tables.py: LuGreBallScrew -->

and everything outside the markers is hand-written prose that this script leaves as it is.
"""
from __future__ import annotations

import argparse
import re
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "interface.md"
XML_DIR = ROOT / "modelDescription"
MODELS = ("LuGreBallScrew", "FrictionController")
COLUMNS = ("name", "causality", "variability", "type", "unit", "start", "description")
TYPES = ("Real", "Integer", "Boolean", "String", "Enumeration")

BEGIN = "<!-- BEGIN GENERATED interface_tables.py: {model} -->"
END = "<!-- END GENERATED interface_tables.py: {model} -->"


def _cell(text: str) -> str:
    # A description with a `|` would split the Markdown row; newlines would end it.
    return " ".join(text.split()).replace("|", "\\|")


def variables(xml_path: Path) -> list[dict[str, str]]:
    """The ScalarVariables of an FMI 2.0 modelDescription.xml, in document order, with the FMI 2.0
    defaults filled in where an attribute is absent (causality local, variability continuous)."""
    root = ET.parse(xml_path).getroot()
    if root.get("fmiVersion") != "2.0":
        raise ValueError(f"{xml_path}: fmiVersion is {root.get('fmiVersion')!r}, this script reads FMI 2.0")
    model_variables = root.find("ModelVariables")
    if model_variables is None:
        raise ValueError(f"{xml_path}: no ModelVariables element")
    rows = []
    for sv in model_variables.findall("ScalarVariable"):
        typed = next((child for child in sv if child.tag in TYPES), None)
        if typed is None:
            raise ValueError(f"{xml_path}: variable {sv.get('name')!r} has no type element")
        rows.append({
            "name": sv.get("name", ""),
            "causality": sv.get("causality", "local"),
            "variability": sv.get("variability", "continuous"),
            "type": typed.tag,
            "unit": typed.get("unit", ""),
            "start": typed.get("start", ""),
            "description": sv.get("description", ""),
        })
    return rows


def table(rows: list[dict[str, str]]) -> str:
    lines = ["| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    for row in rows:
        lines.append("| " + " | ".join(_cell(row[c]) for c in COLUMNS) + " |")
    return "\n".join(lines)


def render(doc: str, xml_dir: Path = XML_DIR) -> str:
    """`doc` with every generated block replaced by the table of its model's XML."""
    for model in MODELS:
        begin, end = BEGIN.format(model=model), END.format(model=model)
        pattern = re.compile(re.escape(begin) + r"\n.*?" + re.escape(end), re.DOTALL)
        matches = pattern.findall(doc)
        if len(matches) != 1:
            raise ValueError(f"docs/interface.md: expected one block '{begin}' ... '{end}', found {len(matches)}")
        block = f"{begin}\n{table(variables(xml_dir / f'{model}.xml'))}\n{end}"
        doc = pattern.sub(lambda _m: block, doc)
    return doc


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="exit 1 if docs/interface.md is not current")
    args = parser.parse_args(argv)
    current = DOC.read_text(encoding="utf-8")
    fresh = render(current)
    if args.check:
        if fresh != current:
            print("docs/interface.md: the variable tables differ from modelDescription/*.xml; "
                  "run .venv/bin/python scripts/interface_tables.py", file=sys.stderr)
            return 1
        return 0
    if fresh != current:
        DOC.write_text(fresh, encoding="utf-8")
        print("docs/interface.md: tables rewritten")
    return 0


if __name__ == "__main__":
    sys.exit(main())
