"""The package's layers: no module imports one above its own layer, so that the imports form no
circle (``docs/architecture.md`` draws them). A function-local import is allowed only where it
keeps a real cost out of a light path, and each such module says which."""

from __future__ import annotations

import ast
from pathlib import Path

import wavebed

SOURCE = Path(wavebed.__file__).parent

LAYERS = [
    ("base", ["wavebed", "wavebed.errors", "wavebed.units", "wavebed.registry", "wavebed.quantities", "wavebed.devices", "wavebed.data", "wavebed.short_run"]),
    ("physics", ["wavebed.physics"]),
    ("models", ["wavebed.dem", "wavebed.fluid", "wavebed.output", "wavebed.schedules", "wavebed.parallel"]),
    ("schema", ["wavebed.config"]),
    ("assembly", ["wavebed.build", "wavebed.resources", "wavebed.bed", "wavebed.presets", "wavebed.reference"]),
    ("runs", ["wavebed.simulation", "wavebed.run"]),
    ("studies", ["wavebed.analysis", "wavebed.studies"]),
    ("command", ["wavebed.cli"]),
]
"""Lowest first; a module belongs to the layer of its longest listed prefix."""

LOCAL_IMPORTS = {
    "wavebed.cli": "the command imports what a subcommand needs when it runs: `wavebed --help` and `init` load no Warp, xarray or Dask",
    "wavebed.presets": "`wavebed init` writes a case without loading Warp; describing a forcing builds it",
}
"""The modules whose function-local imports are kept, and why."""


def module_name(path: Path) -> str:
    parts = list(path.relative_to(SOURCE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def layer_of(module: str) -> int:
    best, rank = -1, None
    for index, (_, prefixes) in enumerate(LAYERS):
        for prefix in prefixes:
            if (module == prefix or module.startswith(prefix + ".")) and len(prefix) > best:
                best, rank = len(prefix), index
    assert rank is not None, f"{module} is in no layer"
    return rank


def imports(path: Path):
    """(imported module, line, function-local) of every import of wavebed in a file, outside
    ``if TYPE_CHECKING:`` blocks."""
    found = []

    def visit(node, local):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and "TYPE_CHECKING" in ast.unparse(child.test):
                continue
            inner = local or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef))
            if isinstance(child, ast.ImportFrom) and child.module and child.module.startswith("wavebed"):
                targets = [child.module]
                if child.module == "wavebed" or child.module.endswith((".physics", ".analysis", ".studies", ".fluid", ".dem", ".output")):
                    targets = [f"{child.module}.{alias.name}" for alias in child.names]
                found.extend((target, child.lineno, inner) for target in targets)
            elif isinstance(child, ast.Import):
                found.extend((alias.name, child.lineno, inner) for alias in child.names if alias.name.startswith("wavebed"))
            visit(child, inner)

    visit(ast.parse(path.read_text()), False)
    return found


def test_no_module_imports_a_layer_above_its_own():
    upward = []
    for path in sorted(SOURCE.rglob("*.py")):
        module = module_name(path)
        for target, line, _ in imports(path):
            if layer_of(target) > layer_of(module):
                upward.append(f"{path.relative_to(SOURCE)}:{line}: {module} ({LAYERS[layer_of(module)][0]}) imports "
                              f"{target} ({LAYERS[layer_of(target)][0]})")
    assert not upward, "\n".join(upward)


def test_function_local_imports_only_where_they_keep_a_cost_out():
    local = sorted({module_name(path) for path in SOURCE.rglob("*.py") if any(inner for _, _, inner in imports(path))})
    assert [m for m in local if m not in LOCAL_IMPORTS] == [], "function-local imports without a stated reason"


def test_every_module_is_in_a_layer():
    for path in SOURCE.rglob("*.py"):
        layer_of(module_name(path))


def test_every_registered_discretisation_has_a_builder_and_a_sampling():
    """The fluid registry below the schema, the builders above it and the exchange's samplings
    name the same discretisations."""
    from wavebed.build.fluid import FLUID_BUILDERS
    from wavebed.fluid.discretisations import fluid_discretisations
    from wavebed.fluid.exchange import samplings

    assert sorted(FLUID_BUILDERS) == fluid_discretisations.names() == samplings.names()


def test_every_fluid_discretisation_implements_the_interface():
    from wavebed.fluid.column import ColumnModel
    from wavebed.fluid.grid import GridModel
    from wavebed.fluid.in_bed import FluidModel
    from wavebed.fluid.interface import FluidDiscretisation

    for model in (ColumnModel, GridModel, FluidModel):
        missing = [name for name in dir(FluidDiscretisation) if not name.startswith("_") and not hasattr(model, name) and name != "clock"]
        assert not missing, (model.__name__, missing)
