"""The shape of the code, checked: the lint and import contracts, the packages'
declared dependencies, and the size of the files. The rules themselves are in
``ruff.toml`` and ``.importlinter``; docs/architecture.md explains them."""

import ast
import re
import subprocess
import sys
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"
PACKAGES = sorted(p.parent.name for p in SRC.glob("*/package.xml"))
MAX_LINES = 400
LONG_FILE_REASON = re.compile(r"^\s*(#|\"\"\"|)\s*This file is long because", re.MULTILINE)


def _tool(name: str) -> str:
    return str(Path(sys.executable).with_name(name))


def test_ruff_finds_nothing():
    out = subprocess.run([_tool("ruff"), "check", "--no-cache", "."], cwd=ROOT,
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr


def test_import_contracts_are_kept():
    out = subprocess.run([_tool("lint-imports"), "--no-cache"], cwd=ROOT,
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "0 broken" in out.stdout


def _exec_depends(package: str) -> set:
    root = ElementTree.parse(SRC / package / "package.xml").getroot()
    return {e.text.strip() for tag in ("depend", "exec_depend") for e in root.iter(tag)}


def _imported_workspace_packages(package: str) -> set:
    found = set()
    for path in (SRC / package / package).rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                     [node.module] if isinstance(node, ast.ImportFrom) and node.level == 0
                     else [])
            found |= {n.split(".")[0] for n in names if n and n.split(".")[0] in PACKAGES}
    return found - {package}


def test_the_flight_software_does_not_depend_on_the_simulation():
    depends = _exec_depends("sail_controller")
    assert not depends & {"sail_dynamics", "sail_tools", "sail_bringup"}, depends


@pytest.mark.parametrize("package", [p for p in PACKAGES if p != "sail_msgs"])
def test_every_workspace_package_imported_is_declared(package):
    missing = _imported_workspace_packages(package) - _exec_depends(package)
    assert not missing, f"{package} imports {sorted(missing)} without declaring them"


def test_no_source_file_is_long_without_a_reason():
    long = [f"{p.relative_to(ROOT)}: {n} lines"
            for p in sorted(SRC.rglob("*.py"))
            if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_LINES
            and not LONG_FILE_REASON.search("\n".join(p.read_text().splitlines()[:40]))]
    assert not long, (f"files over {MAX_LINES} lines need 'This file is long because ...' "
                      "near their top: " + ", ".join(long))


SUPERVISOR_TESTS = ("src/sail_dynamics/test/test_command_arbiter.py",
                    "src/sail_controller/test/test_goal_supervisor.py",
                    "src/sail_controller/test/test_goal_supervisor_inputs.py",
                    "src/sail_controller/test/test_power_monitor.py",
                    "src/sail_controller/test/test_laws.py")


def test_the_nodes_logic_is_tested_where_ros_cannot_be_imported():
    """The plant's command arbiter, the controller's goal supervisor, the power
    monitor's books and the laws run and pass in an interpreter in which importing
    rclpy, a message package or sail_ros_common fails (test/no_ros.py)."""
    from no_ros import run_without_ros

    out = run_without_ros(*(ROOT / f for f in SUPERVISOR_TESTS))
    assert out.returncode == 0, out.stdout + out.stderr
    assert " passed" in out.stdout and "error" not in out.stdout.splitlines()[-1]
