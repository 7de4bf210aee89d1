"""A built wheel holds every package and finds the bundled mechanisms by name."""

from __future__ import annotations

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    command = [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(out), str(ROOT)]
    subprocess.run(command, check=True, capture_output=True, timeout=300)
    (path,) = out.glob("topo_linkage-*.whl")
    return path


def test_wheel_contains_every_module_and_data_file(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    tracked = subprocess.run(["git", "ls-files", "topo", "solvers", "hardware", "mechanisms"], cwd=ROOT,
                             capture_output=True, text=True, check=True).stdout.split()
    wanted = {f for f in tracked if f.endswith((".py", ".yaml", ".ino", ".c", ".html", ".js", ".css"))}
    assert wanted and wanted <= names, sorted(wanted - names)


def test_wheel_install_finds_bundled_mechanisms(wheel, tmp_path):
    target = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(target),
                    str(wheel)], check=True, capture_output=True, timeout=300)
    env = dict(os.environ, PYTHONPATH=str(target))
    code = ("import topo, mechanisms, sys; from topo.cli import main; "
            "assert mechanisms.__file__.startswith(sys.argv[1]), mechanisms.__file__; "
            "sys.exit(main(['analyze', 'lizard', '--json']))")
    done = subprocess.run([sys.executable, "-c", code, str(target)], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert '"grubler": 4' in done.stdout
