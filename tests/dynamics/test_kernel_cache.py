"""The numba cache is keyed by the kernels' sources, so a changed constants module never loads a
stale kernel (armgym.dynamics._numba_cache)."""

from __future__ import annotations

import ast
import os
import subprocess
import sys
import textwrap
from pathlib import Path

from armgym.dynamics import _numba_cache
from armgym.dynamics._numba_cache import KERNEL_SOURCES, kernel_key, source_key

DYNAMICS = Path(_numba_cache.__file__).parent


def _armgym_imports(path: Path) -> set[str]:
    """The armgym.dynamics modules a file imports from, as paths relative to armgym/dynamics."""
    tree = ast.parse(path.read_text())
    return {
        node.module.removeprefix("armgym.dynamics.").replace(".", "/") + ".py"
        for node in ast.walk(tree)
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("armgym.dynamics.")
    }


def test_every_compiled_module_and_what_it_imports_is_a_kernel_source():
    compiled = {
        str(p.relative_to(DYNAMICS)) for p in DYNAMICS.rglob("*.py") if "from numba import" in p.read_text()
    }
    assert {"kernels/drivers.py", "kernels/kinematics.py"} <= compiled
    assert compiled <= set(KERNEL_SOURCES)
    for name in compiled:
        for module in _armgym_imports(DYNAMICS / name):
            assert module in KERNEL_SOURCES, f"{name} imports {module}, not in KERNEL_SOURCES"


def test_the_key_changes_with_any_kernel_source_and_the_cache_dir_carries_it(tmp_path):
    a, b = tmp_path / "a.py", tmp_path / "b.py"
    a.write_text("X = 1\n")
    b.write_text("Y = 2\n")
    key = source_key([a, b])
    assert source_key([a, b]) == key
    b.write_text("Y = 3\n")
    assert source_key([a, b]) != key
    assert source_key([a, b], salt="numba 0.1") != source_key([a, b], salt="numba 0.2")
    assert Path(os.environ["NUMBA_CACHE_DIR"]).name == kernel_key()


def test_numba_imported_before_armgym_caches_the_kernels_under_the_key_too(tmp_path):
    """A script that imports numba first: numba has read its settings (no cache folder), and
    without armgym setting it in numba's config too, the kernels would be cached beside their
    sources, where numba checks only each file's stamp: after a change in a module they inline
    from, they were loaded stale (this session's measurements ran old kernels so)."""
    code = (
        "import numba\n"
        "from numba.core import config\n"
        "assert not config.CACHE_DIR\n"
        "import armgym.dynamics\n"
        "from armgym.dynamics import _numba_cache, kernels\n"
        "print(config.CACHE_DIR)\n"
        "print(kernels.FORWARD_DYNAMICS.serial._cache._cache_path)\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["XDG_CACHE_HOME"] = str(tmp_path)
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    cache_dir, kernel_path = out.stdout.split()
    assert Path(cache_dir).name == kernel_key() and Path(cache_dir).is_relative_to(tmp_path)
    assert Path(kernel_path).is_relative_to(cache_dir)


KERNEL = """\
from numba import njit

from kpkg.consts import OFFSET


@njit(cache=True)
def read():
    return OFFSET
"""


def _run(root: Path, cache: Path) -> int:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache), "PYTHONPATH": str(root)}
    code = "from kpkg.kern import read; print(read())"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    return int(out.stdout)


def test_a_changed_constants_module_recompiles_under_the_key_and_is_stale_without_it(tmp_path):
    pkg = tmp_path / "src" / "kpkg"
    pkg.mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "kern.py").write_text(textwrap.dedent(KERNEL))
    consts = pkg / "consts.py"
    sources = [pkg / "kern.py", consts]

    def keyed() -> Path:
        return tmp_path / "keyed" / source_key(sources)

    consts.write_text("OFFSET = 1\n")
    assert _run(tmp_path / "src", keyed()) == 1
    assert _run(tmp_path / "src", tmp_path / "plain") == 1
    consts.write_text("OFFSET = 2\n")  # the kernel's own file, and so numba's stamp, unchanged
    assert _run(tmp_path / "src", keyed()) == 2
    # what the key prevents: numba alone loads the kernel compiled with the old constant
    assert _run(tmp_path / "src", tmp_path / "plain") == 1


def _cache_tree(root: Path) -> tuple[Path, Path]:
    """A node's cache folder as armgym lays it out: the current key, a stale one holding a kernel
    file, and what is not a key (a folder with another name, a file)."""
    host = root / "armgym" / "numba" / "node"
    current, stale = host / "0123456789abcdef", host / "fedcba9876543210"
    for d in (current, stale, host / "notes", host / "0123"):
        d.mkdir(parents=True)
    (stale / "kernels_x").mkdir()
    (stale / "kernels_x" / "drivers.f-1.py311.1.nbc").write_bytes(b"x" * 1000)
    (host / "abcdefabcdefabcd").write_text("a file, not a folder")
    return current, stale


def test_prune_removes_only_the_other_keys_of_this_node(tmp_path):
    current, stale = _cache_tree(tmp_path)
    assert _numba_cache.stale_cache_dirs(current) == [stale]
    assert _numba_cache.prune(current) == (1, 1000)
    assert not stale.exists()
    left = sorted(p.name for p in current.parent.iterdir())
    assert left == ["0123", "0123456789abcdef", "abcdefabcdefabcd", "notes"]
    assert _numba_cache.prune(current) == (0, 0)


def test_prune_leaves_a_cache_folder_chosen_by_hand_alone(tmp_path):
    _, stale = _cache_tree(tmp_path)
    chosen = tmp_path / "my-numba-cache"  # NUMBA_CACHE_DIR set by hand: no keyed siblings
    chosen.mkdir()
    assert _numba_cache.stale_cache_dirs(chosen) == []
    assert _numba_cache.stale_cache_dirs(stale.parent / "notes") == []  # not a key: not armgym's
    assert _numba_cache.prune(chosen) == (0, 0) and stale.exists()


def test_the_warm_up_prunes_on_request(tmp_path, monkeypatch, capsys):
    from armgym.dynamics import warmup

    current, stale = _cache_tree(tmp_path)
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(current))  # what the prune reads (numba's own is set)
    assert warmup.main(["--prune", "--processes", "1"]) == 0
    assert not stale.exists() and current.exists()
    assert "removed 1 stale kernel cache folders" in capsys.readouterr().out
