"""hairpass: short hair and fur, from groom to composite (after Keating 2007).

Data flow (``shared/DESIGN.md``)::

    skin OBJ ─ groom ─► ControlHairs ─ interpolate (gerrycurl) ─► Hairs ─ render ─► passes EXR ─ comp ─► final
"""

__version__ = "0.1.0"
