"""No module imports a higher layer, and no modules import each other in a circle.

The layer order is defined here, once (docs/architecture.md shows it). A module belongs
to the layer with the longest matching prefix; it may import its own layer and any layer
listed before it, and the package root (which every import loads anyway). Imports inside
functions count too: a lazy import is still a dependency.
"""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "dftseq"

#: lowest first: (layer, module prefixes)
LAYERS: list[tuple[str, tuple[str, ...]]] = [
    # data: the bundled files, stdlib only; worlds: the namespace of the abstract world
    ("base", ("dftseq.errors", "dftseq.data", "dftseq.worlds")),
    ("stats", ("dftseq.analysis.stats",)),  # statistics: numpy/scipy only, shared by sweeps
    ("spec", ("dftseq.spec",)),
    # kernel primitives shared by learner and world kernels: random streams, indices
    ("rng", ("dftseq.learn.rng", "dftseq.learn.index")),
    ("worlds.abstract", ("dftseq.worlds.abstract",)),
    ("learn", ("dftseq.learn",)),
    ("dft", ("dftseq.dft",)),
    ("behavior", ("dftseq.behavior",)),
    ("record", ("dftseq.record",)),  # storage only; the physics world reads runs back
    ("bullet", ("dftseq.bullet",)),  # the physics world: robot, scene, task, EB controllers
    ("build", ("dftseq.build",)),
    ("adapters", ("dftseq.worlds.abstract.gym_env",)),  # Gymnasium: builds from a spec
    ("run", ("dftseq.run",)),
    ("sweep", ("dftseq.sweep",)),
    ("analysis", ("dftseq.analysis",)),
    ("study", ("dftseq.study",)),  # studies beyond the paper: batches of sweeps + analysis
    ("demo", ("dftseq.bullet.replay",)),  # GIFs + timeline of a run: uses analysis
    ("cli", ("dftseq.cli", "dftseq.sweep.cli")),
    # the package root's facade (open_run, train, compare), -m
    ("api", ("dftseq", "dftseq.__main__", "dftseq.api")),
]
RANK = {name: i for i, (name, _) in enumerate(LAYERS)}

#: imports that break the order today, each with its reason; keep this list short
KNOWN_EXCEPTIONS: set[tuple[str, str]] = set()


def layer_of(module: str) -> str:
    best = max(((p, name) for name, prefixes in LAYERS for p in prefixes  # the root: exact
                if module == p or (p != "dftseq" and module.startswith(p + "."))),
               key=lambda x: len(x[0]))
    return best[1]


def modules() -> dict[str, Path]:
    out = {}
    for path in PACKAGE.rglob("*.py"):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = path
    return out


def imports(path: Path, known: set[str]) -> set[str]:
    """dftseq modules ``path`` imports (``from pkg import sub`` counts as ``pkg.sub``)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            subs = {f"{node.module}.{a.name}" for a in node.names} & known
            found |= subs if subs and len(subs) == len(node.names) else {node.module}
    return {m for m in found if m == "dftseq" or m.startswith("dftseq.")}


def test_no_module_imports_a_higher_layer():
    mods = modules()
    bad = []
    for name, path in sorted(mods.items()):
        mine = RANK[layer_of(name)]
        for target in sorted(imports(path, set(mods))):
            if target == "dftseq":  # the root namespace (__version__) loads with any module
                continue
            if RANK[layer_of(target)] > mine and (name, target) not in KNOWN_EXCEPTIONS:
                bad.append(f"{name} ({layer_of(name)}) imports {target} ({layer_of(target)})")
    assert not bad, "\n".join(bad)


def test_no_import_circles_between_modules():
    mods = modules()
    graph = {m: imports(p, set(mods)) & set(mods) - {m} for m, p in mods.items()}
    circles = []
    for start in graph:  # a module that can reach itself is on a circle
        seen, todo = set(), list(graph[start])
        while todo:
            m = todo.pop()
            if m == start:
                circles.append(start)
                break
            if m not in seen:
                seen.add(m)
                todo.extend(graph[m])
    assert not circles, circles


def test_every_module_has_a_layer():
    assert all(layer_of(m) for m in modules())


def test_the_physics_world_is_its_own_layer_above_what_it_uses():
    """dftseq.bullet (issue 20): above learn, behavior and record; dftseq.worlds is the
    abstract world only; the demo (bullet.replay) is the one physics module higher up."""
    assert RANK["bullet"] > max(RANK[n] for n in ("worlds.abstract", "learn", "behavior",
                                                   "record"))
    mods = modules()
    worlds = {layer_of(m) for m in mods if m.startswith("dftseq.worlds")}
    assert worlds == {"base", "worlds.abstract", "adapters"}
    assert {layer_of(m) for m in mods if m.startswith("dftseq.bullet")} == {"bullet", "demo"}
