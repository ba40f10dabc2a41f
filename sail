#!/usr/bin/env bash
# ./sail — the one entry point of the workspace.
#
# On first use it creates .venv from the pinned, committed lists in requirements/,
# mends the ROS wheels' CMake exports, runs `colcon build`, and then runs the
# subcommand in the sourced environment. Later calls reuse what exists; see
# "How ./sail decides what to redo" in README.md.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
VENV="$ROOT/.venv"
NATIVE_SETUP="${SAIL_NATIVE_SETUP:-/opt/ros/jazzy/setup.bash}"

say()  { printf '[sail] %s\n' "$*" >&2; }
die()  { printf '[sail] error: %s\n' "$*" >&2; exit 1; }
# A mistake on the command line: one line naming it, exit 2 (as every tool's own errors).
misuse() { printf '[sail] error: %s\n' "$*" >&2; exit 2; }

usage() {
  cat <<'EOF'
usage: ./sail COMMAND [ARGS...]

commands:
  demo               the main job: a closed-loop turn through the node graph, with a summary
  test [PYTEST...]   the whole suite: every package's tests, the architecture checks (ruff,
                     import contracts) and the graph tests in test/
  paper [ARGS...]    the paper's Tables 1 and 2 and the film-shape claim, ours beside theirs
                     (--figure [film|tables|all]: Fig. 2 and the tables chart as PNG)
  run SCENARIO       one scenario (a file, or an installed name such as table1_pi) through
                     the node graph: progress, summary, a bag directory (metadata.yaml,
                     recording.mcap), report.html and plots in runs/NAME-TIME/ (--json,
                     --quiet, --no-record, --no-plots, --live: serve it to Foxglove)
  replay FILE.mcap   what a recording holds: topics, counts, the turn (--json, --plots DIR)
  trade [ARGS...]    time-energy trade-off over the sector angle, both configurations (PNG)
  montecarlo SCENARIO --cases N [--seed S] [--scheduler ADDRESS]
                     the scenario's closed loop on N dispersed sails: success rate,
                     percentiles, cases.csv and plots (local processes, or a Dask cluster)
  bench [--json]     benchmarks: core steps/s, batch sail-steps/s, graph real-time factor
  profile SCENARIO   where one control period's wall time goes: CPU per node process and
                     messages per topic, per period (--json)
  launch [FILE] [NAME:=VALUE...]
                     start the graph of a launch file (default: sail_bringup's
                     launch/sail.launch.yaml, as `ros2 launch sail_bringup sail.launch.yaml`)
  node PKG EXE [...] run one executable of the workspace (like `ros2 run`)
  exec CMD [...]     run any command in the sourced environment
  setup              only create the environment and build (what every command does first)
  --help             this list

environment:
  SAIL_USE_WHEELS=1  use the PyPI wheels even where a native ROS 2 Jazzy is installed
  SAIL_PYTHON=PATH   the Python (3.10-3.13) to build .venv from
  ROS_DOMAIN_ID      DDS domain (default 0); discovery stays on localhost unless
                     ROS_AUTOMATIC_DISCOVERY_RANGE says otherwise
EOF
}

# ----------------------------------------------------------------------------------
# Prerequisites: name what is missing and how to get it.
find_python() {
  local candidates=()
  if [[ -n "${SAIL_PYTHON:-}" ]]; then candidates=("$SAIL_PYTHON")
  else candidates=(python3.12 python3.11 python3.13 python3.10 python3); fi
  local py
  for py in "${candidates[@]}"; do
    if command -v "$py" >/dev/null 2>&1 && "$py" -c \
        'import sys; sys.exit(0 if (3, 10) <= sys.version_info[:2] <= (3, 13) else 1)' 2>/dev/null
    then command -v "$py"; return 0; fi
  done
  return 1
}

check_prerequisites() {
  command -v cc >/dev/null 2>&1 || command -v gcc >/dev/null 2>&1 || die \
    "no C compiler (cc) found; it builds the message package. Install one: apt-get install build-essential"
  command -v c++ >/dev/null 2>&1 || command -v g++ >/dev/null 2>&1 || die \
    "no C++ compiler (c++) found; it builds the message package. Install one: apt-get install build-essential"
  command -v cmake >/dev/null 2>&1 || die \
    "cmake not found; it builds the message package. Install it: apt-get install cmake"
  PYTHON="$(find_python)" || die \
    "no Python 3.10-3.13 found${SAIL_PYTHON:+ (SAIL_PYTHON=$SAIL_PYTHON)}; ROS 2 Jazzy wheels exist for CPython 3.10-3.13. Install one: apt-get install python3 python3-venv python3-dev"
  "$PYTHON" -c 'import venv, ensurepip' 2>/dev/null || die \
    "$PYTHON cannot create virtual environments (no venv/ensurepip). Install it: apt-get install python3-venv"
  local inc
  inc="$("$PYTHON" -c 'import sysconfig; print(sysconfig.get_paths()["include"])')"
  [[ -f "$inc/Python.h" ]] || die \
    "Python headers missing ($inc/Python.h); they build the message bindings. Install them: apt-get install python3-dev"
}

