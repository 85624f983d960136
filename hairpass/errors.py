"""The exception hierarchy. The command line turns any of these into one line and a non-zero exit."""


class HairpassError(Exception):
    """Base of every error hairpass raises on purpose."""


class InputError(HairpassError):
    """Bad input: a file that is missing, unreadable or malformed, a bad key or value.

    The message names the file (and line where there is one), the problem and, where it can, the fix.
    ``key``: the TOML key it is about, as a tuple of table names and the key (``("camera", "fov")``;
    a light's is ``("light", name, key)``), so that a reader of the text can add the key's line.
    """

    def __init__(self, message: str, path=None, line: int | None = None, key: tuple | None = None):
        # one line whatever the file held (a value with a line break, a library's long message)
        message = str(message).replace("\r", "\\r").replace("\n", "\\n")
        where = ""
        if path is not None:
            where = f"{path}"
            if line is not None:
                where += f":{line}"
            where += ": "
        super().__init__(where + message)
        self.message = message
        self.path = path
        self.line = line
        self.key = key

    def at(self, path=None, line: int | None = None) -> "InputError":
        """The same error placed in ``path`` (where it names none) and at ``line``."""
        e = type(self)(self.message, self.path if self.path is not None else path,
                       self.line if self.line is not None else line, self.key)
        return e


class OutputError(HairpassError, OSError):
    """An output could not be written (a full disk, no permission): the message names the file and
    says that the file already there, if any, is untouched. Also an OSError, for callers that catch those."""

    def __str__(self):
        return str(self.args[0]) if self.args else ""


class GLUnavailable(HairpassError):
    """No usable OpenGL context (EGL missing, or the driver is too old)."""


class JitUnavailable(HairpassError):
    """Dr.Jit's LLVM backend cannot be used (no libLLVM >= 16)."""


class RenderError(HairpassError):
    """A render failed (shader compile, out of memory, ...)."""
