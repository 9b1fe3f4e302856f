# Sourced by tools/demo, tools/test and tools/colcon-test: make sure a venv of
# the project exists and matches its requirements file, then put it first on PATH.
# Always give the three arguments (a sourced script without any sees its caller's):
#
#   source tools/venv.sh .venv requirements.txt package    # the package installed editable
#   source tools/venv.sh .venv-noble requirements-noble.txt no-package
#                                                           # Ubuntu 24.04's versions and colcon
#
# A venv is rebuilt when its requirements file changes, and the package is
# reinstalled (editable, for new console scripts) when setup.py changes.
# Hashes are kept in the venv. With the package installed, the model is then
# compiled into its cache unless that was done for these sources already
# (slip-monitor warm-up --if-cold: about 30 s once, a second when warm), so
# that no node compiles at its first start.
set -euo pipefail
project_dir=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
venv_dir="$project_dir/$1"
requirements="$project_dir/$2"
install_package=$3
stamp="$venv_dir/.requirements.sha256"
want=$(sha256sum < "$requirements" | cut -d' ' -f1)
setup_stamp="$venv_dir/.setup.sha256"
setup_want=$(cat "$project_dir/setup.py" "$project_dir/setup.cfg" | sha256sum | cut -d' ' -f1)

quiet_pip() {
    # pip warns about every local index mirror it skips; keep real errors only.
    "$venv_dir/bin/python" -m pip install --quiet "$@" 2>&1 | { grep -v '^WARNING: Location' || true; }
    return "${PIPESTATUS[0]}"
}

pick_python() {
    # The ros-jazzy-* wheels are built for CPython 3.12 (Ubuntu 24.04's Python).
    for candidate in python3.12 /root/.pyenv/versions/3.12*/bin/python3.12 python3; do
        if command -v "$candidate" >/dev/null 2>&1 \
            && "$candidate" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 12))' 2>/dev/null; then
            echo "$candidate"
            return 0
        fi
    done
    echo "slip_monitor needs CPython 3.12 for the ros-jazzy wheels; none found on PATH" >&2
    return 1
}

if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ]; then
    python=$(pick_python)
    echo "Setting up $venv_dir from $(basename "$requirements") with $python (first run only; takes a few minutes)" >&2
    rm -rf "$venv_dir"
    "$python" -m venv "$venv_dir"
    quiet_pip --upgrade pip
    quiet_pip -r "$requirements"
    echo "$want" > "$stamp"
fi
if [ "$install_package" = package ] \
    && { [ ! -f "$setup_stamp" ] || [ "$(cat "$setup_stamp")" != "$setup_want" ]; }; then
    quiet_pip --no-deps -e "$project_dir"
    echo "$setup_want" > "$setup_stamp"
fi
if [ "$install_package" = package ]; then
    "$venv_dir/bin/slip-monitor" warm-up --if-cold >&2
fi
export PATH="$venv_dir/bin:$PATH"
export MPLBACKEND=Agg
