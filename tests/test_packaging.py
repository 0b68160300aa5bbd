"""The package installs non-editably and works from outside the source tree."""

from __future__ import annotations

import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> Path:
    tmp = tmp_path_factory.mktemp("pkg")
    wheel_dir, target, src = tmp / "wheel", tmp / "site", tmp / "src"
    # build from a copy so that setuptools' build/ folder never lands in the checkout
    skip = shutil.ignore_patterns(".venv", ".git", "build", "runs", "*.egg-info", "__pycache__", ".*_cache")
    shutil.copytree(ROOT, src, ignore=skip)
    pip = [sys.executable, "-m", "pip"]
    subprocess.run(
        [*pip, "wheel", "-q", "--no-deps", "--no-build-isolation", "-w", str(wheel_dir), str(src)],
        check=True,
        cwd=tmp,
    )
    (wheel,) = wheel_dir.glob("armgym-*.whl")
    subprocess.run(
        [*pip, "install", "-q", "--no-deps", "--target", str(target), str(wheel)], check=True, cwd=tmp
    )
    return target


def _run_isolated(target: Path, code: str, cwd: Path) -> subprocess.CompletedProcess:
    """Run ``code`` with only the wheel's install dir and the venv's site-packages on sys.path
    (``-S``: no .pth files, so the editable install of this checkout is invisible)."""
    site = sysconfig.get_paths()["purelib"]
    prelude = (
        f"import sys; sys.path[:0] = [{str(target)!r}, {site!r}]\n"
        f"sys.path = [p for p in sys.path if p not in ('', {str(ROOT)!r})]\n"
    )
    return subprocess.run(
        [sys.executable, "-S", "-c", prelude + code], cwd=cwd, capture_output=True, text=True
    )


def test_wheel_imports_and_reads_yaml_outside_repo(installed, tmp_path):
    code = (
        "import armgym.dynamics as d, armgym.envs, armgym.agents\n"
        "assert d.__file__.startswith(sys.path[0]), d.__file__\n"
        "m = d.load_robot('puma560')\n"
        "from importlib import resources\n"
        "txt = (resources.files('armgym.configs') / 'robots' / 'panda.yaml').read_text()\n"
        "assert 'name: panda' in txt\n"
        "from armgym.agents.sweep_config import load_sweep\n"
        "assert len(load_sweep('benchmark').seeds) >= 5  # sweep files ship as package data\n"
        "print(m.n, sorted(d.library_robots()))\n"
    )
    res = _run_isolated(installed, code, tmp_path)
    assert res.returncode == 0, res.stderr
    assert res.stdout.startswith("6 ")
    assert "two_link_planar" in res.stdout


@pytest.mark.parametrize("name", ["dynamics", "envs", "agents", "configs"])
def test_no_top_level_folder_modules(installed, tmp_path, name):
    res = _run_isolated(installed, f"import {name}", tmp_path)
    assert res.returncode != 0
    assert "ModuleNotFoundError" in res.stderr
    assert not (installed / name).exists()


def test_cli_help():
    res = subprocess.run(
        [sys.executable, "-m", "armgym.agents.cli", "--help"], capture_output=True, text=True
    )
    assert res.returncode == 0
    for cmd in ("speed", "crosscheck", "demo"):
        assert cmd in res.stdout
