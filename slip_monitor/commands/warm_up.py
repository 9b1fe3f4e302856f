"""``slip-monitor warm-up``: compile the model into its cache now, so that no node compiles at its first start.

tools/venv.sh runs it when it sets a venv up; after a colcon build (or any
other install) run it once, as the user the nodes run as: ``ros2 run
slip_monitor slip-monitor warm-up``. A start with the cache warm loads the
compiled code in about a second; without, each node compiles what it uses
(about 30 s on a 2-core machine) before it subscribes and publishes, and
says so. The cache is under ``$NUMBA_CACHE_DIR`` if set, else
``~/.cache/slip_monitor`` (``$XDG_CACHE_HOME/slip_monitor``), in a folder
named for the model's sources and the Python, numpy and numba versions.
"""

from slip_monitor.warm_up import cache_folder, cold_cache_note, is_warm, warm_up


def register(subparsers):
    parser = subparsers.add_parser('warm-up', help='compile the model into its cache (once after an install)',
                                   description=__doc__.split('\n\n')[0])
    parser.add_argument('--if-cold', action='store_true',
                        help='only when no warm-up of this installation is recorded (quick otherwise)')
    parser.set_defaults(func=run)


def run(args):
    folder = cache_folder()
    if args.if_cold and is_warm():
        return 0
    print(f'slip-monitor warm-up: {cold_cache_note() or "compiling what is not in the cache"} into {folder}',
          flush=True)
    print(f'slip-monitor warm-up: done in {warm_up():.1f} s')
    return 0
