#!/usr/bin/env bash
# Builds the ROS interface packages that PyPI has no wheel for (interfaces/: control_msgs, the subset
# FollowJointTrajectory needs) into a venv of the project, with ament_cmake and the rosidl generators
# from PyPI. tools/venv.sh runs it after setting the venv up:
#
#   bash tools/build-interfaces.sh .venv
#
# It installs into the venv's own prefix, where the ros-jazzy wheels are: the Python module lands in
# site-packages, the typesupport libraries in lib/ (which the wheels' bootstrap puts on
# LD_LIBRARY_PATH) and the ament index entry in share/, so nothing needs sourcing. Rebuilt only when
# the definitions, this script or the build tools' list change (a hash is kept in the venv). On a
# Jazzy machine the distribution's control_msgs is used instead and this never runs.
set -euo pipefail
project_dir=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
venv_dir="$project_dir/$1"
python="$venv_dir/bin/python"
interfaces="$project_dir/interfaces"
build_tools="$interfaces/build-requirements.txt"
stamp="$venv_dir/.interfaces.sha256"
want=$(cd "$project_dir" && find interfaces tools/build-interfaces.sh -type f | LC_ALL=C sort \
    | xargs sha256sum | sha256sum | cut -d' ' -f1)
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then
    exit 0
fi
began=$(date +%s)
echo "Building the ROS interfaces in $(basename "$interfaces")/ into $venv_dir (once; about half a minute)" >&2
"$python" -m pip install --quiet -r "$build_tools" 2>&1 | { grep -v '^WARNING: Location' || true; }

# The wheels' CMake exports name the include folders of the machine they were built on; the Python
# extension that rosidl_generator_py builds needs this venv's Python and numpy headers instead.
read -r python_include numpy_include < <("$python" -c \
    'import sysconfig, numpy; print(sysconfig.get_paths()["include"], numpy.get_include())')
{ grep -rlZ --include='*.cmake' -e '/opt/python/cp312-cp312' "$venv_dir/share" || true; } \
    | xargs -0 -r sed -i -e "s|/opt/python/cp312-cp312/lib/python3.12/site-packages/numpy/_core/include|$numpy_include|g" \
        -e "s|/opt/python/cp312-cp312/include/python3.12|$python_include|g"

build=$(mktemp -d "${TMPDIR:-/tmp}/slip_monitor_interfaces.XXXXXX")
trap 'rm -rf "$build"' EXIT
for package in "$interfaces"/*/; do
    name=$(basename "$package")
    # colcon would do the same for an ament_cmake package: configure, build, install into the prefix.
    PATH="$venv_dir/bin:$PATH" AMENT_PREFIX_PATH="$venv_dir" cmake -S "$package" -B "$build/$name" \
        -DCMAKE_PREFIX_PATH="$venv_dir" -DCMAKE_INSTALL_PREFIX="$venv_dir" -DBUILD_TESTING=OFF \
        -DPython3_EXECUTABLE="$python" -DPython3_FIND_VIRTUALENV=ONLY \
        -DCMAKE_BUILD_TYPE=Release > "$build/$name.log" 2>&1 \
        && PATH="$venv_dir/bin:$PATH" cmake --build "$build/$name" -j 2 >> "$build/$name.log" 2>&1 \
        && cmake --install "$build/$name" >> "$build/$name.log" 2>&1 \
        || { tail -40 "$build/$name.log" >&2; echo "building interfaces/$name failed" >&2; exit 1; }
done
echo "$want" > "$stamp"
echo "ROS interfaces built in $(( $(date +%s) - began )) s" >&2
