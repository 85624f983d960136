"""Shaders are files: ``glsl/NAME.glsl``, loaded by name, with ``#include "file.glsl"`` and ``#define``s.

The loader needs no GL context (it is tested without one). Every included file gets a source-string
number and a ``#line`` directive, so a driver's compile log (``0:12(3): error ...``) is mapped back to
the file and line it came from: see :func:`explain_log`.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

from .errors import RenderError

_INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"\s*$')
_VERSION = re.compile(r"^\s*#\s*version\b")


def shader_dir() -> Path:
    """``glsl/`` beside the package (source tree, editable install) or inside it (wheel)."""
    here = Path(__file__).resolve().parent
    for d in (here / "glsl", here.parent / "glsl"):
        if d.is_dir():
            return d
    raise RenderError(f"shader folder glsl/ not found beside {here}")


@dataclass
class Source:
    """A shader's expanded text and the table of its source-string numbers → file names."""

    text: str
    files: list[str] = field(default_factory=list)


def load(name: str, defines: dict | None = None, root: Path | None = None) -> Source:
    """Expand ``name`` (e.g. ``"ribbon.frag.glsl"``) with its includes; put ``defines`` after ``#version``."""
    root = Path(root) if root is not None else shader_dir()
    files: list[str] = []
    out: list[str] = []
    have_version = False

    def emit(fname: str, stack: tuple[str, ...]):
        nonlocal have_version
        if fname in stack:
            raise RenderError(f"#include cycle: {' -> '.join(stack + (fname,))}")
        path = root / fname
        if not path.is_file():
            where = f" (included from {stack[-1]})" if stack else ""
            raise RenderError(f"shader file {path} not found{where}")
        fid = len(files)
        files.append(fname)
        lines = path.read_text().splitlines()
        if stack:
            out.append(f"#line 1 {fid}")
        for i, line in enumerate(lines, start=1):
            m = _INCLUDE.match(line)
            if m:
                emit(m.group(1), stack + (fname,))
                out.append(f"#line {i + 1} {fid}")
            elif _VERSION.match(line):
                if stack:
                    raise RenderError(f"{fname}:{i}: #version in an included file")
                out.append(line)
                have_version = True
                for k, v in (defines or {}).items():
                    out.append(f"#define {k} {_define_value(v)}")
                out.append(f"#line {i + 1} {fid}")
            else:
                # moderngl expands `#include "x"` itself, even inside comments: defuse what we did not expand
                out.append(line.replace("#include", "# include") if "#include" in line else line)

    emit(name, ())
    if not have_version:
        raise RenderError(f"{name}: the shader has no #version line")
    return Source("\n".join(out) + "\n", files)


def _define_value(v) -> str:
    if isinstance(v, bool):
        return "1" if v else "0"
    if isinstance(v, float):
        return repr(v)
    return str(v)


_LOG_LINE = re.compile(r"^(\d+):(\d+)(\(\d+\))?:")


def explain_log(log: str, files: list[str]) -> str:
    """Rewrite ``0:12(3): error`` (Mesa) or ``0(12) : error`` (NVIDIA) as ``file.glsl:12: error``."""
    out = []
    for line in log.splitlines():
        m = _LOG_LINE.match(line) or re.match(r"^(\d+)\((\d+)\)()\s*:", line)
        if m and int(m.group(1)) < len(files):
            line = f"{files[int(m.group(1))]}:{m.group(2)}:" + line[m.end():]
        out.append(line)
    return "\n".join(out)


def program(ctx, vertex: str | None = None, fragment: str | None = None, geometry: str | None = None,
            defines: dict | None = None, **kwargs):
    """Compile and link a program from shader names; a failure names the stage, file, line and log."""
    stages = {"vertex_shader": vertex, "fragment_shader": fragment, "geometry_shader": geometry}
    sources = {k: load(v, defines) for k, v in stages.items() if v}
    try:
        return ctx.program(**{k: s.text for k, s in sources.items()}, **kwargs)
    except Exception as e:
        raise RenderError(_explain(e, sources)) from e


def compute(ctx, name: str, defines: dict | None = None):
    """Compile a compute shader by name."""
    src = load(name, defines)
    try:
        return ctx.compute_shader(src.text)
    except Exception as e:
        raise RenderError(_explain(e, {"compute_shader": src})) from e


def _explain(e: Exception, sources: dict) -> str:
    msg = str(e)
    for stage, src in sources.items():
        if stage.split("_")[0] in msg.lower() or len(sources) == 1:
            return f"{stage.replace('_', ' ')} ({src.files[0]}) failed to compile:\n{explain_log(msg, src.files)}"
    return "shader program failed:\n" + msg
