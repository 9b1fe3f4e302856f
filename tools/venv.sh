# Sourced by tools/demo and tools/test: make sure the project's venv exists
# and matches requirements.txt, then put it first on PATH.
# The venv lives in .venv under the project; it is rebuilt when
# requirements.txt or setup.py change (a hash is kept in the venv).
set -euo pipefail
project_dir=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
venv_dir="$project_dir/.venv"
stamp="$venv_dir/.requirements.sha256"
want=$(cat "$project_dir/requirements.txt" "$project_dir/setup.py" | sha256sum | cut -d' ' -f1)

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
    "$venv_dir/bin/python" -m pip install --quiet --upgrade pip
    "$venv_dir/bin/python" -m pip install --quiet -r "$project_dir/requirements.txt"
    "$venv_dir/bin/python" -m pip install --quiet --no-deps -e "$project_dir"
    echo "$want" > "$stamp"
fi
export PATH="$venv_dir/bin:$PATH"
export MPLBACKEND=Agg
