"""Numbers as text files write them: ``-1.5``, ``2e-3``, ``nan`` and ``inf`` — and nothing Python's
``float`` takes besides (``2_00.0``, Arabic-Indic ``٣``, full-width digits), which no other tool reads
the same way. Readers of OBJ, control files and value files parse with :func:`strict_float`, then refuse
what is not finite where geometry needs finite numbers.
"""

from __future__ import annotations

import re

FLOAT = re.compile(r"[-+]?(?:(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?|inf(?:inity)?|nan)",
                   re.IGNORECASE | re.ASCII)
INT = re.compile(r"[-+]?[0-9]+", re.ASCII)


def strict_float(text: str) -> float:
    """``float(text)`` for plain decimal text only; ValueError otherwise."""
    if not FLOAT.fullmatch(text):
        raise ValueError(f"not a plain decimal number: {text!r}")
    return float(text)


def strict_int(text: str) -> int:
    """``int(text)`` for plain decimal digits only; ValueError otherwise."""
    if not INT.fullmatch(text):
        raise ValueError(f"not a plain decimal integer: {text!r}")
    return int(text)
