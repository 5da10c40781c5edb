"""The package's shape: module-level imports form no cycle, every import (inside functions too)
points down the layer order, and loading a policy needs no physics engine or training library."""

import ast
import subprocess
import sys
from pathlib import Path

import footfall

ROOT = Path(footfall.__file__).parent


def _module_name(path: Path) -> str:
    parts = path.relative_to(ROOT.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path, name: str, known: set[str]) -> set[str]:
    """footfall modules imported at module level (not inside functions or TYPE_CHECKING blocks)."""
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    out = set()
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(package.split(".")[: len(package.split(".")) - node.level + 1] + ([base] if base else []))
            targets = [base] + [f"{base}.{a.name}" for a in node.names]
        else:
            continue
        out |= {t for t in targets if t in known}
    return out


# Packages from the bottom up: a module imports only from its own layer or the layers below.
LAYERS = (
    {"errors", "machine", "validation", "io", "geometry", "cli_config"},
    {"robot", "terrain", "policies"},
    {"sim", "planners"},
    {"controller"},
    {"task", "evaluation"},
    {"training"},
    {"experiments", "viewer"},
    {"commands"},
    {"cli"},
)


def _layer(module: str) -> int:
    package = module.split(".")[1] if "." in module else "footfall"
    return next((k for k, layer in enumerate(LAYERS) if package in layer), len(LAYERS))


def test_every_import_points_down_the_layer_order():
    """Imports inside functions count: a deferred import is still a dependency."""
    paths = {_module_name(p): p for p in ROOT.rglob("*.py")}
    assert all(_layer(name) < len(LAYERS) for name in paths if name != "footfall"), "a package without a layer"
    upward = []
    for name, path in paths.items():
        for node in ast.walk(ast.parse(path.read_text())):
            targets = ([a.name for a in node.names] if isinstance(node, ast.Import)
                       else [node.module] if isinstance(node, ast.ImportFrom) and node.module and not node.level
                       else [])
            upward += [f"{name} -> {t}" for t in targets
                       if t.startswith("footfall.") and name != "footfall" and _layer(t) > _layer(name)]
    assert upward == []


def test_module_imports_form_no_cycle():
    paths = {_module_name(p): p for p in ROOT.rglob("*.py")}
    graph = {name: _imports(path, name, set(paths)) - {name} for name, path in paths.items()}
    state: dict[str, int] = {}

    def visit(node, trail):
        state[node] = 1
        for nxt in graph[node]:
            if state.get(nxt) == 1:
                raise AssertionError("import cycle: " + " -> ".join(trail[trail.index(nxt):] + [nxt]))
            if nxt not in state:
                visit(nxt, trail + [nxt])
        state[node] = 2

    for name in graph:
        if name not in state:
            visit(name, [name])


def test_loading_a_policy_imports_no_simulator_and_no_training_code():
    """(rsl_rl itself brings TensorBoard in with its MLP model; our training code stays out.)"""
    code = ("import sys; from footfall.controller.policy import load_policy; from footfall.policies import resolve; "
            "load_policy(resolve('ls')); "
            "print(sorted(m for m in ('mujoco', 'mjbatch', 'pybullet', 'footfall.training.train', 'footfall.task.env') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == "[]"
