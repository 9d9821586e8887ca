"""Float64 throughout: Warp types a literal *expression* inside a kernel as float32, so that
``wp.float64(4.0 * math.pi / 3.0)`` is 4π/3 to 7 digits (NVIDIA/warp #485, #1297), while a
literal, a negated literal or a module-level name keeps Python's double. These tests keep every
kernel source free of the trap and check the shared constants on the device."""

from __future__ import annotations

import ast
import math
from pathlib import Path

import numpy as np
import warp as wp

import wavebed
from wavebed.fluid.exchange import sphere_volume

SOURCE = Path(wavebed.__file__).parent
FLOAT64 = {"f64", "float64"}


def _float64_calls_of_expressions(tree: ast.AST):
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and len(node.args) == 1:
            name = node.func.attr if isinstance(node.func, ast.Attribute) else getattr(node.func, "id", "")
            if name in FLOAT64 and isinstance(node.args[0], ast.BinOp):
                yield node


def test_no_kernel_source_converts_an_expression_to_float64():
    """Every f64(...) of an arithmetic expression would be evaluated in float32 first."""
    found = [
        f"{path.relative_to(SOURCE)}:{node.lineno}: {ast.unparse(node)}"
        for path in sorted(SOURCE.rglob("*.py"))
        for node in _float64_calls_of_expressions(ast.parse(path.read_text()))
    ]
    assert not found, "float32 constant expressions (use a module-level name):\n" + "\n".join(found)


def test_the_scan_finds_the_trap_it_looks_for():
    tree = ast.parse("def k(r):\n    return f64(4.0 * math.pi / 3.0) * r\n")
    assert len(list(_float64_calls_of_expressions(tree))) == 1


@wp.kernel
def _volumes(radius: wp.array(dtype=wp.float64), volume: wp.array(dtype=wp.float64)):
    i = wp.tid()
    volume[i] = sphere_volume(radius[i])


def test_the_grain_volume_of_the_exchange_is_double_precision():
    """V = (4/3) π r³ as numpy computes it in double precision, to the last bit."""
    radius = np.array([1.0e-4, 1.0e-3, 3.0e-3])
    volume = wp.zeros(3, dtype=wp.float64)
    wp.launch(_volumes, dim=3, inputs=[wp.array(radius, dtype=wp.float64)], outputs=[volume])
    assert np.array_equal(volume.numpy(), 4.0 * math.pi / 3.0 * radius * radius * radius)
