"""Finding and making the sandbox's cgroup: v1, v2 and a mix, from /proc/self's own words.

This machine and CI have the v1 controllers (with an empty v2 hierarchy beside them), so the
real groups are tested there (tests/grading/test_escapes.py); the v2 layout is tested here on a
folder that looks like one (the files a v2 group has), which checks the detection and the
files written, not the kernel.
"""

from __future__ import annotations

from pathlib import Path

from framework.grading import cgroups

V1_MOUNTS = """\
30 25 0:26 / /sys/fs/cgroup/memory rw,relatime shared:10 - cgroup cgroup rw,memory
31 25 0:27 / /sys/fs/cgroup/pids rw,relatime shared:11 - cgroup cgroup rw,pids
32 25 0:28 / /sys/fs/cgroup/unified rw,relatime shared:12 - cgroup2 cgroup2 rw
"""
V1_SELF = "9:name=systemd:/\n8:pids:/\n4:memory:/process_api/abc\n0::/\n"


def test_v1_controllers_are_found_in_their_own_hierarchies():
    found = cgroups.detect(V1_SELF, V1_MOUNTS)
    assert found == {
        "memory": cgroups.Hierarchy(1, Path("/sys/fs/cgroup/memory/process_api/abc")),
        "pids": cgroups.Hierarchy(1, Path("/sys/fs/cgroup/pids")),
    }


def v2_tree(tmp_path: Path, controllers: str) -> Path:
    group = tmp_path / "user.slice" / "grader.scope"
    group.mkdir(parents=True)
    (group / "cgroup.controllers").write_text(controllers + "\n")
    (group / "cgroup.subtree_control").write_text("\n")
    return group


def test_v2_controllers_are_found_in_the_unified_hierarchy(tmp_path):
    group = v2_tree(tmp_path, "cpu io memory pids")
    mounts = f"40 25 0:30 / {tmp_path} rw,relatime - cgroup2 cgroup2 rw,nsdelegate\n"
    found = cgroups.detect("0::/user.slice/grader.scope\n", mounts)
    assert found == {"memory": cgroups.Hierarchy(2, group), "pids": cgroups.Hierarchy(2, group)}


def test_v1_memory_and_v2_pids_mix(tmp_path):
    group = v2_tree(tmp_path, "pids")
    mounts = (f"30 25 0:26 / /sys/fs/cgroup/memory rw - cgroup cgroup rw,memory\n"
              f"40 25 0:30 / {tmp_path} rw - cgroup2 cgroup2 rw\n")
    found = cgroups.detect("4:memory:/m\n0::/user.slice/grader.scope\n", mounts)
    assert found == {"memory": cgroups.Hierarchy(1, Path("/sys/fs/cgroup/memory/m")),
                     "pids": cgroups.Hierarchy(2, group)}


def test_no_controllers_is_unavailable(monkeypatch):
    monkeypatch.setattr(cgroups, "detect", lambda: {})
    try:
        cgroups.create(2**20, 8)
    except cgroups.CgroupUnavailable as error:
        assert "memory, pids" in str(error)
    else:
        raise AssertionError("created a cgroup without controllers")


def test_a_v2_group_gets_its_limits_swap_off_and_the_controllers_enabled(tmp_path, monkeypatch):
    base = v2_tree(tmp_path, "memory pids")
    (base / "memory.swap.max").write_text("max\n")   # the file a v2 group with swap has...
    monkeypatch.setattr(cgroups, "detect", lambda: {"memory": cgroups.Hierarchy(2, base),
                                                    "pids": cgroups.Hierarchy(2, base)})
    original_mkdir = Path.mkdir

    def mkdir(self, *args, **kwargs):  # ...and so does every new group, made by the kernel
        original_mkdir(self, *args, **kwargs)
        (self / "memory.swap.max").write_text("max\n")

    monkeypatch.setattr(Path, "mkdir", mkdir)
    group = cgroups.create(192 * 2**20, 32)
    (folder,) = set(group.folders.values())
    assert folder.parent == base and folder.name.startswith(cgroups.PREFIX)
    assert (base / "cgroup.subtree_control").read_text() == "+memory +pids"
    assert (folder / "memory.max").read_text() == str(192 * 2**20)
    assert (folder / "memory.swap.max").read_text() == "0"
    assert (folder / "pids.max").read_text() == "32"
