"""The package's layers: import-linter's contract ([tool.importlinter] in pyproject.toml),
and what that contract cannot see: a module's imports of the package root itself."""
from __future__ import annotations

import ast
import shutil
import subprocess
from pathlib import Path

import pytest

import tturt

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = Path(tturt.__file__).resolve().parent
#: What a module may take from the package root: its modules (`from . import simulation`
#: names one: the contract sees it). The compiled modules come from tturt._ext.
FROM_ROOT = {"_version", "msgs", "__version__"}


@pytest.mark.slow
def test_the_layers_contract_holds():
    """lint-imports on the installed package: no module imports a layer above its own."""
    lint = shutil.which("lint-imports")
    if lint is None:
        pytest.fail("lint-imports is missing: pip install '.[test]' (import-linter)")
    done = subprocess.run([lint], capture_output=True, text=True,  # pyproject.toml of the cwd
                          timeout=120, cwd=ROOT)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "5 kept, 0 broken" in done.stdout


def root_imports(path: Path, depth: int = 0) -> list[str]:
    """What the module at `path` (`depth` packages below the root) imports of the package
    root (`import tturt`, `from tturt import X`, `from . import X` at the root, `from ..
    import X` one package down), as names; a bare `import tturt` as "tturt"."""
    names = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names += ["tturt" for a in node.names if a.name == "tturt"]
        elif isinstance(node, ast.ImportFrom):
            if (node.level == depth + 1 and node.module is None) or (node.level == 0 and node.module == "tturt"):
                names += [a.name for a in node.names]
    return names


def test_no_module_reaches_the_layers_through_the_package_root():
    """The root re-exports every layer, so a module taking a name from it (`import tturt;
    tturt.simulate(...)`, `from . import _core` when _core lived at the root) reaches any
    layer at one remove, and closes a loop through the root (metrics -> tturt -> runs ->
    metrics, printed as a cycle by import-graph tools): none does."""
    modules = sorted(p for p in PACKAGE.rglob("*.py") if p != PACKAGE / "__init__.py" and "msgs" not in p.parts)
    assert len(modules) > 15
    # `from . import metrics` names a module: the contract sees it.
    submodules = {p.stem for p in PACKAGE.glob("*.py")} | {p.name for p in PACKAGE.iterdir()
                                                            if (p / "__init__.py").is_file()}
    bad = {str(p.relative_to(PACKAGE)): sorted(set(root_imports(p, len(p.relative_to(PACKAGE).parts) - 1))
                                                - FROM_ROOT - submodules) for p in modules}
    assert {k: v for k, v in bad.items() if v} == {}


def test_the_root_import_check_sees_what_it_must(tmp_path):
    sample = tmp_path / "m.py"
    sample.write_text("import tturt\nfrom . import _core, sweep\nfrom tturt import simulate\n")
    assert sorted(root_imports(sample)) == ["_core", "simulate", "sweep", "tturt"]


def test_no_binding_imports_python_code_of_the_package():
    """The compiled layer sits below the package: it may import its compiled siblings
    (tturt._ext._core, tturt._ext._node), never a Python module of tturt."""
    import re

    sources = sorted((ROOT / "cpp" / "src").rglob("*.cpp"))
    assert sources
    imports = {p.name: re.findall(r'py::module_::import\("(tturt[^"]*)"\)', p.read_text()) for p in sources}
    upward = {name: [m for m in found if m not in ("tturt._ext._core", "tturt._ext._node")] for name, found in imports.items()}
    assert {k: v for k, v in upward.items() if v} == {}


def test_the_old_flat_module_paths_still_import_and_say_where_they_went():
    """tturt 0.3's modules (tturt.simulation, tturt.lcmlog, ...) are the moved modules
    themselves, with a DeprecationWarning; tturt.sweep stays the function."""
    import importlib
    import subprocess
    import sys

    from tturt._moved import MOVED

    flat_03 = ("jsonio export scenarios water metrics simulation runs sweep plots stability_map tuning daemons keys "
               "lcmlog replay sil config")  # tturt 0.3's modules beside __init__
    assert set(MOVED) == {f"tturt.{name}" for name in flat_03.split()}
    assert all(new.rpartition(".")[2] == old.rpartition(".")[2] for old, new in MOVED.items())
    for old, new in MOVED.items():
        if old in sys.modules:  # tturt.sweep, registered silently (below), or imported before
            assert sys.modules[old] is importlib.import_module(new), old
            continue
        with pytest.warns(DeprecationWarning, match=f"{old} moved to {new}"):
            assert importlib.import_module(old) is importlib.import_module(new), old
        # Still itself: its spec is its own (a relative import inside it resolves from its package).
        assert sys.modules[new].__spec__.name == new and sys.modules[new].__spec__.parent == new.rpartition(".")[0]
    # In a fresh interpreter: the warning names the new place; the function survives the import.
    code = ("import warnings, tturt\nf = tturt.sweep\nwarnings.simplefilter('error')\n"
            "import tturt.sweep\nassert tturt.sweep is f and callable(tturt.sweep)\n"
            "try:\n    import tturt.lcmlog\nexcept DeprecationWarning as w:\n    print(w)\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert "tturt.lcmlog moved to tturt.vehicle.lcmlog" in done.stdout


#: A function that needs a map to read is too long (issue 16: about 80 lines, about 8
#: positional arguments). Its docstring does not count.
MAX_BODY_LINES = 80
MAX_POSITIONAL = 8


def _functions(source: str):
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) \
                    and isinstance(body[0].value.value, str):
                body = body[1:]
            lines = body[-1].end_lineno - body[0].lineno + 1 if body else 0
            bound = bool(node.args.args) and node.args.args[0].arg in ("self", "cls")
            positional = len(node.args.posonlyargs) + len(node.args.args) - int(bound)
            yield node.name, node.lineno, lines, positional


def test_no_function_of_the_package_needs_a_map():
    source = ROOT / "python" / "tturt"  # the tree being edited, not the installed copy
    found = [f"{path.relative_to(source)}:{line} {name}: {lines} lines, {positional} positional"
             for path in sorted(source.rglob("*.py")) if path.relative_to(source).parts[0] != "msgs"  # lcm-gen's
             for name, line, lines, positional in _functions(path.read_text())
             if lines > MAX_BODY_LINES or positional > MAX_POSITIONAL]
    assert found == []


def test_the_size_check_sees_long_bodies_and_many_arguments():
    long = "def f(a, b):\n    '''doc\n    doc'''\n" + "    x = 1\n" * (MAX_BODY_LINES + 1)
    wide = "class C:\n    def g(self, " + ", ".join(f"a{i}" for i in range(MAX_POSITIONAL)) + "):\n        pass\n"
    assert [(n, lines, pos) for n, _, lines, pos in _functions(long)] == [("f", MAX_BODY_LINES + 1, 2)]
    assert [(n, pos) for n, _, _, pos in _functions(wide)] == [("g", MAX_POSITIONAL)]  # self is not counted
