"""The package's structure, as issue 12 states it: data flows one way, no import circles (lazy
imports included, so none can hide one), no module imports another's underscore names, and
only the GPU layer (``gpu/``, ``passes/``) imports wgpu."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[2] / "marschner_wgpu"
#: Folders that may import wgpu: the device layer and the render passes.
GPU_LAYER = ("gpu", "passes")


def _module_name(path: Path) -> str:
    rel = path.relative_to(PKG.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


MODULES = {_module_name(p): p for p in sorted(PKG.rglob("*.py"))}


def _imports(path: Path) -> list[tuple[str, list[str], int]]:
    """(imported module, names, line) of every import in ``path``, at any depth."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    out = []
    this = _module_name(path)
    pkg = this if path.name == "__init__.py" else this.rpartition(".")[0]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(a.name, [], node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            mod = node.module or ""
            if node.level:
                base = pkg.split(".")
                base = base[:len(base) - (node.level - 1)]
                mod = ".".join([*base, mod] if mod else base)
            out.append((mod, [a.name for a in node.names], node.lineno))
    return out


def _internal_targets(mod: str, names: list[str]) -> list[str]:
    """Package modules an import statement depends on: ``from pkg import sub`` depends on
    ``pkg.sub`` (the package ``__init__`` runs first for every import, which is no edge of
    its own); ``from pkg import name`` on ``pkg`` itself when ``name`` is not a submodule."""
    subs = [f"{mod}.{n}" for n in names if f"{mod}.{n}" in MODULES]
    attrs = [n for n in names if f"{mod}.{n}" not in MODULES]
    return subs + ([mod] if mod in MODULES and (attrs or not names) else [])


def _graph() -> dict[str, set[str]]:
    graph: dict[str, set[str]] = {m: set() for m in MODULES}
    for m, path in MODULES.items():
        for mod, names, _ in _imports(path):
            for t in _internal_targets(mod, names):
                if t != m:
                    graph[m].add(t)
    return graph


def test_no_import_circle():
    graph = _graph()
    # The alias module replaces itself by model.reference; a package __init__ re-exporting
    # its own submodules is a parent → child edge, which is not a circle in Python's sense
    # unless the child imports the parent back: those edges are kept.
    colour: dict[str, int] = {}
    stack: list[str] = []
    cycles: list[list[str]] = []

    def visit(m: str) -> None:
        colour[m] = 1
        stack.append(m)
        for t in sorted(graph[m]):
            if colour.get(t) == 1:
                cycles.append(stack[stack.index(t):] + [t])
            elif t not in colour:
                visit(t)
        stack.pop()
        colour[m] = 2

    for m in sorted(graph):
        if m not in colour:
            visit(m)
    # A child importing its own package's __init__ (e.g. plan.drawn → plan) is fine while the
    # __init__ does not import that child back; anything else is a circle.
    assert not cycles, "import circles:\n" + "\n".join(" → ".join(c) for c in cycles)


def test_no_module_imports_another_modules_underscore_names():
    bad = []
    for path in MODULES.values():
        for mod, names, line in _imports(path):
            if not mod.startswith("marschner_wgpu"):
                continue
            private = [n for n in names if n.startswith("_") and n not in ("__all__",
                                                                          "__version__")]
            if any(part.startswith("_") and part not in ("__init__",)
                   for part in mod.split(".")):
                private.append(mod)
            if private:
                bad.append(f"{path.relative_to(PKG.parent)}:{line}: {mod} {private}")
    assert not bad, "\n".join(bad)


def _module_aliases(path: Path) -> dict[str, str]:
    """Local names bound to package modules by the imports of ``path``."""
    out = {}
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and \
                node.module.startswith("marschner_wgpu"):
            for a in node.names:
                if f"{node.module}.{a.name}" in MODULES:
                    out[a.asname or a.name] = f"{node.module}.{a.name}"
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name in MODULES and a.asname:
                    out[a.asname] = a.name
    return out


def test_no_module_reads_another_modules_underscore_attributes():
    bad = []
    for path in MODULES.values():
        aliases = _module_aliases(path)
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and \
                    node.value.id in aliases and node.attr.startswith("_") and \
                    not node.attr.startswith("__"):
                bad.append(f"{path.relative_to(PKG.parent)}:{node.lineno}: "
                           f"{aliases[node.value.id]}.{node.attr}")
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("module", sorted(MODULES))
def test_only_the_gpu_layer_imports_wgpu(module):
    layer = module.split(".")[1] if "." in module else ""
    uses = [line for mod, _, line in _imports(MODULES[module])
            if mod == "wgpu" or mod.startswith("wgpu.")]
    if layer in GPU_LAYER:
        return
    assert not uses, (f"{module} imports wgpu (lines {uses}): only {GPU_LAYER} may; go "
                      "through marschner_wgpu.gpu")


def test_top_level_holds_only_the_foundation():
    """Everything but the foundation (errors, optional extras, shared vocabulary, file
    output, the documented ``reference`` alias) lives in a subpackage that says what it
    holds."""
    files = sorted(p.name for p in PKG.glob("*.py"))
    allowed = {"__init__.py", "__main__.py", "errors.py", "extras.py", "files.py",
               "reference.py", "vocabulary.py"}
    assert set(files) <= allowed, sorted(set(files) - allowed)
    folders = sorted(p.name for p in PKG.iterdir() if p.is_dir() and p.name != "__pycache__")
    assert folders == ["assets", "bake", "bench", "cache", "cli", "gpu", "hair", "lut", "model",
                       "passes", "pathtrace", "plan", "render", "scene", "testing",
                       "wgsl"], folders


def test_tests_mirror_the_package_and_share_helpers_through_support_only():
    tests = PKG.parent / "tests"
    folders = {p.parent.name for p in tests.rglob("test_*.py")}
    subpackages = {p.name for p in PKG.iterdir() if (p / "__init__.py").is_file()}
    assert folders <= subpackages | {"package"}, sorted(folders - subpackages)
    bad = []
    for path in tests.rglob("*.py"):
        for mod, _, line in _imports(path):
            if mod.split(".")[0].startswith("test_"):
                bad.append(f"{path.relative_to(tests)}:{line} imports {mod}")
    assert not bad, "\n".join(bad)
