"""The layering of docs/architecture.md holds in the code: no module imports one above it.

Every relative import in every module of the package (lazy imports inside functions count
too; imports under ``TYPE_CHECKING`` do not, they are never executed) goes to a module of
the same or a lower layer. A module missing from :data:`LAYERS` fails the test, so the
picture cannot fall behind the code.
"""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent / "src" / "skidsteer"

LAYERS = [
    # 0: parameters, numerics and geometry with no physics dependencies
    {"vehicle", "vehicle.params", "vehicle.files", "vehicle.keys", "units", "physics.frames", "physics.friction", "physics.lab", "integrate",
     "metrics", "workflows.identify", "progress",
     # the subpackages' own __init__ files import nothing
     "physics", "workflows", "views"},
    # 1: ground, loads, drive laws, robot description, figures of results
    {"physics.terrain", "physics.terrain.base", "physics.terrain.kernel",
     "physics.terrain.plane", "physics.terrain.heightmap", "physics.terrain.shapes",
     "physics.terrain.io", "physics.loads", "physics.drive", "views.export", "views.plots"},
    # 2: contact mechanics; the result type
    {"physics.contact", "trajectory"},
    # 3: the models (one file each) and the scenario registry
    {"models", "models.base", "models.options", "models.coulomb", "models.slip",
     "models.thesis_listing", "models.body3d", "scenarios"},
    # 4: backends, each consuming the Model protocol
    {"backends", "backends.common", "backends.scipy", "backends.compiled", "backends.mujoco"},
    # 5: the dispatcher and batches
    {"simulate", "batch"},
    # 6: workflows
    {"workflows.calibrate", "workflows.predict", "workflows.validate", "workflows.compare",
     "workflows.sweep", "logs", "logs.drivelog",
     "logs.mcap", "logs.readers", "logs.replay", "logs.kinematic", "logs.score", "logs.fit",
     "logs.current",
     "logs.cli",
     # closed-loop control above simulate (it runs the models through the backends)
     "control", "control.plant", "control.observe", "control.paths", "control.limits",
     "control.estimate",
     "control.controllers",
     "control.loop", "control.plot", "control.track", "control.mpc", "control.linearize",
     "control.interfaces", "control.env",
     # runs you can watch: MCAP for Foxglove, rerun recordings (above models.base)
     "views.watch"},
    # 7: views and entry points
    {"views.report", "cli", "workflows.cli", "errors", "skidsteer", "__main__"},
]


def _layer(name):
    for i, layer in enumerate(LAYERS):
        if name in layer:
            return i
    raise AssertionError(f"module {name!r} is in no layer of LAYERS / docs/architecture.md")


def _module_name(path):
    rel = path.relative_to(ROOT).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts) or "skidsteer", parts


def _type_checking_lines(tree):
    lines = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            for sub in ast.walk(node):
                if hasattr(sub, "lineno"):
                    lines.add(sub.lineno)
    return lines


def _imports(path, type_checking=False):
    """``(line, dotted target)`` of every relative import of ``path``; with
    ``type_checking``, only those under ``if TYPE_CHECKING:`` (never executed)."""
    _, parts = _module_name(path)
    package = parts if path.name == "__init__.py" else parts[:-1]
    tree = ast.parse(path.read_text())
    skip = _type_checking_lines(tree)
    for node in ast.walk(tree):
        if (isinstance(node, ast.ImportFrom) and node.level
                and (node.lineno in skip) == type_checking):
            base = package[:len(package) - (node.level - 1)] if node.level > 1 else package
            if node.module:
                target = ".".join([*base, node.module])
                for alias in node.names:  # `from .physics import contact` names a module
                    sub = f"{target}.{alias.name}"
                    yield node.lineno, sub if _resolve(sub) == sub else target
            else:
                for alias in node.names:
                    yield node.lineno, ".".join([*base, alias.name])


def _resolve(target):
    """The module a dotted import target names (an attribute import resolves upwards)."""
    parts = target.split(".")
    while parts:
        cand = ".".join(parts)
        if (ROOT / Path(*parts)).with_suffix(".py").exists() or (ROOT / Path(*parts)).is_dir():
            return cand
        parts = parts[:-1]
    return "skidsteer"


def test_no_module_imports_one_above_it():
    bad = []
    for path in sorted(ROOT.rglob("*.py")):
        name, _ = _module_name(path)
        for line, target in _imports(path):
            dep = _resolve(target)
            if _layer(dep) > _layer(name):
                bad.append(f"{path.relative_to(ROOT)}:{line}: {name} (layer {_layer(name)}) "
                           f"imports {dep} (layer {_layer(dep)})")
    assert not bad, "\n".join(bad)


def test_every_layer_module_exists():
    names = {_module_name(p)[0] for p in ROOT.rglob("*.py")}
    missing = set().union(*LAYERS) - names - {"__main__"}
    assert not missing, missing


def test_the_document_lists_the_same_layers():
    doc = (ROOT.parent.parent / "docs" / "architecture.md").read_text()
    for layer in LAYERS:
        for name in layer - {"skidsteer", "__main__"}:
            assert f"`{name.split('.')[-1]}" in doc, name


def test_no_import_circle_not_even_for_type_checkers():
    """An import only a type checker runs (``if TYPE_CHECKING:``) may not point up either,
    except from the package's own ``__init__`` (the top): an upward one closes a circle
    with the runtime import the other way (plots <-> trajectory was the last)."""
    bad = []
    for path in sorted(ROOT.rglob("*.py")):
        name, _ = _module_name(path)
        if name == "skidsteer":
            continue
        for line, target in _imports(path, type_checking=True):
            dep = _resolve(target)
            if _layer(dep) > _layer(name):
                bad.append(f"{path.relative_to(ROOT)}:{line}: {name} (layer {_layer(name)}) "
                           f"names {dep} (layer {_layer(dep)}) for type checkers")
    assert not bad, "\n".join(bad)


def test_physics_knows_nothing_above_it():
    """``physics/`` (frames, friction, loads, terrain, contact, drive) is plain physics: it
    imports only itself and the parameter modules, never a model, backend, workflow or view,
    so that each law can be read and tested on its own."""
    allowed = {"vehicle", "units"}
    bad = []
    for path in sorted((ROOT / "physics").rglob("*.py")):
        name, _ = _module_name(path)
        for line, target in _imports(path):
            dep = _resolve(target)
            if not (dep == "physics" or dep.startswith("physics.") or dep in allowed):
                bad.append(f"{path.relative_to(ROOT)}:{line}: {name} imports {dep}")
    assert not bad, "\n".join(bad)


def test_the_top_level_holds_only_the_core():
    """The package's top level keeps the core a newcomer meets first; everything else lives
    in a subpackage that says what it is (docs/architecture.md, "Layout")."""
    top = {p.stem for p in ROOT.glob("*.py")} - {"__init__", "__main__"}
    assert top == {"units", "integrate", "metrics", "progress", "trajectory",
                   "scenarios", "simulate", "batch", "errors", "cli"}, top
    subpackages = {p.parent.name for p in ROOT.glob("*/__init__.py")}
    assert subpackages == {"vehicle", "physics", "workflows", "views", "models", "backends",
                           "logs", "control"}, subpackages


def test_control_names_every_export():
    """The control package names its public objects lazily; the list may not drift."""
    from skidsteer import control

    assert set(control.__all__) == {"CONTROLLERS", "INTERNAL_MODELS", *control._EXPORTS}
    for name in control.__all__:
        assert getattr(control, name) is not None
