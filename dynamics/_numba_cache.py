"""Where numba caches armgym's compiled kernels: one directory per machine (node) and per content
of the kernels' sources.

Imported by :mod:`armgym.dynamics` before its kernels are defined (and, where numba was imported
before armgym, its settings are updated too). Unless ``NUMBA_CACHE_DIR`` is set, kernels are cached
under ``$XDG_CACHE_HOME/armgym/numba/<hostname>/<key>`` (``~/.cache`` by default):

- ``<hostname>``: the nodes of a cluster that share a home directory never write the same cache
  files, and every process on one node (a sweep's concurrent trials included) shares its
  compilations. Numba writes cache files under temporary names and renames them, so concurrent
  writers on one node are safe.
- ``<key>``: a hash of the numba version and of the text of every file in
  :data:`KERNEL_SOURCES`. Numba checks only the stamp (mtime, size) of the file that defines a
  kernel, so a kernel that reads constants from another module (the named layouts of
  :mod:`armgym.dynamics.layout`) would be loaded stale after that module changed, and would
  read wrong offsets. A changed source gives a new key, so a fresh directory.

Every change of a kernel source leaves the old key's directory behind: :func:`prune` (``python -m
armgym.dynamics.warmup --prune``) removes this node's directories of other keys.

A cache directory that cannot be created falls back to the temporary directory. Setting it here
moves the cache of any other numba code in the same process too (set ``NUMBA_CACHE_DIR``
yourself to choose; it is then used as given, without the key).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import socket
import sys
import tempfile
from collections.abc import Iterable
from importlib import metadata
from pathlib import Path

#: the files (relative to ``armgym/dynamics``) whose text the compiled kernels depend on: every
#: module of ``kernels`` and the layouts they import constants from; a test checks that every
#: armgym module a compiled module imports is listed
KERNEL_SOURCES = (
    "layout.py",
    *sorted(f"kernels/{p.name}" for p in (Path(__file__).parent / "kernels").glob("*.py")),
)


_KEY_LENGTH = 16  # hex digits of a key (source_key)


def source_key(paths: Iterable[Path], salt: str = "") -> str:
    """A short hash of ``salt`` and the bytes of each file in ``paths`` (in the order given)."""
    digest = hashlib.sha256(salt.encode())
    for path in paths:
        data = Path(path).read_bytes()
        digest.update(len(data).to_bytes(8, "little"))
        digest.update(data)
    return digest.hexdigest()[:_KEY_LENGTH]


def kernel_key() -> str:
    """The key of this installation's kernels: numba's version and :data:`KERNEL_SOURCES`."""
    here = Path(__file__).parent
    try:
        numba_version = metadata.version("numba")
    except metadata.PackageNotFoundError:  # numba is a dependency; the import fails later anyway
        numba_version = "?"
    return source_key((here / name for name in KERNEL_SOURCES), salt=f"numba {numba_version}")


def node_cache_dir(key: str | None = None) -> Path:
    """The cache directory for ``key`` (default :func:`kernel_key`) on this node, created;
    ``NUMBA_CACHE_DIR`` itself when that is set."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return Path(os.environ["NUMBA_CACHE_DIR"])
    key = kernel_key() if key is None else key
    host = socket.gethostname() or "localhost"
    roots = [Path(tempfile.gettempdir()) / f"armgym-{os.getuid()}"]
    try:
        roots.insert(0, Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"))
    except RuntimeError:  # no HOME and no passwd entry: the temporary directory only
        pass
    for root in roots:
        path = root / "armgym" / "numba" / host / key
        try:
            path.mkdir(parents=True, exist_ok=True)
        except OSError:
            continue
        if os.access(path, os.W_OK):
            return path
    return Path(tempfile.mkdtemp(prefix="armgym-numba-"))


def _is_key(name: str) -> bool:
    return len(name) == _KEY_LENGTH and all(c in "0123456789abcdef" for c in name)


def stale_cache_dirs(current: Path | None = None) -> list[Path]:
    """This node's cache directories of other keys (older or newer kernels or numba) beside
    ``current`` (default: the one this process uses). None when ``current`` is not one of
    armgym's keyed directories (``NUMBA_CACHE_DIR`` chosen by hand)."""
    current = Path(os.environ["NUMBA_CACHE_DIR"]) if current is None else Path(current)
    host = current.parent
    if not (_is_key(current.name) and host.parent.name == "numba" and host.parent.parent.name == "armgym"):
        return []
    return sorted(p for p in host.iterdir() if p.is_dir() and p.name != current.name and _is_key(p.name))


def prune(current: Path | None = None) -> tuple[int, int]:
    """Remove :func:`stale_cache_dirs`; returns (directories removed, bytes freed). No process
    may be using them: run it when no other armgym version runs on this node."""
    stale = stale_cache_dirs(current)
    freed = sum(f.stat().st_size for d in stale for f in d.rglob("*") if f.is_file())
    for d in stale:
        shutil.rmtree(d)
    return len(stale), freed


os.environ["NUMBA_CACHE_DIR"] = str(node_cache_dir())
if "numba.core.config" in sys.modules:  # numba was imported first and has read its settings:
    # without this its kernels would be cached beside their sources, checked by stamp only (stale)
    sys.modules["numba.core.config"].CACHE_DIR = os.environ["NUMBA_CACHE_DIR"]
