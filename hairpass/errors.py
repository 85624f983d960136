"""The exception hierarchy. The command line turns any of these into one line and a non-zero exit."""


class HairpassError(Exception):
    """Base of every error hairpass raises on purpose."""


class InputError(HairpassError):
    """Bad input: a file that is missing, unreadable or malformed, a bad key or value.

    The message names the file (and line where there is one), the problem and, where it can, the fix.
    """

    def __init__(self, message: str, path=None, line: int | None = None):
        where = ""
        if path is not None:
            where = f"{path}"
            if line is not None:
                where += f":{line}"
            where += ": "
        super().__init__(where + message)
        self.path = path
        self.line = line


class GLUnavailable(HairpassError):
    """No usable OpenGL context (EGL missing, or the driver is too old)."""


class JitUnavailable(HairpassError):
    """Dr.Jit's LLVM backend cannot be used (no libLLVM >= 16)."""


class RenderError(HairpassError):
    """A render failed (shader compile, out of memory, ...)."""
