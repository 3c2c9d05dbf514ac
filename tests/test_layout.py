"""The package layout keeps its promises (issue 8): layered imports, one definition per derived
quantity, short modules.

These tests read the source with :mod:`ast`, so docstrings and comments that quote a formula
do not count; only executable expressions do.
"""

import ast
import importlib
from pathlib import Path

import pytest

import gtsctl
from gtsctl import models

PKG = Path(gtsctl.__file__).resolve().parent
SOURCES = sorted(p for p in PKG.rglob("*.py"))
MAX_LINES = 500


def _tree(path: Path) -> ast.Module:
    return ast.parse(path.read_text(encoding="utf-8"), filename=str(path))


def _rel(path: Path) -> str:
    return path.relative_to(PKG.parent).as_posix()


def _imported_modules(tree: ast.Module) -> set[str]:
    """Top-level names of every module an ``import``/``from`` statement reaches, anywhere in the file."""
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                out.add("<relative>")
            elif node.module:
                out.add(node.module)
    return out


# -- the kernel layer ----------------------------------------------------------------------------
@pytest.mark.parametrize("name", models.KERNEL_MODULES)
def test_kernel_modules_import_numpy_and_math_only(name):
    """A kernel may use numpy, math and other kernels: that is what lets numba compile it."""
    path = PKG / "models" / f"{name}.py"
    allowed = {"numpy", "math", "__future__"} | {f"gtsctl.models.{k}" for k in models.KERNEL_MODULES}
    if name == "contracts":  # the contract types are NamedTuples (issue 23 item 4: the types in the model layer)
        allowed |= {"typing"}
    bad = _imported_modules(_tree(path)) - allowed
    assert not bad, f"{_rel(path)} imports {sorted(bad)}"


def test_kernel_list_is_the_models_folder():
    """Every module of gtsctl/models is a kernel module (the list cannot silently fall behind)."""
    found = {p.stem for p in (PKG / "models").glob("*.py")} - {"__init__"}
    assert found == set(models.KERNEL_MODULES)
    for name in models.KERNEL_MODULES:
        importlib.import_module(f"gtsctl.models.{name}")


def test_no_import_runs_back_up_from_the_kernels_or_the_foundation():
    """params/errors (the foundation) and the kernels never import a higher layer."""
    higher = ("gtsctl.design", "gtsctl.systems", "gtsctl.simulation", "gtsctl.linearization",
              "gtsctl.limit_cycles", "gtsctl.cli", "gtsctl.paper")
    for path in [PKG / "params.py", PKG / "errors.py", PKG / "vocabulary.py"] + sorted((PKG / "models").glob("*.py")):
        up = {m for m in _imported_modules(_tree(path)) if m.startswith(higher)}
        assert not up, f"{_rel(path)} imports {sorted(up)}"


# -- no circle of imports (issue 23) -------------------------------------------------------------
PENDING_CIRCLES: dict = {
    # a circle of imports still open, with its reason; a circle not listed fails, and so does a
    # listed one that is gone (the list cannot go stale).  None is left: the compile.py <->
    # hybrid/gts.py circle went with the retired compile_kernels (issue 18 item 4).
}


