"""The node types, one module per node or node family; importing this registers them all."""

from . import (brightness, colourspace, constant, crop, cryptomatte, filter, grade, io, merge,  # noqa: F401
               premult, relight, shuffle)
