"""The node graph: nodes with named inputs and typed parameters, checking, and pull evaluation.

Evaluation pulls from the output: a node asks its inputs for the region it needs, at the frame and
proxy scale asked for. Every (node, request) has a content hash made of the node's type, its
parameters, the request (frame, region, proxy), what its source is (a Read's file size and mtime)
and its inputs' hashes. Results sit in a bounded LRU cache keyed by that hash, so after one value
changes only the nodes downstream of it are computed again (Gaffer's hash-then-compute). Cached
arrays are made read-only: a node never writes into its inputs.

Strips and threads: a chain of *pointwise* nodes (each output pixel made from the input pixels at the
same place) is computed in horizontal strips of rows, on ``threads`` threads (numpy lets go of the
GIL inside its loops), and the strips are joined at the top of the chain. The nodes the chain stands
on that are not pointwise (a Read, a Blur) are computed first, whole, and each strip takes its rows of
them as views. By default there are two strips per thread (fewer, taller strips measured faster than
cache-sized ones: numpy's cost per call grows with their number, and the arithmetic is bound by
memory bandwidth either way), and none on one thread. The result is the same, bit for bit, as
computing every node on the whole region (a test checks it); the cache then holds strips, each under
its own hash.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import threading
from collections import Counter, OrderedDict
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace
from typing import Any, ClassVar

from hairpass import limits
from hairpass.errors import InputError
from hairpass.param import Param, ParamError

from .image import Box, Planes, crop, full_box, join_rows

NODE_TYPES: dict[str, type["Node"]] = {}


class GraphError(InputError):
    """A graph that cannot run: a cycle, an unknown node type, a missing input, a bad parameter."""


def register(cls):
    """Class decorator: make a node type known by its class name (to files and ``Graph.add``)."""
    NODE_TYPES[cls.__name__] = cls
    return cls


def node_type(name: str, where: str = "") -> type["Node"]:
    from . import nodes  # noqa: F401  (registers every node type; they import this module: not at the top)

    cls = NODE_TYPES.get(name)
    if cls is None:
        raise GraphError(f"{where}unknown node type '{name}'; known types: {', '.join(sorted(NODE_TYPES))}")
    return cls


# --- parameters -------------------------------------------------------------------------------

def check_param(p: Param, v, where: str):
    """``v`` made canonical by its declaration, or a GraphError naming the node and what it must be."""
    try:
        return p.check(v)
    except ParamError:
        raise GraphError(f"{where}parameter '{p.name}' must be {p.describe()}, got {v!r}") from None


def check_size(node: "Node", w: int, h: int, what: str = "a picture of") -> None:
    """Refuse a region or picture of ``w`` × ``h`` over the pixels limit (:mod:`hairpass.limits`) before a
    node allocates it."""
    limits.check("pixels", max(w, 0) * max(h, 0), f"{node.where()}would make {what} {w}x{h} =")


# --- requests and nodes -----------------------------------------------------------------------

@dataclass(frozen=True)
class Request:
    """What is pulled from a node: a frame (None: a still), a region at proxy scale (None: all)."""

    frame: int | None = None
    box: Box | None = None
    proxy: float = 1.0

    def key(self):
        return [self.frame, list(self.box) if self.box else None, self.proxy]


class Node:
    """A node type: subclasses declare ``inputs``, ``optional`` inputs, ``params`` and ``compute``.

    An instance is one node of a graph: its ``name``, its ``params`` (name -> canonical value) and its
    ``inputs`` (input name -> the name of the node that feeds it).
    """

    inputs: ClassVar[tuple[str, ...]] = ("in",)
    optional: ClassVar[tuple[str, ...]] = ()
    params: ClassVar[tuple[Param, ...]] = ()
    cacheable: ClassVar[bool] = True
    #: each output pixel depends only on the input pixels at the same place, every input is pulled with
    #: the request it was given (``request`` is not overridden), and ``compute`` honours ``req.box``:
    #: the graph may compute the node in strips, in parallel
    pointwise: ClassVar[bool] = False
    #: the node makes its whole picture at once (a file read): a region is cut from the whole result,
    #: which is cached once, instead of being computed again for every region
    whole: ClassVar[bool] = False

    def __init__(self, name: str | None = None, inputs: dict | None = None, **params):
        self.name = name
        self.inputs_from: dict[str, str] = {}
        self.values: dict[str, Any] = {p.name: p.default for p in self.params}
        self.set(**params)
        for k, v in (inputs or {}).items():
            self.connect(k, v)

    @property
    def type(self) -> str:
        return type(self).__name__

    def where(self) -> str:
        return f"node '{self.name}' ({self.type}): "

    def set(self, **params) -> "Node":
        """Set parameters, checked against their declarations."""
        decl = {p.name: p for p in self.params}
        for k, v in params.items():
            if k not in decl:
                raise GraphError(f"{self.where()}no parameter '{k}'; it has: {', '.join(decl) or 'none'}")
            self.values[k] = check_param(decl[k], v, self.where())
        return self

    def connect(self, input: str, source) -> "Node":
        if input not in self.inputs:
            raise GraphError(f"{self.where()}no input '{input}'; it has: {', '.join(self.inputs) or 'none'}")
        self.inputs_from[input] = source if isinstance(source, str) else source.name
        return self

    def __getitem__(self, k):
        return self.values[k]

    def apply(self, frame: int | None = None, **inputs: Planes) -> Planes:
        """This node on in-memory streams, outside any graph (``in_=`` for the input ``in``)."""
        given = {k.rstrip("_"): v for k, v in inputs.items()}
        for k in self.inputs:
            if k not in given and k not in self.optional:
                raise GraphError(f"{self.where()}input '{k}' is not given")
        return self.compute(Request(frame), {k: given.get(k) for k in self.inputs})

    # --- what subclasses provide ---
    def request(self, input: str, req: Request) -> Request:
        """What this node pulls from ``input`` to answer ``req`` (default: the same)."""
        return req

    def source_key(self, req: Request) -> str:
        """Anything outside the graph that the result depends on (a file's size and mtime)."""
        return ""

    def compute(self, req: Request, inputs: dict[str, Planes | None]) -> Planes:
        raise NotImplementedError

    # --- helpers for subclasses ---
    def same_size(self, *planes: Planes | None) -> None:
        ps = [p for p in planes if p is not None]
        for p in ps[1:]:
            if p.format != ps[0].format or p.box != ps[0].box:
                raise GraphError(f"{self.where()}inputs differ in size ({ps[0].format[0]}×{ps[0].format[1]} "
                                 f"and {p.format[0]}×{p.format[1]}); Resize or Crop one of them")


# --- the cache --------------------------------------------------------------------------------

class Cache:
    """A least-recently-used map from content hash to result, bounded in bytes.

    Besides the bound, each slot (a node for one frame, region and proxy) keeps only its last
    ``versions`` results: tweaking a value back and forth stays instant, while the results of
    values long gone are freed at once — their memory is then reused by the next result, which in
    numpy is several times cheaper than touching fresh pages.
    """

    def __init__(self, max_bytes: int = 2 << 30, versions: int = 2):
        self.max_bytes = max_bytes
        self.versions = versions
        self._d: OrderedDict[str, tuple[Planes, int]] = OrderedDict()
        self._slots: dict = {}     # slot -> its keys, least recently used first
        self._slot_of: dict = {}   # key -> slot
        self.bytes = 0
        self.hits = 0
        self.misses = 0
        self._lock = threading.RLock()  # strips are computed on several threads

    def get(self, key: str) -> Planes | None:
        with self._lock:
            return self._get(key)

    def _get(self, key: str) -> Planes | None:
        e = self._d.get(key)
        if e is None:
            self.misses += 1
            return None
        self._d.move_to_end(key)
        keys = self._slots.get(self._slot_of.get(key))
        if keys is not None:  # the slot's versions are kept in order of use too
            keys.remove(key)
            keys.append(key)
        self.hits += 1
        return e[0]

    def put(self, key: str, value: Planes, nbytes: int, slot=None) -> None:
        with self._lock:
            self._put(key, value, nbytes, slot)

    def _put(self, key: str, value: Planes, nbytes: int, slot=None) -> None:
        if key in self._d or nbytes > self.max_bytes:
            return
        for a in value.layers.values():
            a.flags.writeable = False
        self._d[key] = (value, nbytes)
        self.bytes += nbytes
        if slot is not None:
            keys = self._slots.setdefault(slot, [])
            keys.append(key)
            self._slot_of[key] = slot
            while len(keys) > self.versions:
                self._drop(keys.pop(0))
        while self.bytes > self.max_bytes:
            self._drop(next(iter(self._d)))

    def _drop(self, key: str) -> None:
        e = self._d.pop(key, None)
        if e is not None:
            self.bytes -= e[1]
        slot = self._slot_of.pop(key, None)
        if slot is not None and key in self._slots.get(slot, ()):
            self._slots[slot].remove(key)

    def clear(self) -> None:
        with self._lock:
            self._d.clear()
            self._slots.clear()
            self._slot_of.clear()
            self.bytes = 0

    def __len__(self):
        return len(self._d)


# --- the graph --------------------------------------------------------------------------------

#: strips of a pointwise chain per thread (when ``strip_rows`` is not given)
STRIPS_PER_THREAD = 2
#: the longest chain of inputs a graph may have (pulling and hashing recurse along it)
MAX_DEPTH = 200


class Graph:
    """Named nodes and the name of the output node. Build with :meth:`add`; run with :meth:`evaluate`.

    ``threads``: how many strips are computed at once (default: the machine's cores); ``strip_rows``:
    the strips' height (default: ``STRIPS_PER_THREAD`` strips per thread, none on one thread; 0: no
    strips, every node on the whole region).
    """

    def __init__(self, cache: Cache | None = None, threads: int | None = None, strip_rows: int | None = None):
        self.nodes: dict[str, Node] = {}
        self.output: str | None = None
        self.cache = cache if cache is not None else Cache()
        self.computed: Counter = Counter()  # node name -> times computed (not served by the cache)
        self.threads = threads if threads is not None else (os.cpu_count() or 1)
        self.strip_rows = strip_rows
        self._lock = threading.Lock()

    def add(self, node, name: str | None = None, inputs: dict | None = None, **params) -> Node:
        """Add a node: an instance, a Node subclass or a type name, with its inputs and parameters.

        Returns the node (its ``name`` is made unique from the type when not given). The last node
        added becomes the output unless :attr:`output` is set.
        """
        if isinstance(node, str):
            node = node_type(node)
        if isinstance(node, type):
            node = node(name, inputs, **params)
        else:
            if name is not None:
                node.name = name
            node.set(**params)
            for k, v in (inputs or {}).items():
                node.connect(k, v)
        if node.name is None:
            i = 1
            while f"{node.type.lower()}{i}" in self.nodes:
                i += 1
            node.name = f"{node.type.lower()}{i}"
        if node.name in self.nodes:
            raise GraphError(f"{node.where()}the graph already has a node of that name")
        self.nodes[node.name] = node
        self.output = node.name
        return node

    def insert(self, node, after: str, input: str = "in", **kw) -> Node:
        """Add ``node`` fed by ``after`` and make every node that read ``after`` read it instead.

        (How a Relight or a Grade goes between the Read and the tree of a preset.) The output stays.
        """
        output = self.output
        consumers = [(n, k) for n in self.nodes.values() for k, src in n.inputs_from.items() if src == after]
        new = self.add(node, inputs={input: after}, **kw)
        for n, k in consumers:
            n.inputs_from[k] = new.name
        self.output = new.name if output == after else output
        return new

    def writes(self) -> list[str]:
        """The Write nodes, in the order they were added."""
        return [n.name for n in self.nodes.values() if type(n).__name__ == "Write"]

    def __getitem__(self, name: str) -> Node:
        try:
            return self.nodes[name]
        except KeyError:
            raise GraphError(f"no node '{name}' in the graph") from None

    def check(self, output: str | None = None) -> list[str]:
        """Check the graph feeding ``output`` (default: the graph's output, else every node).

        Raises GraphError naming the node for an unknown parameter, a bad value, a missing or dangling
        input, or a cycle. Returns the nodes in evaluation order (inputs first).
        """
        roots = [output or self.output] if (output or self.output) else list(self.nodes)
        for r in roots:
            if r not in self.nodes:
                raise GraphError(f"the output node '{r}' is not in the graph")
        order: list[str] = []
        state: dict[str, int] = {}  # 1 on the path being walked, 2 done
        depth: dict[str, int] = {}  # the longest chain of inputs under a node, itself included

        def enter(name):
            node = self.nodes[name]
            state[name] = 1
            for p in node.params:
                node.values[p.name] = check_param(p, node.values.get(p.name, p.default), node.where())
            srcs = []
            for inp in node.inputs:
                src = node.inputs_from.get(inp)
                if src is None:
                    if inp not in node.optional:
                        raise GraphError(f"{node.where()}input '{inp}' is not connected")
                    continue
                if src not in self.nodes:
                    raise GraphError(f"{node.where()}input '{inp}' comes from '{src}', which is not in the graph")
                srcs.append(src)
            return iter(srcs)

        # depth first, without recursion (a file may chain any number of nodes), inputs before users
        for r in roots:
            if state.get(r) == 2:
                continue
            path, stack = [r], [enter(r)]
            while stack:
                src = next(stack[-1], None)
                if src is None:
                    name = path.pop()
                    stack.pop()
                    state[name] = 2
                    node = self.nodes[name]
                    depth[name] = 1 + max((depth[s] for s in node.inputs_from.values() if s in depth), default=0)
                    if depth[name] > MAX_DEPTH:
                        raise GraphError(f"{node.where()}{depth[name]} nodes deep: a chain of inputs longer than "
                                         f"{MAX_DEPTH} nodes is refused (evaluation recurses along it); "
                                         "combine nodes, e.g. a sum of many layers as a tree of Adds")
                    order.append(name)
                elif state.get(src) == 1:
                    cycle = path[path.index(src):] + [src]
                    raise GraphError(f"node '{src}': the graph has a cycle: {' -> '.join(cycle)}")
                elif state.get(src) != 2:
                    path.append(src)
                    stack.append(enter(src))
        return order

    # --- hashing and evaluation ---
    def _request(self, roi, proxy) -> Request:
        box = None
        if roi is not None:
            x0, y0, x1, y1 = roi
            box = (math.floor(x0 * proxy), math.floor(y0 * proxy), math.ceil(x1 * proxy), math.ceil(y1 * proxy))
        return Request(None, box, float(proxy))

    def hash(self, name: str | None = None, frame: int | None = None, roi=None, proxy: float = 1.0) -> str:
        """The content hash of a node's result for that frame, region (full-size pixels) and proxy."""
        name = name or self.output
        self.check(name)
        req = self._request(roi, proxy)
        return self._hash(name, Request(frame, req.box, req.proxy), {})

    def _hash(self, name: str, req: Request, memo: dict) -> str:
        k = (name, req)
        if k in memo:
            return memo[k]
        node = self.nodes[name]
        h = hashlib.sha256()
        h.update(json.dumps([node.type, [[p.name, node.values[p.name]] for p in node.params],
                             req.key(), node.source_key(req)]).encode())
        for inp in node.inputs:
            src = node.inputs_from.get(inp)
            if src is not None:
                h.update(inp.encode() + b"\0" + self._hash(src, node.request(inp, req), memo).encode())
        memo[k] = h.hexdigest()
        return memo[k]

    def evaluate(self, name: str | None = None, frame: int | None = None, roi=None,
                 proxy: float = 1.0) -> Planes:
        """Pull a node's result (default: the output node).

        ``roi``: (x0, y0, x1, y1) in full-size pixels, row 0 at the top; ``proxy``: a scale in (0, 1]
        for a quick look (spatial parameters scale with it).
        """
        name = name or self.output
        if not name:
            raise GraphError("the graph has no output node: name one (Graph.output, or the file's 'output')")
        if not (0 < proxy <= 1):
            raise GraphError(f"proxy {proxy} must be in (0, 1]")
        self.check(name)
        req = self._request(roi, proxy)
        return self._pull(name, Request(frame, req.box, req.proxy), {}, {})

    def _pull(self, name: str, req: Request, hashes: dict, memo: dict, strip: Request | None = None) -> Planes:
        """``strip``: the request this one is a strip of (None outside a strip)."""
        node = self.nodes[name]
        if strip is not None and not node.pointwise:
            # below a strip: the node as the unsplit chain pulls it, then this strip's rows of it
            return crop(self._pull(name, strip, hashes, memo), req.box)
        if node.whole and req.box is not None:
            whole = self._pull(name, replace(req, box=None), hashes, memo)
            return crop(whole, req.box)
        if req.box is not None:
            check_size(node, req.box[2] - req.box[0], req.box[3] - req.box[1], "a region of")
        key = self._hash(name, req, hashes)
        if key in memo:
            return memo[key]
        if strip is None and node.pointwise and (self.strip_rows or (self.strip_rows is None and self.threads > 1)):
            out = self._pull_strips(name, req, hashes, memo)
            if out is not None:
                memo[key] = out
                return out
        out = self.cache.get(key) if node.cacheable else None
        if out is None:
            inputs = {}
            for inp in node.inputs:
                src = node.inputs_from.get(inp)
                inputs[inp] = None if src is None else self._pull(src, node.request(inp, req), hashes, memo, strip)
            out = node.compute(req, inputs)
            with self._lock:
                self.computed[name] += 1
            if node.cacheable:
                self.cache.put(key, out, out.nbytes_new(inputs.values()), slot=(name, req))
        memo[key] = out
        return out

    def _pull_strips(self, name: str, req: Request, hashes: dict, memo: dict) -> Planes | None:
        """The pointwise chain ending at ``name`` in strips of rows (None if the region is one strip)."""
        # what the chain stands on (not pointwise), computed first, whole, so the strips share it
        below, seen, todo = [], set(), [name]
        while todo:
            n = todo.pop()
            for src in self.nodes[n].inputs_from.values():
                if src in seen:
                    continue
                seen.add(src)
                (todo if self.nodes[src].pointwise else below).append(src)
        for n in below:
            self._pull(n, req, hashes, memo)
        box = req.box
        if box is None:
            fmt = self._format(name, req, hashes, memo)
            if fmt is None:
                return None
            box = full_box(fmt)
        x0, y0, x1, y1 = box
        step = self.strip_rows or -(-(y1 - y0) // (STRIPS_PER_THREAD * self.threads))
        if y1 - y0 <= step:
            return None
        reqs = [replace(req, box=(x0, r, x1, min(r + step, y1))) for r in range(y0, y1, step)]
        pull = lambda r: self._pull(name, r, hashes, memo, strip=req)
        if self.threads > 1:
            with ThreadPoolExecutor(min(self.threads, len(reqs))) as pool:
                parts = list(pool.map(pull, reqs))
        else:
            parts = [pull(r) for r in reqs]
        out = join_rows(parts)
        for a in out.layers.values():  # as read-only as the cached strips it is made of
            a.flags.writeable = False
        return out

    def _format(self, name: str, req: Request, hashes: dict, memo: dict):
        """The picture size a pointwise chain makes: that of what it stands on (None: only sources)."""
        for src in self.nodes[name].inputs_from.values():
            if self.nodes[src].pointwise:
                fmt = self._format(src, req, hashes, memo)
                if fmt is not None:
                    return fmt
            else:
                return self._pull(src, req, hashes, memo).format
        return None

    def __eq__(self, other):
        from .fileformat import to_dict   # fileformat imports this module

        return isinstance(other, Graph) and to_dict(self) == to_dict(other)
