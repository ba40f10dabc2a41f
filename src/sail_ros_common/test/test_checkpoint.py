"""Checkpoint files under disk faults: a write that fails raises its OSError and leaves
the previous checkpoint whole and no temporary file (sail_ros_common.checkpoint)."""

import errno
import os

import pytest

from sail_ros_common import checkpoint


def test_a_write_that_fails_leaves_the_previous_checkpoint_and_no_tmp_file(tmp_path,
                                                                            monkeypatch):
    path = tmp_path / "books.json"
    checkpoint.write(path, "kind", {"energy_j": 1.0})

    def full_disk(fd):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    monkeypatch.setattr(checkpoint.os, "fsync", full_disk)
    with pytest.raises(OSError) as info:
        checkpoint.write(path, "kind", {"energy_j": 2.0})
    assert info.value.errno == errno.ENOSPC
    assert sorted(p.name for p in tmp_path.iterdir()) == ["books.json"]
    assert checkpoint.read(path, "kind") == {"energy_j": 1.0}