# ----------------------------------------------------------------------------------
# The environment: native ROS 2 Jazzy if present, else ROS 2 from PyPI wheels.
if [[ -f "$NATIVE_SETUP" && -z "${SAIL_USE_WHEELS:-}" ]]; then MODE=native; else MODE=wheels; fi

lock_files() {
  if [[ $MODE == wheels ]]; then
    echo "$ROOT/requirements/python.lock $ROOT/requirements/ros-jazzy-wheels.lock"
  else
    echo "$ROOT/requirements/python.lock"
  fi
}

env_fingerprint() {
  # What the venv is made from: the mode, the lock files in use and the mend script.
  # shellcheck disable=SC2046
  { echo "$MODE"; cat $(lock_files) "$ROOT/scripts/mend_wheel_cmake_exports.py"; } \
    | sha256sum | cut -d' ' -f1
}

ensure_venv() {
  local want have=""
  want="$(env_fingerprint)"
  [[ -f "$VENV/.sail-env" ]] && have="$(cat "$VENV/.sail-env")"
  # Warm path: same inputs, and the venv's interpreter still runs (a removed or
  # replaced base interpreter leaves it broken, and the venv is made again).
  if [[ "$want" == "$have" ]] && "$VENV/bin/python" -c '' 2>/dev/null; then return 0; fi

  check_prerequisites
  local t0=$SECONDS
  if [[ -d "$VENV" ]]; then say "requirements or interpreter changed: recreating .venv"; rm -rf "$VENV"; fi
  say "creating .venv with $("$PYTHON" --version) ($MODE mode)"
  if [[ $MODE == native ]]; then
    # See the system's ROS 2 Python packages (rclpy, messages) from inside the venv.
    "$PYTHON" -m venv --system-site-packages "$VENV"
  else
    "$PYTHON" -m venv "$VENV"
  fi
  say "installing the pinned packages: $(lock_files | tr ' ' '\n' | xargs -n1 basename | tr '\n' ' ')"
  # shellcheck disable=SC2046
  "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check \
      $(for f in $(lock_files); do printf -- '-r %s ' "$f"; done) \
    || die "pip could not install the pinned packages (see above); nothing was kept"
  if [[ $MODE == native ]] && ! command -v colcon >/dev/null 2>&1; then
    say "colcon not found with the native ROS 2: installing colcon-common-extensions into .venv"
    "$VENV/bin/python" -m pip install --quiet colcon-common-extensions
  fi
  if [[ $MODE == wheels ]]; then
    say "mending the ROS wheels' CMake exports for this interpreter"
    "$VENV/bin/python" "$ROOT/scripts/mend_wheel_cmake_exports.py" "$VENV" >&2
  fi
  echo "$want" > "$VENV/.sail-env"
  rm -f "$ROOT/install/.sail-built"      # a new environment means a new build
  say "environment ready in $((SECONDS - t0)) s"
}

activate() {
  set +u
  if [[ $MODE == native ]]; then
    # shellcheck disable=SC1090
    source "$NATIVE_SETUP"
    # shellcheck disable=SC1091
    source "$VENV/bin/activate"
  else
    # shellcheck disable=SC1091
    source "$VENV/bin/activate"
    export AMENT_PREFIX_PATH="$VENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
    export CMAKE_PREFIX_PATH="$VENV${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}"
  fi
  set -u
  # DDS discovery stays on this machine unless the user widens it.
  export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
  export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
  export PYTHONDONTWRITEBYTECODE=1
}

# ----------------------------------------------------------------------------------
# The build: colcon, only when something it builds from is newer than the last build.
# What colcon builds: src/, and in wheel mode vendor/ (interface packages the wheels lack;
# a native install has its own).
BASE_PATHS=(src)
if [[ $MODE == wheels ]]; then BASE_PATHS+=(vendor); fi

needs_build() {
  local stamp="$ROOT/install/.sail-built"
  [[ -f "$stamp" ]] || return 0
  # Any file colcon builds from: sources, package.xml, setup.py, interfaces, config. Not
  # the caches that running the code writes beside it (__pycache__: CPython's .pyc and
  # its temporary files, numba's .nbi/.nbc), or every first run of a jitted function
  # would rebuild the workspace under the feet of whatever else is running.
  [[ -n "$(cd "$ROOT" && find "${BASE_PATHS[@]}" colcon.meta -newer "$stamp" -type f \
            -not -name '*.pyc' -not -path '*/__pycache__/*' -not -path '*/.hypothesis/*' \
            -print -quit)" ]]
}

