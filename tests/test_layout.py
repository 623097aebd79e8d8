"""One folder, one concern: the import rules between physics/, sequencer/, review/, sweeps/, hops/ and
reference/.

Read from the source files (every import, also those inside functions), so a rule is broken only by
code that imports, not by a docstring naming a module.
"""

from __future__ import annotations

import ast
import pathlib
import re
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
PACKAGES = ("physics", "sequencer", "review", "sweeps", "hops", "reference")
RUNTIME = ("physics", "sequencer", "review", "sweeps", "hops")


def _imports(path: pathlib.Path) -> set[str]:
    """Absolute dotted names a file imports ("sequencer.store" for ``from sequencer import store``)."""
    package = ".".join(path.relative_to(ROOT).with_suffix("").parts[:-1])
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            if module == "__future__":
                continue
            out.add(module)
            out.update(f"{module}.{a.name}" for a in node.names)
    return out


def _files(package: str) -> list[pathlib.Path]:
    return sorted((ROOT / package).rglob("*.py"))


def _top(names: set[str]) -> set[str]:
    return {n.split(".")[0] for n in names}


def _rule(text: str) -> tuple[set[str], set[str]]:
    """(may, never): the project packages a rule names before its word "never", and after it."""
    may, _, never = text.partition("never")
    named = lambda t: set(re.findall(r"\b(" + "|".join(PACKAGES) + r")\b", t))
    return named(may), named(never)


