"""Atomic writes (:mod:`sb3_dair.tools.files`) leave files that others can read as they could a plainly written
one, and never a torn or stray file."""

from __future__ import annotations

import contextlib
import os
import stat

import pytest

from sb3_dair.tools.files import atomic_path, atomic_write


@contextlib.contextmanager
def umask(mask: int):
    previous = os.umask(mask)
    try:
        yield
    finally:
        os.umask(previous)


def mode(path) -> int:
    return stat.S_IMODE(os.stat(path).st_mode)


@pytest.mark.parametrize("mask", [0o022, 0o077, 0o002])
def test_a_new_file_gets_the_mode_open_would_give_it(tmp_path, mask):
    with umask(mask):
        atomic_write(tmp_path / "result.json", lambda path: path.write_text("{}"))
        with open(tmp_path / "plain.json", "w") as file:
            file.write("{}")
    assert mode(tmp_path / "result.json") == mode(tmp_path / "plain.json") == 0o666 & ~mask


def test_a_replaced_file_keeps_its_mode_and_gets_the_new_content(tmp_path):
    target = tmp_path / "model.zip"
    target.write_bytes(b"old")
    os.chmod(target, 0o640)
    with umask(0o022):
        atomic_write(target, lambda path: path.write_bytes(b"new"))
    assert target.read_bytes() == b"new"
    assert mode(target) == 0o640


def test_an_error_while_writing_leaves_the_old_file_and_no_temporary(tmp_path):
    target = tmp_path / "model.zip"
    target.write_bytes(b"old")
    with pytest.raises(RuntimeError, match="disk full"), atomic_path(target) as temporary:
        assert temporary.parent == tmp_path and temporary.suffix == ".zip" and temporary.name.startswith(".model.")
        temporary.write_bytes(b"torn")
        raise RuntimeError("disk full")
    assert target.read_bytes() == b"old"
    assert sorted(path.name for path in tmp_path.iterdir()) == ["model.zip"]
