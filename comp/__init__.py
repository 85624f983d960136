"""comp: the node-graph compositor for hairpass passes (thesis §6.5).

    from comp import Graph, presets, run
    g = presets.shake("out.####.exr")          # the Shake tree, lights from the file's layers
    g["bright_key"].set(value=0.3)             # lighten the key light's shadow
    run(g, frames=range(1, 25), output="comp.####.exr")
"""

from .batch import run
from .fileformat import load, loads, save
from .graph import Cache, Graph, GraphError, Node, Param, Request
from .image import Planes

__all__ = ["Cache", "Graph", "GraphError", "Node", "Param", "Planes", "Request", "load", "loads", "run", "save"]