def _table_rules() -> dict[str, tuple[set[str], set[str]]]:
    """docs/architecture.md's package table: each package's column "may import of the others" as a rule."""
    out = {}
    for line in (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8").splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        m = re.fullmatch(r"`(\w+)/`", cells[0]) if len(cells) == 3 else None
        if m:
            out[m.group(1)] = _rule(cells[2])
    return out


@pytest.mark.parametrize("package", PACKAGES)
def test_every_package_says_what_it_may_import_and_keeps_to_it(package):
    # the second line of the package's docstring states its rule ("Imports ...; never ..."), allowing the
    # same project packages as the architecture's table; the package's files import no other (the "never"
    # lists of either are examples of what it may not import)
    doc = ast.get_docstring(ast.parse((ROOT / package / "__init__.py").read_text(encoding="utf-8")))
    line = doc.splitlines()[1] if doc and len(doc.splitlines()) > 1 else ""
    assert line.startswith("Imports "), (package, line)
    (may, never), (table_may, table_never) = _rule(line), _table_rules()[package]
    assert may - {package} == table_may, (package, line, table_may)
    assert not may & (never | table_never), (package, line)
    imported = set().union(*(_top(_imports(p)) for p in _files(package))) & set(PACKAGES) - {package}
    assert imported <= may, (package, imported - may)


def test_physics_imports_no_yaml_hdf5_or_upper_package():
    for p in _files("physics"):
        bad = _top(_imports(p)) & {"yaml", "h5py", "pydantic", "sequencer", "review", "sweeps", "hops"}
        assert not bad, (p.relative_to(ROOT), bad)


def test_sequencer_imports_neither_review_nor_sweeps():
    for p in _files("sequencer"):
        bad = _top(_imports(p)) & {"review", "sweeps", "hops"}
        assert not bad, (p.relative_to(ROOT), bad)


def test_sequencer_reaches_no_force_term_or_assembly_of_physics():
    # terms, joints and the coordinate layout come through physics' public functions (physics.__all__)
    for p in _files("sequencer"):
        bad = {n for n in _imports(p) if n.startswith(("physics.terms", "physics.system", "physics.linalg"))}
        assert not bad, (p.relative_to(ROOT), bad)


def test_the_references_stand_apart_from_the_runtime():
    # reference/ is an independent check (numpy, scipy): it imports no project package, and no runtime
    # package imports it (tests and benchmarks do)
    for p in _files("reference"):
        bad = _top(_imports(p)) & set(PACKAGES) - {"reference"}
        assert not bad, (p.relative_to(ROOT), bad)
    for package in RUNTIME:
        for p in _files(package):
            assert "reference" not in _top(_imports(p)), p.relative_to(ROOT)


def test_review_uses_only_the_store_of_sequencer():
    # (and the plain-text stage table the commands share, and the loader of the optional rhino3dm module)
    allowed = {"sequencer", "sequencer.store", "sequencer.errors", "sequencer.errors.unknown", "sequencer.tables",
               "sequencer.tables.STAGE_HEADER", "sequencer.tables.stage_row", "sequencer.tables.table",
               "sequencer.rhino", "sequencer.rhino.available", "sequencer.rhino.load_rhino3dm"}
    for p in _files("review"):
        names = _imports(p)
        assert not _top(names) & {"sweeps", "hops", "physics", "yaml", "pydantic"}, p.relative_to(ROOT)
        seq = {n for n in names if n.split(".")[0] == "sequencer"}
        assert seq <= allowed, (p.relative_to(ROOT), seq - allowed)


def test_sweeps_use_the_public_api_store_errors_and_yaml_reading_of_sequencer():
    public = {"load_scenario", "run", "resolve_path", "ScenarioError", "may_read", "ALLOW_FILES_ENV"}
    allowed = ({"sequencer", "sequencer.store", "sequencer.errors", "sequencer.yamlio", "sequencer.tables"}
               | {f"sequencer.{n}" for n in public})
    for p in _files("sweeps"):
        names = _imports(p)
        assert not _top(names) & {"review", "hops"}, p.relative_to(ROOT)
        seq = {n for n in names if n.split(".")[0] == "sequencer"}
        seq = {n for n in seq if not n.startswith(("sequencer.errors.", "sequencer.yamlio.", "sequencer.tables."))}
        assert seq <= allowed, (p.relative_to(ROOT), seq - allowed)


def test_hops_uses_the_public_api_store_errors_and_tables_of_sequencer():
    # Grasshopper's components run scenarios (load_scenario, run), read the stored runs back and their curves
    # as the scenario language reads a .3dm file's (sequencer.rhino.curve_points)
    allowed = {"sequencer", "sequencer.load_scenario", "sequencer.run", "sequencer.store", "sequencer.errors",
               "sequencer.tables", "sequencer.rhino", "sequencer.rhino.curve_points"}
    for p in _files("hops"):
        names = _imports(p)
        assert not _top(names) & {"physics", "review", "sweeps", "h5py"}, p.relative_to(ROOT)
        seq = {n for n in names if n.split(".")[0] == "sequencer"}
        seq = {n for n in seq if not n.startswith(("sequencer.errors.", "sequencer.tables.", "sequencer.store."))}
        assert seq <= allowed, (p.relative_to(ROOT), seq - allowed)


def test_only_the_store_imports_h5py_and_only_the_commands_print():
    for package in PACKAGES:
        for p in _files(package):
            rel = p.relative_to(ROOT).as_posix()
            assert ("h5py" in _top(_imports(p))) == (rel == "sequencer/store.py"), rel
            prints = any(isinstance(n, ast.Call) and getattr(n.func, "id", None) == "print"
                         for n in ast.walk(ast.parse(p.read_text(encoding="utf-8"))))
            assert not prints or p.name == "cli.py", rel


def test_schema_does_not_import_build():
    assert not {"sequencer.build", "sequencer.load"} & _imports(ROOT / "sequencer" / "schema.py")


def test_the_packages_are_lazy_and_the_commands_share_the_stage_table():
    code = ("import sys, sequencer, review, sweeps, hops; "
            "assert not [m for m in ('numpy', 'h5py', 'sequencer.schema') if m in sys.modules], sys.modules; "
            "from sequencer import load_scenario, resolve_path; assert load_scenario.__module__ == 'sequencer.load'; "
            "import review.cli, sequencer.cli; assert review.cli.STAGE_HEADER == sequencer.cli.STAGE_HEADER; "
            "assert review.cli._stage_row('s', 'newton', True, 3, 1e-9, 0.1, 0.2, 5.0, 0.5) == "
            "sequencer.cli._stage_row('s', 'newton', True, 3, 1e-9, 0.1, 0.2, 5.0, 0.5)")
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT, timeout=60)


def test_no_test_imports_another_test_module():
    """Shared helpers live in tests/cases.py and tests/conftest.py; a test file imports no other test file
    (read from every import, also those inside functions)."""
    tests = {p.stem for p in (ROOT / "tests").rglob("test_*.py")}
    offenders = {p.name: sorted(_imports(p) & tests) for p in (ROOT / "tests").rglob("test_*.py")}
    assert not {k: v for k, v in offenders.items() if v}


MAX_FUNCTION_LINES = 100


def test_no_function_is_longer_than_100_lines():
    """Every function and method of the packages, the scenarios' generators, the benchmarks and the tests
    fits in 100 lines (decorators and docstring included): a longer one is split where it does two things."""
    folders = PACKAGES + ("scenarios", "benchmarks", "tests")
    long = []
    for folder in folders:
        for path in _files(folder):
            for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
                if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    first = min([node.lineno] + [d.lineno for d in node.decorator_list])
                    if node.end_lineno - first + 1 > MAX_FUNCTION_LINES:
                        long.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.name} "
                                    f"({node.end_lineno - first + 1} lines)")
    assert not long, long