ensure_build() {
  needs_build || return 0
  # One build at a time: a second ./sail started meanwhile waits here, then finds the
  # workspace built (two colcon runs in one build folder would corrupt it).
  exec 9>"$ROOT/build/.sail-build.lock"
  if command -v flock >/dev/null 2>&1; then flock 9; fi
  if ! needs_build; then exec 9>&-; return 0; fi
  local t0=$SECONDS started="$ROOT/build/.sail-build-started.$$"
  say "building the workspace with colcon (the packages in ${BASE_PATHS[*]})"
  # The stamp takes the time the build started, so an edit made during it is seen next time.
  touch "$started"
  # --symlink-install leaves a link in build/ to every source file; one whose file was
  # deleted (or renamed) would be globbed by setup.py and fail the build.
  find "$ROOT/build" -xtype l -delete 2>/dev/null || true
  (cd "$ROOT" && colcon --log-base build/log build \
      --base-paths "${BASE_PATHS[@]}" --build-base build --install-base install \
      --metas colcon.meta --symlink-install --event-handlers console_cohesion- console_stderr+ >&2) \
    || { rm -f "$started"; die "colcon build failed (above; logs in build/log)"; }
  mv "$started" "$ROOT/install/.sail-built"
  exec 9>&-
  say "build done in $((SECONDS - t0)) s"
}

# ----------------------------------------------------------------------------------
# Node.js packages (package.json, pinned in package-lock.json): Foxglove's own libraries,
# with which the suite decodes recordings as the Foxglove app does. `npm ci` again only
# when the lock file is newer than what it installed.
ensure_node_modules() {
  local installed="$ROOT/node_modules/.package-lock.json"
  if [[ -f "$installed" && ! "$ROOT/package-lock.json" -nt "$installed" ]]; then return 0; fi
  command -v npm >/dev/null 2>&1 || die \
    "npm not found; the suite decodes recordings with Foxglove's Node.js libraries. Install it: apt-get install nodejs npm"
  say "installing the pinned Node.js packages (npm ci)"
  (cd "$ROOT" && npm ci --no-audit --no-fund --loglevel=error >&2) \
    || die "npm ci failed (above)"
}

prepare() {
  ensure_venv
  activate
  mkdir -p "$ROOT/build"
  ensure_build
  set +u
  # shellcheck disable=SC1091
  source "$ROOT/install/setup.bash"
  set -u
}

# ----------------------------------------------------------------------------------
# Every tool is a console script of its package, installed as lib/PKG/EXE in a prefix of
# AMENT_PREFIX_PATH (as `ros2 run` finds it); ./sail only finds and runs it.
package_prefix() {
  local prefix
  local IFS=:
  for prefix in ${AMENT_PREFIX_PATH:-}; do
    [[ -f "$prefix/share/ament_index/resource_index/packages/$1" ]] && { echo "$prefix"; return 0; }
  done
  return 1
}

run_exe() {
  local pkg="$1" exe="$2" prefix
  shift 2
  prefix="$(package_prefix "$pkg")" || misuse "no package '$pkg' in the workspace"
  [[ "$exe" != */* && -x "$prefix/lib/$pkg/$exe" ]] || misuse "package '$pkg' has no executable '$exe' (have: $(ls "$prefix/lib/$pkg" 2>/dev/null | tr '\n' ' '))"
  exec "$prefix/lib/$pkg/$exe" "$@"
}

cmd="${1:---help}"
shift || true
case "$cmd" in
  -h|--help|help) usage; exit 0 ;;
  setup) prepare; ensure_node_modules; say "ready ($MODE mode)" ;;
  test)
    prepare
    ensure_node_modules
    cd "$ROOT"
    exec python -m pytest "$@"
    ;;
  paper)  prepare; run_exe sail_tools paper "$@" ;;
  trade)  prepare; run_exe sail_tools trade "$@" ;;
  montecarlo) prepare; run_exe sail_bringup montecarlo "$@" ;;
  replay) prepare; run_exe sail_tools replay "$@" ;;
  bench)  prepare; run_exe sail_bringup bench "$@" ;;
  profile) prepare; run_exe sail_bringup profile "$@" ;;
  run)    prepare; run_exe sail_bringup run_scenario "$@" ;;
  demo)   prepare; run_exe sail_bringup run_scenario --demo "$@" ;;
  launch) prepare; run_exe sail_bringup launch "$@" ;;
  node)
    [[ $# -ge 2 ]] || misuse "usage: ./sail node PACKAGE EXECUTABLE [ARGS...]"
    prepare
    run_exe "$@"
    ;;
  exec)
    [[ $# -ge 1 ]] || misuse "usage: ./sail exec COMMAND [ARGS...]"
    prepare
    exec "$@"
    ;;
  *) misuse "unknown command '$cmd' (./sail --help lists them)" ;;
esac
