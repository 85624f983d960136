"""Graph files: declarative JSON. Loading parses data and checks it; it never runs code.

```json
{
  "hairpass_comp": 1,
  "output": "over",
  "nodes": [
    {"name": "read", "type": "Read", "params": {"file": "out.####.exr", "layers": []}, "inputs": {}},
    {"name": "bright_key", "type": "Brightness", "params": {"value": 0.0, "mask_channel": "R"},
     "inputs": {"in": "sum_key", "mask": "shadow_key"}}
  ]
}
```
Every parameter is written out (defaults too), nodes in the order they were added, so that
``save`` → ``load`` → ``save`` gives the same bytes and the same hashes.
"""

from __future__ import annotations

import json
from pathlib import Path

from hairpass.files import read_input, write_text

from .graph import Graph, GraphError, node_type

VERSION = 1


def _jsonable(v):
    return list(v) if isinstance(v, tuple) else v


def to_dict(g: Graph) -> dict:
    return {
        "hairpass_comp": VERSION,
        "output": g.output,
        "nodes": [{"name": n.name, "type": n.type,
                   "params": {p.name: _jsonable(n.values[p.name]) for p in n.params},
                   "inputs": {k: n.inputs_from[k] for k in n.inputs if k in n.inputs_from}}
                  for n in g.nodes.values()],
    }


def dumps(g: Graph) -> str:
    return json.dumps(to_dict(g), indent=2) + "\n"


def save(g: Graph, path) -> None:
    """Write the graph as JSON (atomically)."""
    write_text(path, dumps(g))


def from_dict(d, path=None) -> Graph:
    """A graph from parsed JSON, checked: unknown keys, types, parameters and inputs are errors."""
    def err(msg):
        return GraphError(msg, path)

    if not isinstance(d, dict):
        raise err("a graph file holds one JSON object")
    unknown = set(d) - {"hairpass_comp", "output", "nodes"}
    if unknown:
        raise err(f"unknown key(s) {', '.join(sorted(unknown))}; a graph has hairpass_comp, output, nodes")
    if d.get("hairpass_comp") != VERSION:
        raise err(f"hairpass_comp is {d.get('hairpass_comp')!r}; this version reads graph files of version {VERSION}")
    nodes = d.get("nodes")
    if not isinstance(nodes, list):
        raise err("'nodes' must be a list of node objects")
    g = Graph()
    for i, nd in enumerate(nodes):
        if not isinstance(nd, dict) or not isinstance(nd.get("name"), str) or not isinstance(nd.get("type"), str):
            raise err(f"node #{i + 1} must be an object with a string 'name' and 'type'")
        extra = set(nd) - {"name", "type", "params", "inputs"}
        if extra:
            raise err(f"node '{nd['name']}': unknown key(s) {', '.join(sorted(extra))}")
        params, inputs = nd.get("params", {}), nd.get("inputs", {})
        if not isinstance(params, dict) or not isinstance(inputs, dict) \
                or not all(isinstance(v, str) for v in inputs.values()):
            raise err(f"node '{nd['name']}': 'params' must be an object and 'inputs' an object of node names")
        try:
            cls = node_type(nd["type"], f"node '{nd['name']}': ")
            known = [p.name for p in cls.params]
            unknown = [k for k in params if k not in known]
            if unknown:   # before the call: a parameter called "name" is no keyword clash, just unknown
                raise GraphError(f"node '{nd['name']}' ({cls.__name__}): no parameter '{unknown[0]}'; it has: "
                                 f"{', '.join(known) or 'none'}")
            g.add(cls, nd["name"], inputs, **params)
        except GraphError as e:
            raise err(e.message) from None
    out = d.get("output")
    if out is not None and (not isinstance(out, str) or not out):
        raise err(f"'output' must be a node name, got {out!r}")
    if out is None and not g.nodes:
        raise err("the graph has no nodes: nothing to compute")
    if out is not None:
        g.output = out   # else the last node added, as Graph.add leaves it
    try:
        g.check()
    except GraphError as e:
        raise err(e.message) from None
    return g


def loads(text: str, path=None) -> Graph:
    try:
        d = json.loads(text)
    except json.JSONDecodeError as e:
        raise GraphError(f"not JSON: {e.msg} (column {e.colno})", path, e.lineno) from None
    except RecursionError:
        raise GraphError("not a graph: JSON nested too deeply", path) from None
    except ValueError as e:   # an integer of more digits than Python converts (4300)
        raise GraphError(f"not JSON this reads: {' '.join(str(e).split())[:120]}", path) from None
    return from_dict(d, path)


def load(path) -> Graph:
    path = Path(path)
    try:
        text = read_input(path, "graph file").decode("utf-8")
    except UnicodeDecodeError as e:
        raise GraphError(f"not UTF-8 text (byte {e.start}): a graph file is JSON, UTF-8", path) from None
    return loads(text, path)
