"""Dr.Jit, imported safely.

Dr.Jit's LLVM backend needs LLVM >= 16. Debian's Mesa pulls in libLLVM-15 (and images carry 14);
Dr.Jit takes the first it finds and the process then aborts in code generation
(``LLVM ERROR: Cannot select: ... fmaximum``). So before the first ``import drjit`` we find the newest
libLLVM >= 16 on the machine and point ``DRJIT_LIBLLVM_PATH`` at it. Always import Dr.Jit through
:func:`drjit`, never directly.
"""

from __future__ import annotations

import glob
import os
import re
import sys

from .errors import JitUnavailable

MIN_LLVM = 16
_SEARCH = [
    "/usr/lib/x86_64-linux-gnu",
    "/usr/lib/aarch64-linux-gnu",
    "/usr/lib64",
    "/usr/lib",
    "/usr/local/lib",
    "/opt/homebrew/opt/llvm/lib",
]
_DEBIAN_HINT = "install Debian's libllvm19 (apt-get install libllvm19) or set DRJIT_LIBLLVM_PATH"


def _llvm_major(path: str) -> int | None:
    name = os.path.basename(path)
    m = re.search(r"libLLVM[-.]?(\d+)", name) or re.search(r"libLLVM\.so\.(\d+)", name)
    return int(m.group(1)) if m else None


def find_libllvm() -> str | None:
    """The path of the newest libLLVM >= 16 found on this machine, or None."""
    best: tuple[int, str] | None = None
    for d in _SEARCH:
        for path in glob.glob(os.path.join(d, "libLLVM*.so*")) + glob.glob(os.path.join(d, "llvm-*/lib/libLLVM*.so*")):
            major = _llvm_major(path)
            if major is None or major < MIN_LLVM or not os.path.isfile(path):
                continue
            if best is None or major > best[0]:
                best = (major, os.path.realpath(path))
    return best[1] if best else None


def configure() -> str:
    """Set ``DRJIT_LIBLLVM_PATH`` (unless the user set a good one) and return it."""
    current = os.environ.get("DRJIT_LIBLLVM_PATH")
    if current:
        major = _llvm_major(os.path.realpath(current)) or _llvm_major(current)
        if not os.path.exists(current):
            raise JitUnavailable(f"DRJIT_LIBLLVM_PATH={current} does not exist; {_DEBIAN_HINT}")
        if major is not None and major < MIN_LLVM:
            raise JitUnavailable(f"DRJIT_LIBLLVM_PATH={current} is LLVM {major}; Dr.Jit needs >= {MIN_LLVM}: {_DEBIAN_HINT}")
        return current
    path = find_libllvm()
    if path is None:
        raise JitUnavailable(f"no libLLVM >= {MIN_LLVM} found (Dr.Jit's LLVM backend needs one); {_DEBIAN_HINT}")
    os.environ["DRJIT_LIBLLVM_PATH"] = path
    return path


def drjit():
    """Import and return the ``drjit`` module with a safe LLVM, or raise :class:`JitUnavailable`."""
    if "drjit" not in sys.modules:
        configure()
    import drjit as dr

    if not dr.has_backend(dr.JitBackend.LLVM):
        raise JitUnavailable(f"Dr.Jit's LLVM backend did not start; {_DEBIAN_HINT}")
    return dr
