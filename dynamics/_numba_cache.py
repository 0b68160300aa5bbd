"""Where numba caches armgym's compiled kernels: one directory per machine (node).

Imported by :mod:`armgym.dynamics` before numba is. Unless ``NUMBA_CACHE_DIR`` is set, kernels
are cached under ``$XDG_CACHE_HOME/armgym/numba/<hostname>`` (``~/.cache`` by default), so the
nodes of a cluster that share a home directory never write the same cache files, and every
process on one node (a sweep's concurrent trials included) shares its compilations. Numba
writes cache files under temporary names and renames them, so concurrent writers on one node
are safe. A cache directory that cannot be created falls back to the temporary directory.
Setting it here moves the cache of any other numba code in the same process too (set
``NUMBA_CACHE_DIR`` yourself to choose).
"""

from __future__ import annotations

import os
import socket
import tempfile
from pathlib import Path


def node_cache_dir() -> Path:
    """The per-node cache directory (created), ``NUMBA_CACHE_DIR`` itself when that is set."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return Path(os.environ["NUMBA_CACHE_DIR"])
    host = socket.gethostname() or "localhost"
    roots = [Path(tempfile.gettempdir()) / f"armgym-{os.getuid()}"]
    try:
        roots.insert(0, Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"))
    except RuntimeError:  # no HOME and no passwd entry: the temporary directory only
        pass
    for root in roots:
        path = root / "armgym" / "numba" / host
        try:
            path.mkdir(parents=True, exist_ok=True)
        except OSError:
            continue
        if os.access(path, os.W_OK):
            return path
    return Path(tempfile.mkdtemp(prefix="armgym-numba-"))


os.environ["NUMBA_CACHE_DIR"] = str(node_cache_dir())