def _module_name(path: Path) -> str:
    parts = path.relative_to(PKG.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _import_graph() -> dict[str, set[str]]:
    """Module -> the gtsctl modules it imports, anywhere in the file (function-level imports too)."""
    names = {_module_name(p): p for p in SOURCES}

    def owner(module: str) -> str | None:
        while module and module not in names:
            module = module.rpartition(".")[0]
        return module or None

    graph = {}
    for name, path in names.items():
        deps = set()
        for node in ast.walk(_tree(path)):
            if isinstance(node, ast.Import):
                deps.update(owner(a.name) for a in node.names if a.name.startswith("gtsctl"))
            elif isinstance(node, ast.ImportFrom) and not node.level and (node.module or "").startswith("gtsctl"):
                for a in node.names:  # `from gtsctl.simulation import fastpath` imports the module fastpath
                    full = f"{node.module}.{a.name}"
                    deps.add(full if full in names else owner(node.module))
        # a module's own packages are imported before it anyway: not an edge of a circle
        graph[name] = {d for d in deps if d and d != name and not name.startswith(d + ".")}
    return graph


def _circles(graph: dict[str, set[str]]) -> set[frozenset]:
    """The strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), set(), [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = set()
            while True:
                w = stack.pop()
                on.discard(w)
                comp.add(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.add(frozenset(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_no_circle_of_imports():
    found = _circles(_import_graph())
    new = [sorted(c) for c in found - set(PENDING_CIRCLES)]
    assert not new, f"import circles: {new}"
    gone = [sorted(c) for c in set(PENDING_CIRCLES) - found]
    assert not gone, f"PENDING_CIRCLES lists circles that are gone: {gone}"


def test_the_circle_finder_finds_a_circle():
    # not vacuous: a made-up graph with a circle a -> b -> c -> a and a tail d -> a
    assert _circles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == {frozenset("abc")}
    graph = _import_graph()
    assert "gtsctl.simulation.exact" in graph["gtsctl.simulation.fastpath"]  # the edge kept: front -> engine
    assert "gtsctl.simulation.fastpath" not in graph["gtsctl.simulation.exact"]  # the edge removed (issue 23)


# -- one definition each ---------------------------------------------------------------------------
def _leaf(node) -> str | None:
    """'a1' for ``a1``, ``p.a1`` or ``self.p.a1``; None for anything else."""
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute):
        return node.attr
    return None


def _is_sub(node, left: str, right: str) -> bool:
    return (isinstance(node, ast.BinOp) and isinstance(node.op, ast.Sub)
            and _leaf(node.left) == left and _leaf(node.right) == right)


def _is_v_sw(node) -> bool:
    """(a1 - a2) / (b2 - b1), eq. 6."""
    return (isinstance(node, ast.BinOp) and isinstance(node.op, ast.Div)
            and _is_sub(node.left, "a1", "a2") and _is_sub(node.right, "b2", "b1"))


def _is_reflected_inertia(node) -> bool:
    """J_l / k_g**2 or J_l / (k_g * k_g)."""
    if not (isinstance(node, ast.BinOp) and isinstance(node.op, ast.Div) and _leaf(node.left) == "J_l"):
        return False
    d = node.right
    if isinstance(d, ast.BinOp) and isinstance(d.op, ast.Pow):
        return _leaf(d.left) == "k_g" and isinstance(d.right, ast.Constant) and d.right.value == 2
    if isinstance(d, ast.BinOp) and isinstance(d.op, ast.Mult):
        return _leaf(d.left) == "k_g" and _leaf(d.right) == "k_g"
    return False


def _is_outer_loop(node) -> bool:
    """M * r (the feed-forward half of v = M r - k z, eq. 29)."""
    return (isinstance(node, ast.BinOp) and isinstance(node.op, ast.Mult)
            and {_leaf(node.left), _leaf(node.right)} == {"M", "r"})


HOMES = {
    "v_sw of eq. 6": (_is_v_sw, "gtsctl/models/friction.py"),
    "the reflected inertia J_l/k_g^2": (_is_reflected_inertia, "gtsctl/models/dynamics.py"),
    "the outer-loop law v = M r - k z": (_is_outer_loop, "gtsctl/models/fl_law.py"),
}
EXCEPTIONS = {
    # the benchmark's yardstick is a hand-written copy of the smooth FL loop, on purpose:
    # gtsctl bench times the shared kernels against it (see its module docstring)
    "gtsctl/simulation/bench_reference.py",
    # the labs' exercise checks compute their expected answers by hand, independently of the
    # library that the learner is asked to reproduce (see its module docstring)
    "gtsctl/labs/checks.py",
}


@pytest.mark.parametrize("what", HOMES)
def test_each_derived_quantity_is_defined_once(what):
    match, home = HOMES[what]
    where = []
    for path in SOURCES:
        rel = _rel(path)
        if rel in EXCEPTIONS:
            continue
        hits = [n.lineno for n in ast.walk(_tree(path)) if match(n)]
        where += [f"{rel}:{line}" for line in hits]
    assert len(where) == 1 and where[0].startswith(home + ":"), f"{what} computed at {where}; home is {home}"


def test_the_matchers_find_what_they_look_for():
    """The matchers above recognise the written forms (else the test above could not fail)."""
    for src, match in [("(p.a1 - p.a2) / (p.b2 - p.b1)", _is_v_sw), ("(a1 - a2) / (b2 - b1)", _is_v_sw),
                       ("p.J_l / p.k_g**2", _is_reflected_inertia), ("Jl.J_l / (k.k_g * k.k_g)", _is_reflected_inertia),
                       ("c.M * c.r", _is_outer_loop), ("r * M", _is_outer_loop)]:
        node = ast.parse(src, mode="eval").body
        assert match(node), src
    assert not _is_v_sw(ast.parse("(a1 - a2) / (b1 - b2)", mode="eval").body)


# -- private names across modules (issue 23, item 4) ---------------------------------------------
MAX_PRIVATE_REFERENCES = 10
"""At most this many cross-module references to private names, each with a ``# private: why`` comment."""
def _private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def _private_references(tree: ast.Module, me: str, modules: set[str]) -> list[tuple[int, int, str, str]]:
    """(first line, last line, module, name) of each private name of another gtsctl module that ``tree``
    (the module ``me``) reaches: ``from gtsctl.x import _y`` and ``x._y`` with ``x`` bound to a module."""
    package = me.rpartition(".")[0]
    alias, out = {}, []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            alias.update({a.asname: a.name for a in node.names if a.asname and a.name.startswith("gtsctl")})
        elif isinstance(node, ast.ImportFrom):
            module = node.module or ""
            if node.level:
                base = package.split(".")[:len(package.split(".")) - node.level + 1]
                module = ".".join(base + ([module] if module else []))
            if not module.startswith("gtsctl"):
                continue
            for a in node.names:
                if f"{module}.{a.name}" in modules:
                    alias[a.asname or a.name] = f"{module}.{a.name}"
                elif _private(a.name) and module != me:
                    out.append((node.lineno, node.end_lineno, module, a.name))
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and _private(node.attr):
            chain, v = [], node.value
            while isinstance(v, ast.Attribute):
                chain.append(v.attr)
                v = v.value
            if not isinstance(v, ast.Name):
                continue
            head = alias.get(v.id, "gtsctl" if v.id == "gtsctl" else None)
            target = ".".join([head, *reversed(chain)]) if head else None
            if target in modules and target != me:
                out.append((node.lineno, node.end_lineno, target, node.attr))
    return out


def _all_private_references():
    modules = {_module_name(p) for p in SOURCES}
    for path in SOURCES:
        me = _module_name(path)
        lines = path.read_text(encoding="utf-8").splitlines()
        for first, last, module, name in _private_references(_tree(path), me, modules):
            yield path, me, module, name, lines[max(0, first - 2):last]  # the statement and the line above


def test_few_private_names_cross_a_module_boundary_and_each_says_why():
    refs = list(_all_private_references())
    unique = {(me, module, name) for _, me, module, name, _ in refs}
    assert len(unique) <= MAX_PRIVATE_REFERENCES, "\n".join(sorted(f"{me} -> {module}.{name}"
                                                               for me, module, name in unique))
    silent = sorted({f"{_rel(path)}: {module}.{name}" for path, _, module, name, text in refs
                     if not any("# private:" in line for line in text)})
    assert not silent, "a private name of another module without '# private: why':\n" + "\n".join(silent)


def test_the_private_reference_finder_finds_them():
    src = ("from gtsctl.simulation import exact\nimport gtsctl.simulation.fastpath as fp\n"
           "from gtsctl.simulation.events import _hidden, public\nfrom . import response\n"
           "exact._x(); fp._y; response._z; exact.__name__; gtsctl.params._w; public._no\n")
    modules = {"gtsctl.simulation.exact", "gtsctl.simulation.fastpath", "gtsctl.simulation.events",
               "gtsctl.simulation.response", "gtsctl.params", "gtsctl.simulation.batch"}
    found = {(m, n) for _, _, m, n in _private_references(ast.parse(src), "gtsctl.simulation.batch", modules)}
    assert found == {("gtsctl.simulation.events", "_hidden"), ("gtsctl.simulation.exact", "_x"),
                     ("gtsctl.simulation.fastpath", "_y"), ("gtsctl.simulation.response", "_z"),
                     ("gtsctl.params", "_w")}
    # a module's own private names are not cross-module
    assert not _private_references(ast.parse("from gtsctl.params import _own"), "gtsctl.params", modules)


# -- size -------------------------------------------------------------------------------------------
@pytest.mark.parametrize("path", SOURCES, ids=_rel)
def test_modules_are_short_or_say_why(path):
    n = len(path.read_text(encoding="utf-8").splitlines())
    doc = ast.get_docstring(_tree(path)) or ""
    assert n <= MAX_LINES or "Longer than 500 lines:" in doc, f"{_rel(path)} has {n} lines and no reason"
