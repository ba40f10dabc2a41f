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


ROSDEP_KEYS = {
    # Python modules that are not ROS packages, and their rosdep keys: Debian's packages
    # where Debian has them, else the pip keys of rosdep.yaml at the repository root.
    "numpy": "python3-numpy", "yaml": "python3-yaml", "matplotlib": "python3-matplotlib",
    "mcap": "python3-mcap-pip", "mcap_ros2": "python3-mcap-ros2-support-pip",
    "foxglove": "python3-foxglove-sdk-pip",
    "numba": "python3-numba-pip", "distributed": "python3-distributed-pip",
}
NOT_IMPORTED = {"sail_msgs": {"rosidl_default_runtime", "builtin_interfaces", "std_msgs",
                              "geometry_msgs", "action_msgs"}}   # CMake, not Python


def _imports(package: str) -> set:
    """Top-level modules the package's own code imports, the standard library left out."""
    found = set()
    for path in (SRC / package / package).rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                     [node.module] if isinstance(node, ast.ImportFrom) and node.level == 0
                     else [])
            found |= {n.split(".")[0] for n in names if n}
    return found - set(sys.stdlib_module_names) - {"__future__", package}


def _dependency_keys(package: str) -> set:
    """The rosdep keys (or ROS package names) the imports of ``package`` need."""
    from ament_index_python.packages import PackageNotFoundError, get_package_prefix

    keys = set()
    for module in _imports(package):
        if module in ROSDEP_KEYS:
            keys.add(ROSDEP_KEYS[module])
            continue
        try:
            get_package_prefix(module)      # a ROS package: its name is its key
        except PackageNotFoundError:
            pytest.fail(f"{package} imports '{module}', which is neither a ROS package nor "
                        "in ROSDEP_KEYS: add its rosdep key")
        keys.add(module)
    return keys


def test_the_flight_software_does_not_depend_on_the_simulation():
    depends = _exec_depends("sail_controller")
    assert not depends & {"sail_dynamics", "sail_tools", "sail_bringup"}, depends


@pytest.mark.parametrize("package", PACKAGES)
def test_package_xml_declares_exactly_what_the_package_imports(package):
    """Every import is an exec_depend of package.xml (a native install gets it from
    rosdep), and every exec_depend is imported (or, for an interface package, used by
    its CMake)."""
    declared = _exec_depends(package)
    needed = _dependency_keys(package) | NOT_IMPORTED.get(package, set())
    assert not needed - declared, f"{package} imports, undeclared: {sorted(needed - declared)}"
    assert not declared - needed, f"{package} declares, unused: {sorted(declared - needed)}"


def test_the_pip_only_dependencies_have_rosdep_keys():
    """The keys of ROSDEP_KEYS that no distribution's rosdep database has are defined in
    rosdep.yaml, to pip packages pinned in requirements/python.lock."""
    import yaml

    local = yaml.safe_load((ROOT / "rosdep.yaml").read_text())
    lock = {line.split("==")[0].lower() for line in
            (ROOT / "requirements" / "python.lock").read_text().splitlines()
            if "==" in line}
    for key in (k for k in ROSDEP_KEYS.values() if k.endswith("-pip")):
        for pip_name in local[key]["ubuntu"]["pip"]["packages"]:
            assert pip_name.lower() in lock, (key, pip_name)


@pytest.mark.parametrize("package", PACKAGES)
def test_every_package_ships_its_license_readme_and_changelog(package):
    folder = SRC / package
    assert (folder / "LICENSE").read_text() == (ROOT / "LICENSE").read_text()
    root = ElementTree.parse(folder / "package.xml").getroot()
    assert root.findtext("license") == "Apache-2.0"
    assert (folder / "README.md").read_text().startswith(f"# {package}\n")
    changelog = (folder / "CHANGELOG.rst").read_text()
    assert f"Changelog for package {package}" in changelog
    assert root.findtext("version") in changelog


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
                    "src/sail_controller/test/test_laws.py",
                    "src/sail_controller/test/test_goal_trust.py",
                    "src/sail_core/test/test_plausibility.py",
                    "src/sail_core/test/test_health.py",
                    "src/sail_tools/test/test_view_schedule.py")


def test_the_nodes_logic_is_tested_where_ros_cannot_be_imported():
    """The plant's command arbiter, the controller's goal supervisor, the power
    monitor's books, the laws and the markers node's schedule run and pass in an
    interpreter in which importing rclpy, a message package or sail_ros_common fails
    (test/no_ros.py)."""
    from no_ros import run_without_ros

    out = run_without_ros(*(ROOT / f for f in SUPERVISOR_TESTS))
    assert out.returncode == 0, out.stdout + out.stderr
    assert " passed" in out.stdout and "error" not in out.stdout.splitlines()[-1]


def test_every_test_the_docs_cite_exists():
    """README.md and docs/ cite tests by name as the evidence of what they say: each
    name must be a test function of the repository (a renamed test left the threat model
    and the README citing two that no longer existed)."""
    defined = {m.group(1) for p in [*SRC.rglob("test_*.py"), *(ROOT / "test").rglob("test_*.py")]
               for m in re.finditer(r"^\s*def (test_\w+)", p.read_text(encoding="utf-8"),
                                    re.MULTILINE)}
    cited = {}
    for doc in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        text = doc.read_text(encoding="utf-8")
        for name in re.findall(r"`(test_\w+)(?:\[[^`\]]*\])?`|::(test_\w+)", text):
            cited.setdefault(name[0] or name[1], doc.name)
    missing = {n: doc for n, doc in cited.items() if n not in defined
               and not (ROOT / "test" / f"{n}.py").exists()
               and not any(SRC.rglob(f"{n}.py"))
               and not any((ROOT / "test").rglob(f"{n}.py"))}
    assert not missing, missing


def test_only_the_3d_kernels_import_numba():
    """numba costs ~0.27 s of CPU to import (`python -X importtime`): the processes that
    fly no 3-D kernel (the markers node, the paper model's plant, the controller and the
    power monitor, the command line checking a scenario or refusing its arguments) do
    not import it; the 3-D model's plant does, when it is made."""
    script = (
        "import sys\n"
        "import sail_tools.nodes.markers_node, sail_dynamics.nodes.plant_node\n"
        "import sail_controller.nodes.controller_node, sail_controller.nodes.power_monitor_node\n"
        "import sail_bringup.run_scenario, sail_bringup.montecarlo_cli\n"
        "from sail_core.params import SailParameters\n"
        "from sail_dynamics.core.models import make_plant\n"
        "make_plant('paper', SailParameters(), with_flywheel=True)\n"
        "assert 'numba' not in sys.modules, 'numba imported before a 3-D kernel'\n"
        "plant = make_plant('multibody', SailParameters())\n"
        "assert 'numba' in sys.modules\n"
        "print(type(plant).__name__)\n")
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.split() == ["MultibodyModel"]
