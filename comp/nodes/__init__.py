"""The node types, one module per node or node family; importing this registers them all."""

from . import (brightness, colourspace, constant, crop, filter, grade, io, merge, premult,  # noqa: F401
               relight, shuffle)
