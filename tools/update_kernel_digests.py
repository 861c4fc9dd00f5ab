"""Rewrite the source digests the compiled kernels record (``python
tools/update_kernel_digests.py``).

numba's on-disk cache notices a change in a kernel's own file, not in the functions and
constants it takes from another module.  So ``chasebook/kernels/jitmath.py`` records the SHA-256 of
``chasebook/base/detmath.py`` (``DETMATH_DIGEST``) and each kernel module records that of both
files (``MATH_DIGEST``); ``tests/test_detmath.py`` fails when one is stale.  Run this after editing
either file: it rewrites the strings in order, which also re-stamps the files and so invalidates
their caches.
"""

from __future__ import annotations

import hashlib
import re
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "chasebook"
KERNELS = ("kernels.search", "kernels.update", "kernels.world")


def digest(*names: str) -> str:
    """SHA-256 over the source files of the named modules, in order (as
    ``chasebook.kernels.jitmath.source_digest``)."""
    h = hashlib.sha256()
    for name in names:
        h.update((PACKAGE / (name.replace(".", "/") + ".py")).read_bytes())
    return h.hexdigest()


def rewrite(name: str, variable: str, value: str) -> bool:
    """Set ``variable = "<value>"`` in module ``name``; True if the file changed."""
    path = PACKAGE / (name.replace(".", "/") + ".py")
    text = path.read_text()
    new, count = re.subn(rf'^{variable} = "[0-9a-f]*"', f'{variable} = "{value}"', text,
                         count=1, flags=re.M)
    if count != 1:
        raise SystemExit(f"{path}: no line '{variable} = \"...\"' to rewrite")
    if new != text:
        path.write_text(new)
    return new != text


def main() -> int:
    changed = ["kernels.jitmath.DETMATH_DIGEST"] if rewrite(
        "kernels.jitmath", "DETMATH_DIGEST", digest("base.detmath")) else []
    both = digest("base.detmath", "kernels.jitmath")
    changed += [f"{k}.MATH_DIGEST" for k in KERNELS if rewrite(k, "MATH_DIGEST", both)]
    print("updated: " + ", ".join(changed) if changed else "all digests current")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
