"""The layering: library modules never import the harness or the plugins (checked on the import graph)."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1] / "racebench"
UPPER = ("racebench.harness", "racebench.plugins")


def imports_of(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
            names |= {f"{node.module}.{a.name}" for a in node.names}
    return names


def test_library_modules_do_not_import_the_harness_or_plugins():
    library = [p for p in ROOT.rglob("*.py") if p.relative_to(ROOT).parts[0] not in ("harness", "plugins")]
    assert len(library) > 30
    bad = {str(p.relative_to(ROOT)): sorted(n for n in imports_of(p) if n.startswith(UPPER)) for p in library}
    assert {k: v for k, v in bad.items() if v} == {}


def test_plugins_do_not_import_other_plugins():
    """A plugin may use modules of its own folder (telemetry/builtin.py its readers), no others."""
    plugins = list((ROOT / "plugins").rglob("*.py"))
    bad = {}
    for p in plugins:
        own = "racebench." + ".".join(p.relative_to(ROOT).parent.parts)
        others = sorted(n for n in imports_of(p) if n.startswith("racebench.plugins") and not n.startswith(own))
        if others:
            bad[str(p.relative_to(ROOT))] = others
    assert bad == {}
