"""The shape the code keeps (issue 10): kernels take structs, so no kernel has more than eight
data arguments (besides ``offset`` and ``chunk``, the coordinates of a chunked launch that
``warpsph.launcher`` appends to every kernel it splits over threads); no module is much over
400 lines. Read from the source with ``ast``, so the counts are the signatures' own."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MAX_KERNEL_ARGUMENTS = 8
MAX_MODULE_LINES = 420  # "about 400"
LAUNCH_COORDINATES = {"offset", "chunk"}


def kernels(tree: ast.AST):
    """(name, number of data arguments) of every function decorated as a Warp kernel
    (``@wp.kernel``, ``@common.kernel``, ``@kernel``)."""
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef):
            for d in node.decorator_list:
                target = d.func if isinstance(d, ast.Call) else d
                name = target.attr if isinstance(target, ast.Attribute) else getattr(target, "id", "")
                if name == "kernel":
                    names = [a.arg for a in node.args.args + node.args.kwonlyargs]
                    yield node.name, len([a for a in names if a not in LAUNCH_COORDINATES])


def test_no_kernel_takes_more_than_eight_arguments():
    found = {}
    for path in sorted((ROOT / "warpsph").rglob("*.py")):
        for name, n in kernels(ast.parse(path.read_text())):
            found[f"{path.relative_to(ROOT)}:{name}"] = n
    assert len(found) >= 15, found  # the scan sees the kernels
    too_many = {k: n for k, n in found.items() if n > MAX_KERNEL_ARGUMENTS}
    assert not too_many, too_many


def test_the_scan_counts_a_wide_kernel():
    source = ("@wp.kernel\ndef wide(a: int, b: int, c: int, d: int, e: int, f: int, g: int, h: int, i: int, "
              "offset: int, chunk: int):\n    pass\n")
    assert list(kernels(ast.parse(source))) == [("wide", 9)]


def test_no_module_is_much_over_400_lines():
    long = {str(p.relative_to(ROOT)): n for folder in ("warpsph", "geometry") for p in (ROOT / folder).rglob("*.py")
            if (n := len(p.read_text().splitlines())) > MAX_MODULE_LINES}
    assert not long, long
