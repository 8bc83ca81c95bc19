"""The documentation holds: its links resolve, its commands parse, its layers and file map match.

The README and docs/*.md are checked against the code they describe: the import-linter
layers contract in pyproject.toml, the modules under src/, the command-line parser and
the files ``terratrac reproduce`` writes.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import tomllib
from pathlib import Path

import pytest

from docs_helpers import (
    DOC_FILES,
    DOCS,
    README,
    ROOT,
    anchors,
    commands,
    github_anchor,
    prose,
    relative,
    relative_links,
)
from terratrac.cli import COMMANDS, build_parser
from terratrac.reproduce.learned_soil import FOLDER as LEARNED_SOIL_DIR
from terratrac.reproduce.report import FIGURE_NAMES, REPORT_FILE, TABLE_FILES
from terratrac.reproduce.terrain_maps import DEM_FILE, MAP_SOILS, MAPS_DIR

CONVENTIONS_PATH = DOCS / "conventions.md"
CONVENTIONS = CONVENTIONS_PATH.read_text(encoding="utf-8")
MODULES = sorted(p.relative_to(ROOT).as_posix() for p in (ROOT / "src" / "terratrac").rglob("*.py"))
LINKS = [(path, target) for path in DOC_FILES for target in relative_links(path)]
DOC_COMMANDS = [(path, argv) for path in DOC_FILES for argv in commands(path)]


def _section(text: str, heading: str) -> str:
    """The text of a Markdown section, from its heading to the next one of its level."""
    start = text.index(f"\n{heading}\n")
    level = heading.split(" ", maxsplit=1)[0]
    end = text.find(f"\n{level} ", start + len(heading) + 2)
    return text[start : end if end >= 0 else len(text)]


def _table_rows(section: str) -> list[list[str]]:
    """The body rows of the Markdown tables of a section, as lists of cell texts."""
    rows: list[list[str]] = []
    for line in section.splitlines():
        if not line.startswith("|"):
            continue
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if all(re.fullmatch(r":?-+:?", c) for c in cells):
            rows.pop()  # the header above the separator
        else:
            rows.append(cells)
    return rows


def _contract_layers() -> list[list[str]]:
    """The layers contract of pyproject.toml, top first: each line's modules in order."""
    config = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    contracts = config["tool"]["importlinter"]["contracts"]
    (layers,) = [c for c in contracts if c["type"] == "layers"]
    return [[m.strip() for m in line.split(":")] for line in layers["layers"]]


def _documented_layers() -> list[tuple[str, list[str]]]:
    """The table of docs/conventions.md's "Layers": (layer, its modules), top first."""
    rows = _table_rows(_section(CONVENTIONS, "## Layers"))
    return [(row[0], re.findall(r"`([\w.]+)`", row[1])) for row in rows]


# -- the file map ------------------------------------------------------------------------
@pytest.mark.parametrize("module", MODULES)
def test_file_map_lists_every_module(module: str) -> None:
    assert f"`{module}`" in CONVENTIONS, f"add {module} to the file map of docs/conventions.md"


def test_file_map_lists_no_module_that_is_gone() -> None:
    listed = {
        line.split("`")[1]
        for line in CONVENTIONS.splitlines()
        if line.startswith("| ")
        and "`src/terratrac/" in line
        and line.split("`")[1].endswith(".py")
    }
    assert listed <= set(MODULES), sorted(listed - set(MODULES))


def test_file_map_gives_each_module_the_layer_of_the_contract() -> None:
    # The file map's layer is the number of the module's line in "Layers" (4 for 4a-4d),
    # or "-" for a module on no line (the root package).
    layer_of = {m: layer for layer, modules in _documented_layers() for m in modules}
    wrong = []
    for row in _table_rows(_section(CONVENTIONS, "## File map")):
        path = row[1].strip("`")
        if not (path.startswith("src/terratrac/") and path.endswith(".py")):
            continue
        dotted = path.removeprefix("src/").removesuffix(".py").removesuffix("/__init__")
        dotted = dotted.replace("/", ".")
        owners = [m for m in layer_of if dotted == m or dotted.startswith(f"{m}.")]
        expected = layer_of[owners[0]].rstrip("abcd") if owners else "-"
        if row[0] != expected:
            wrong.append(f"{path}: {row[0]}, its layer is {expected}")
    assert not wrong, wrong


# -- the layers --------------------------------------------------------------------------
def test_layers_table_lists_the_contracts_modules_in_its_order() -> None:
    documented = [modules for _, modules in _documented_layers()]
    assert documented == _contract_layers(), (
        "docs/conventions.md's Layers and pyproject.toml's layers contract differ"
    )


