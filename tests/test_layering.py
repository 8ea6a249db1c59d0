"""The module layering of docs/ARCHITECTURE.md holds: every module imports only from layers below its own."""

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "lcsac"


def documented_layers() -> dict[str, int]:
    """module -> layer, from the table in docs/ARCHITECTURE.md."""
    text = (ROOT / "docs" / "ARCHITECTURE.md").read_text()
    layers = {}
    for number, modules in re.findall(r"^\| (\d+) \| (.+) \|$", text, flags=re.M):
        for name in re.findall(r"`([a-z_]+)`", modules):
            layers[name] = int(number)
    return layers


def lcsac_imports(path: Path) -> set[str]:
    """The top-level lcsac modules a file imports (`from lcsac.x import`, `from lcsac import x`)."""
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


def test_every_module_is_in_the_documented_layers():
    modules = {p.stem for p in PACKAGE.glob("*.py") if p.stem != "__init__"} | {"envs"}
    assert modules == set(documented_layers())


def test_modules_import_only_from_lower_layers():
    layers = documented_layers()
    wrong = []
    for path in [*PACKAGE.glob("*.py"), *(PACKAGE / "envs").glob("*.py")]:
        if path.name == "__init__.py" and path.parent == PACKAGE:
            continue  # the package re-exports the public API
        module = "envs" if path.parent.name == "envs" else path.stem
        for imported in lcsac_imports(path) - {module, "__version__", "Trainer", "Config"}:
            if imported not in layers or layers[imported] >= layers[module]:
                wrong.append(f"{module} (layer {layers[module]}) imports {imported} "
                             f"(layer {layers.get(imported)})")
    assert not wrong, wrong
