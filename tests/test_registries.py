"""The two plug-in registries, solvers and hardware backends, behave alike."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

import hardware
import solvers
from hardware.fake import FakeBackend
from solvers.dyad import DyadRRR
from topo.errors import UnknownNameError


class Rrr(DyadRRR):
    name = "twin-rrr"


class Board(FakeBackend):
    name = "twin"


REGISTRIES = {
    "solvers": (lambda replace=False: solvers.register(Rrr(), replace=replace),
                lambda: solvers.unregister("twin-rrr"), lambda: solvers.get_solver("twin-rrr"),
                lambda: solvers.get_solver("nonesuch"), "newton"),
    "hardware": (lambda replace=False: hardware.register_backend("twin", Board, replace=replace),
                 lambda: hardware.unregister_backend("twin"), lambda: hardware.backend_class("twin"),
                 lambda: hardware.backend_class("nonesuch"), "fake"),
}


@pytest.mark.parametrize("which", sorted(REGISTRIES))
def test_register_refuses_a_taken_name_unless_told_to_replace(which):
    register, unregister, get, _, _ = REGISTRIES[which]
    register()
    try:
        first = get()
        with pytest.raises(ValueError, match="already registered"):
            register()
        register(replace=True)
        assert get() is not None
        assert first is not None
    finally:
        unregister()
    with pytest.raises(LookupError):
        get()


@pytest.mark.parametrize("which", sorted(REGISTRIES))
def test_unknown_names_are_lookup_errors_naming_what_there_is(which):
    *_, missing, builtin = REGISTRIES[which]
    with pytest.raises(LookupError, match=f"unknown [a-z]+ 'nonesuch' .*{builtin}"):
        missing()


def test_built_ins_cannot_be_removed():
    with pytest.raises(ValueError, match="built-in"):
        solvers.unregister("newton")
    with pytest.raises(ValueError, match="built-in"):
        hardware.unregister_backend("fake")


def test_an_unknown_backend_is_the_topo_lookup_error():
    with pytest.raises(UnknownNameError, match=r"unknown backend 'fak' \(did you mean 'fake'\?"):
        hardware.backend_class("fak")


@pytest.mark.slow
def test_hardware_entry_points(tmp_path):
    (tmp_path / "topo_board_example.py").write_text(
        "from hardware.fake import FakeBackend\n\n\nclass Echo(FakeBackend):\n    name = 'echo'\n")
    info = tmp_path / "topo_board_example-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: topo-board-example\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text("[topo.hardware]\necho = topo_board_example:Echo\n")
    code = textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {str(tmp_path)!r})
        import hardware
        print("echo" in hardware.backend_names())
        with hardware.open_backend("echo://") as board:
            print(type(board).__name__, board.state["connected"])
        """)
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert result.stdout.split("\n")[:2] == ["True", "Echo True"]
