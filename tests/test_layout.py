"""The shape of the package: no import cycles, pybullet in the simulation package only, thin
scripts, light modules stay light."""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "traversability"


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def import_graph() -> dict[str, set[str]]:
    """Module -> the package modules it imports, at the top or inside a function (a cycle
    hidden in a function-level import is still a cycle)."""
    files = {module_name(f): f for f in PACKAGE.rglob("*.py")}
    graph = {name: set() for name in files}
    for name, path in files.items():
        package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")[: len(package.split(".")) - node.level + 1]
                    module = ".".join(base + ([node.module] if node.module else []))
                else:
                    module = node.module or ""
                targets = [module, *(f"{module}.{alias.name}" for alias in node.names)]
            elif isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            else:
                continue
            graph[name] |= {t for t in targets if t in files and t != name}
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan's algorithm)."""
    index, low, stack, on_stack, found = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_the_cycle_finder_finds_a_cycle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_the_package_has_no_import_cycles():
    graph = import_graph()
    assert "traversability.training" in graph and graph["traversability.cli"], "the graph saw no imports"
    assert cycles(graph) == []


def test_only_the_simulation_package_imports_pybullet():
    """pybullet is the simulation layer's (traversability/simulation/): every other module walks
    a robot through it (``pybullet_data``, a data package of paths, is not pybullet)."""
    importers = set()
    for path in PACKAGE.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                modules = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and not node.level:
                modules = [node.module or ""]
            else:
                continue
            if any(m.split(".")[0] == "pybullet" for m in modules):
                importers.add(module_name(path))
    assert "traversability.simulation.world" in importers, "the check saw no pybullet import"
    assert {m for m in importers if not m.startswith("traversability.simulation.")} == set()


@pytest.mark.parametrize("script", sorted((ROOT / "scripts").glob("*.py")), ids=lambda p: p.stem)
def test_scripts_only_unpack_snakemake_and_call_the_package(script):
    """A script is its rule's entry point: it imports the package (and pathlib at most),
    defines main(snakemake) and hands it to run_script; the logic lives in the package."""
    tree = ast.parse(script.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            assert node.module.split(".")[0] in ("traversability", "pathlib"), f"{script.name}: {node.module}"
        elif isinstance(node, ast.Import):
            assert all(a.name.split(".")[0] in ("traversability", "pathlib") for a in node.names), script.name
    functions = [n.name for n in tree.body if isinstance(n, ast.FunctionDef)]
    assert functions == ["main"], f"{script.name} defines {functions}"
    last = tree.body[-1]
    assert isinstance(last, ast.Expr) and ast.unparse(last) == "run_script(main, snakemake)", script.name


@pytest.mark.parametrize(
    ("module", "heavy"),
    [
        ("traversability.report", "pybullet"),  # the report reads results; it walks no robot
        ("traversability.metrics", "torch"),  # scores are numpy and scikit-learn
        ("traversability.error_analysis", "torch"),  # the errors of a model's predictions: numpy, pandas, sklearn
        ("traversability.error_analysis", "pybullet"),
        ("traversability.planning", "matplotlib"),  # paths are computation; plots draws them
        ("traversability.study", "torch"),  # the Snakefile imports it at every DAG build
        ("traversability.precision", "torch"),  # and precision, to give rule train its threads
        ("traversability.robots", "pybullet"),  # and robots, to read the robots: mapping
        ("traversability.plots.robustness", "torch"),  # drawing the study's figures runs no model
        ("traversability.plots.robustness", "pybullet"),  # nor a simulation (study.accuracy scores)
        ("traversability.plots", "torch"),  # every stage's figures are re-exported: all light
        ("traversability.plots", "pybullet"),
    ],
)
def test_light_modules_do_not_import_heavy_ones(module, heavy):
    code = f"import sys, {module}; print({heavy!r} in sys.modules)"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.strip() == "False", f"importing {module} imports {heavy}"


def test_validating_a_config_imports_no_torch():
    """The Snakefile validates the config at every DAG build (and on a cluster, in every job):
    the registries it fills the schema's enums from stay free of torch."""
    code = "import sys; from traversability.config import catalogues; catalogues(); print('torch' in sys.modules)"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert result.stdout.strip() == "False"
