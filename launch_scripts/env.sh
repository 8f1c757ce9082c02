# shellcheck shell=bash
# Source this file (from any directory) to get the project's ROS 2 environment:
#
#     source launch_scripts/env.sh
#
# It gives the shell the pinned virtualenv (<repo>/.venv, made by
# launch_scripts/setup), the built workspace overlay (ros2_ws/install) when it
# exists, and DDS settings that keep all ROS traffic on the loopback interface.
# It is safe to source repeatedly and under `set -u`/`set -e`.

_lapping_env_main() {
    local repo venv ws py_site d

    repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)" || return 1
    venv="$repo/.venv"
    ws="$repo/ros2_ws"
    py_site="$venv/lib/python3.11/site-packages"

    if [ ! -x "$venv/bin/python" ]; then
        echo "env.sh: $venv is missing; run $repo/launch_scripts/setup first" >&2
        return 1
    fi

    # Prepend $2 to the colon-separated variable named $1 unless it is
    # already there (so re-sourcing changes nothing and keeps the order).
    _lapping_prepend() {
        local name="$1" entry="$2" old
        old="${!name:-}"
        case ":$old:" in
            *":$entry:"*) export "$name=$old" ;;
            *) export "$name=$entry${old:+:$old}" ;;
        esac
    }

    export LAPPING_REPO="$repo"
    export VIRTUAL_ENV="$venv"
    _lapping_prepend PATH "$venv/bin"

    # The ROS wheels keep their shared libraries in $VENV/lib and in
    # site-packages/ros_*.libs.  Their ros_wheels_bootstrapper.pth re-executes
    # every Python process with that LD_LIBRARY_PATH unless the guard variable
    # below is set; we set the path ourselves so nothing re-execs (a re-exec
    # loses stdin scripts and doubles start-up time).
    for d in "$py_site"/ros_*.libs; do
        if [ -d "$d" ]; then
            _lapping_prepend LD_LIBRARY_PATH "$d"
        fi
    done
    _lapping_prepend LD_LIBRARY_PATH "$venv/lib"
    export _ROS_WHEELS_BOOTSTRAP_COMPLETE=1

    # The venv is the underlay prefix (ament index, CMake configs).
    _lapping_prepend AMENT_PREFIX_PATH "$venv"
    _lapping_prepend CMAKE_PREFIX_PATH "$venv"

    # Keep DDS discovery and traffic on this machine.
    export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
    export ROS_STATIC_PEERS=127.0.0.1
    export RMW_IMPLEMENTATION=rmw_fastrtps_cpp

    export NUMBA_CACHE_DIR="$ws/build/numba_cache"

    # The workspace overlay: colcon's local_setup.bash prepends every built
    # package's prefix to AMENT_PREFIX_PATH / CMAKE_PREFIX_PATH, its Python
    # dir to PYTHONPATH and its lib dir to LD_LIBRARY_PATH.  Its scripts are
    # not all `set -u` clean, so source it with nounset off.
    if [ -f "$ws/install/local_setup.bash" ]; then
        local had_u=0
        case "$-" in *u*) had_u=1; set +u ;; esac
        # shellcheck disable=SC1091
        . "$ws/install/local_setup.bash"
        local rc=$?
        [ "$had_u" = 1 ] && set -u
        if [ "$rc" != 0 ]; then
            echo "env.sh: sourcing $ws/install/local_setup.bash failed" >&2
            return 1
        fi
    fi

    # ament_python executables live in <prefix>/lib/<package>, as for `ros2 run`;
    # put the project's there on PATH as well.
    _lapping_prepend PATH "$ws/install/lapping_sim/lib/lapping_sim"

    return 0
}

if _lapping_env_main; then
    unset -f _lapping_env_main _lapping_prepend
else
    unset -f _lapping_env_main _lapping_prepend
    echo "env.sh: environment is incomplete" >&2
    return 1 2>/dev/null || exit 1
fi