def test_layers_table_numbers_the_layers_downwards_to_0() -> None:
    labels = [label for label, _ in _documented_layers()]
    numbers = [int(label.rstrip("abcd")) for label in labels]
    assert numbers == sorted(numbers, reverse=True)
    assert numbers[-1] == 0
    assert len(set(labels)) == len(labels), labels


def test_readme_describes_the_layers_only_by_a_link() -> None:
    text = README.read_text(encoding="utf-8")
    assert "docs/conventions.md#layers" in text
    assert not re.search(r"\b(four|4) layers\b", text, flags=re.I)


# -- links and anchors -------------------------------------------------------------------
def test_docs_have_relative_links() -> None:
    assert len(LINKS) > len(DOC_FILES), "the README and docs/ link to each other"


@pytest.mark.parametrize(("path", "target"), LINKS, ids=[f"{relative(p)}->{t}" for p, t in LINKS])
def test_relative_link_resolves_to_a_file_and_anchor(path: Path, target: str) -> None:
    file_part, _, anchor = target.partition("#")
    linked = (path.parent / file_part).resolve() if file_part else path
    assert linked.is_relative_to(ROOT), f"{target} leaves the repository"
    assert linked.exists(), f"{relative(path)}: {target}: no such file"
    if anchor:
        assert linked.suffix == ".md", f"{target}: an anchor into a file that is not Markdown"
        assert anchor in anchors(linked), f"{relative(path)}: {target}: no such heading"


def test_github_anchor_drops_code_marks_and_punctuation() -> None:
    assert github_anchor("Mobility maps: `terratrac map`") == "mobility-maps-terratrac-map"
    assert github_anchor("The live estimator: `terratrac node`") == (
        "the-live-estimator-terratrac-node"
    )


def test_every_page_of_docs_is_linked_from_the_readme() -> None:
    linked = {t.partition("#")[0] for t in relative_links(README)}
    pages = {relative(p) for p in DOCS.glob("*.md")}
    assert pages <= linked, sorted(pages - linked)


# -- commands ----------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("path", "argv"),
    DOC_COMMANDS,
    ids=[f"{relative(p)}:{' '.join(a[:2])}" for p, a in DOC_COMMANDS],
)
def test_documented_command_parses(path: Path, argv: list[str]) -> None:
    parser = build_parser(argv[1])
    try:
        args = parser.parse_args(argv[1:])
    except SystemExit as exc:  # argparse's bad input
        pytest.fail(f"{relative(path)}: {' '.join(argv)} does not parse (exit {exc.code})")
    assert args.command == argv[1]


def test_readme_shows_every_command() -> None:
    shown = {argv[1] for argv in commands(README)}
    every = {command.NAME for command in COMMANDS}
    assert shown == every, sorted(every ^ shown)


# -- what the pages say ------------------------------------------------------------------
def test_reproduce_page_lists_every_file_reproduce_writes() -> None:
    text = (DOCS / "reproduce.md").read_text(encoding="utf-8")
    written = {
        *TABLE_FILES,
        *FIGURE_NAMES,
        REPORT_FILE,
        f"{MAPS_DIR}/{DEM_FILE}",
        *(f"{MAPS_DIR}/{soil}/" for soil in MAP_SOILS),
        f"{LEARNED_SOIL_DIR}/",
    }
    listed = {
        name
        for row in _table_rows(_section(text, "## The files"))
        for name in re.findall(r"`([^`]+)`", row[0])
    }
    assert listed == written, (sorted(written - listed), sorted(listed - written))


@pytest.mark.parametrize("path", DOC_FILES, ids=relative)
def test_page_names_no_work_item_numbers(path: Path) -> None:
    found = re.findall(r"\bissues? \d+|(?<![\w&])#\d+\b", prose(path), flags=re.I)
    assert not found, f"{relative(path)}: say what is measured, not {found}"


def test_no_tracked_file_mentions_the_missing_design_notes() -> None:
    # The design notes are not in the repository: pointing to them points nowhere.
    git = shutil.which("git")
    if git is None or not (ROOT / ".git").exists():
        pytest.skip("not a git checkout")
    tracked = subprocess.run(
        [git, "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True
    ).stdout.split(b"\0")
    name = b"DESIGN" + b".md"
    mentions = []
    for file in filter(None, tracked):
        path = ROOT / file.decode()
        if not path.is_file():  # deleted in the work tree, not yet committed
            continue
        content = path.read_bytes()
        if b"\0" not in content and name in content:
            mentions.append(file.decode())
    assert not mentions, mentions
