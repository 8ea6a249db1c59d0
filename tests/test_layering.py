"""The package layering of docs/ARCHITECTURE.md holds: every module imports only from its own subpackage
or from subpackages in layers below it."""

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "lcsac"


def documented_layers() -> dict[str, int]:
    """top-level part (subpackage or module) -> layer, from the table in docs/ARCHITECTURE.md."""
    text = (ROOT / "docs" / "ARCHITECTURE.md").read_text()
    layers = {}
    for number, parts in re.findall(r"^\| (\d+) \| (.+) \|$", text, flags=re.M):
        for name in re.findall(r"`([a-z_]+)/?`", parts):
            layers[name] = int(number)
    return layers


def part_of(path: Path) -> str:
    rel = path.relative_to(PACKAGE)
    return rel.parts[0] if len(rel.parts) > 1 else rel.stem


def lcsac_imports(path: Path) -> set[str]:
    """The top-level lcsac parts a file imports (`from lcsac.x... import`, `from lcsac import x`)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            parts = node.module.split(".")
            if parts[0] != "lcsac":
                continue
            if len(parts) > 1:
                found.add(parts[1])
            else:
                found.update(alias.name for alias in node.names)
    return found


def library_files() -> list[Path]:
    return [p for p in PACKAGE.rglob("*.py") if p != PACKAGE / "__init__.py"]


def test_every_part_is_in_the_documented_layers():
    assert {part_of(p) for p in library_files()} == set(documented_layers())


def test_parts_import_only_from_their_own_or_lower_layers():
    layers, wrong = documented_layers(), []
    for path in library_files():
        part = part_of(path)
        for imported in lcsac_imports(path) - {part, "__version__"}:
            if imported not in layers or layers[imported] >= layers[part]:
                wrong.append(f"{path.relative_to(PACKAGE)} (layer {layers[part]}) imports {imported} "
                             f"(layer {layers.get(imported)})")
    assert not wrong, wrong
