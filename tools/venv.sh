# Sourced by tools/demo and tools/test: make sure the project's venv exists
# and matches requirements.txt, then put it first on PATH.
# The venv lives in .venv under the project; it is rebuilt when
# requirements.txt changes, and the package is reinstalled (editable, for
# new console scripts) when setup.py changes. Hashes are kept in the venv.
set -euo pipefail
project_dir=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
venv_dir="$project_dir/.venv"
stamp="$venv_dir/.requirements.sha256"
want=$(sha256sum < "$project_dir/requirements.txt" | cut -d' ' -f1)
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
    echo "Setting up $venv_dir with $python (first run only; takes a few minutes)" >&2
    rm -rf "$venv_dir"
    "$python" -m venv "$venv_dir"
    quiet_pip --upgrade pip
    quiet_pip -r "$project_dir/requirements.txt"
    echo "$want" > "$stamp"
fi
if [ ! -f "$setup_stamp" ] || [ "$(cat "$setup_stamp")" != "$setup_want" ]; then
    quiet_pip --no-deps -e "$project_dir"
    echo "$setup_want" > "$setup_stamp"
fi
export PATH="$venv_dir/bin:$PATH"
export MPLBACKEND=Agg
