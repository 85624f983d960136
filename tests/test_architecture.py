"""The package's shape, read from its own source with ``ast``: the import graph, and long functions.

* The scene is the boundary every stage reads: nothing in ``hairpass/scene/`` imports a module that
  imports the scene, so no import circle runs through it, and it imports no stage at all.
* No circle among the module-level imports of ``hairpass/`` and ``comp/`` (the few function-level
  imports that break one say why where they stand).
* A module with numpy twins of the GLSL's functions touches no GL, and the compositor's Relight reaches
  no GL-facing module.
* No function is over 80 lines unless its docstring says why it is one function.
"""

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("hairpass", "comp")
GL = {"moderngl", "hairpass.gl", "hairpass.glsl"}   # a module importing one of these touches GL
MAX_LINES = 80


def _modules() -> dict[str, Path]:
    out = {}
    for pkg in PACKAGES:
        for f in sorted((ROOT / pkg).rglob("*.py")):
            parts = list(f.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = f
    return out


MODULES = _modules()


def _is_package(name: str) -> bool:
    return MODULES[name].name == "__init__.py"


def _imports(name: str, top_level_only: bool) -> set[str]:
    """The modules ``name`` imports (absolute names; a ``from X import y`` of a submodule is X.y)."""
    tree = ast.parse(MODULES[name].read_text())
    base = name.split(".") if _is_package(name) else name.split(".")[:-1]
    nodes = tree.body if top_level_only else list(ast.walk(tree))
    out = set()
    for node in nodes:
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                pkg = ".".join(base[:len(base) - node.level + 1] + ([node.module] if node.module else []))
            else:
                pkg = node.module
            for a in node.names:
                sub = f"{pkg}.{a.name}"
                out.add(sub if sub in MODULES else pkg)
    return {m for m in out if m != name}


def _graph(top_level_only: bool) -> dict[str, set[str]]:
    """Module → the project's modules it imports (third-party ones kept by name for the GL check)."""
    return {m: _imports(m, top_level_only) for m in MODULES}


def _reach(graph, start: str) -> set[str]:
    seen, todo = set(), [start]
    while todo:
        for n in graph.get(todo.pop(), ()):
            if n not in seen:
                seen.add(n)
                todo.append(n)
    return seen


SCENE = sorted(m for m in MODULES if m == "hairpass.scene" or m.startswith("hairpass.scene."))
# what a section's declaration may stand on: the parameter type, the errors, the EXR's compressions, the
# limits (pixels, texels) and the finding of a key's line in the TOML text
SCENE_BASE = {"hairpass.param", "hairpass.errors", "hairpass.exr", "hairpass.files", "hairpass.limits",
              "hairpass.parallel",
              "hairpass.tomltext"}


def _scene_problems(graph, modules) -> list[str]:
    """Why the scene is not a boundary: a scene module reaching one of its users (an import circle
    through the scene), or any module besides the sections' own base."""
    scene = [m for m in modules if m == "hairpass.scene" or m.startswith("hairpass.scene.")]
    users = {m for m in modules if m not in scene and any(s in _reach(graph, m) for s in scene)}
    out = []
    for s in scene:
        reached = {m for m in _reach(graph, s) if m in modules}
        out += [f"{s} imports {u}, which imports the scene" for u in sorted(reached & users)]
        out += [f"{s} imports {m}" for m in sorted(reached - set(scene) - SCENE_BASE - users)]
    return out


def test_the_scene_imports_none_of_its_users_and_no_stage():
    graph = _graph(top_level_only=False)   # lazy imports count too
    assert _scene_problems(graph, MODULES) == []
    users = {m for m in MODULES if any(s in _reach(graph, m) for s in SCENE) and m not in SCENE}
    assert {"hairpass.render.frame", "hairpass.shadow", "comp.nodes.relight"} <= users   # the graph is read


def test_the_scene_check_finds_a_registration_circle():
    # the old shape: the scene imported the renderer (to register [render]), which imports the scene
    graph = {"hairpass.scene": {"hairpass.render", "hairpass.errors"}, "hairpass.render": {"hairpass.scene"}}
    assert _scene_problems(graph, {"hairpass.scene", "hairpass.render", "hairpass.errors"}) == [
        "hairpass.scene imports hairpass.render, which imports the scene"]


def _cycles(graph) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in MODULES:
                continue
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_no_import_circle_among_module_level_imports():
    assert _cycles(_graph(top_level_only=True)) == []


def test_the_cycle_check_finds_a_circle():
    assert _cycles({"hairpass.gl": {"hairpass.glsl"}, "hairpass.glsl": {"hairpass.gl"}}) == [
        ["hairpass.gl", "hairpass.glsl"]]


def _glsl_functions() -> set[str]:
    """The names of glsl/'s ``hp_`` functions, without the prefix (their numpy twins' names)."""
    names = set()
    for f in (ROOT / "glsl").rglob("*.glsl"):
        names |= set(re.findall(r"^\s*\w+\s+hp_(\w+)\s*\(", f.read_text(), re.M))
    return names


def test_numpy_twins_and_gl_live_apart():
    glsl = _glsl_functions()
    graph = _graph(top_level_only=False)
    twins = {}
    for m, path in MODULES.items():
        defs = {n.name for n in ast.parse(path.read_text()).body if isinstance(n, ast.FunctionDef)}
        if len(defs & glsl) >= 3:
            twins[m] = defs & glsl
    assert {"kk_specular", "blended_normal", "value_noise"} <= twins.get("hairpass.shading", set())
    for m in twins:
        assert not graph[m] & GL, f"{m} defines numpy twins of the GLSL ({sorted(twins[m])[:3]}...) and touches GL"
    for m in ("hairpass.shading", "comp.nodes.relight"):   # the comp's relight re-shades with no GL behind it
        top = _graph(top_level_only=True)
        assert not _reach(top, m) & GL, f"{m} reaches GL-facing code: {sorted(_reach(top, m) & GL)}"


def _long_functions():
    for m, path in MODULES.items():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = node.end_lineno - node.lineno + 1
                if n > MAX_LINES:
                    yield m, node, n


@pytest.mark.parametrize("module", sorted(PACKAGES))
def test_no_long_function_without_a_reason(module):
    bad = [f"{m}.{f.name} ({n} lines)" for m, f, n in _long_functions() if m.split(".")[0] == module
           and "one function on purpose" not in " ".join((ast.get_docstring(f) or "").split())]
    assert bad == [], f"functions over {MAX_LINES} lines without a reason in their docstring: {bad}"
