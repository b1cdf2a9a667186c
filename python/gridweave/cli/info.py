"""``gridweave info [--json]``: version, CPU threads and the GPU adapters found."""

from __future__ import annotations

import argparse
import json
import os
import platform


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "info",
        help="version, CPU threads and GPU adapters",
        description="Show the gridweave version, the CPU thread count the renderers use and every GPU "
        "adapter found (GRIDWEAVE_GPU_BACKENDS restricts the backends searched).",
        epilog="example: gridweave info --json",
    )
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=run)


def collect() -> dict:
    """The information ``gridweave info`` prints.

    Examples
    --------
    >>> sorted(collect())
    ['adapters', 'cpu_threads', 'gpu_adapter', 'gpu_error', 'native_version', 'platform', 'python', 'version']
    """
    import gridweave
    from gridweave import _native, gpu

    threads = os.environ.get("RAYON_NUM_THREADS")
    info: dict = {
        "version": gridweave.__version__,
        "native_version": _native.version(),
        "python": platform.python_version(),
        "platform": platform.platform(),
        "cpu_threads": int(threads) if threads and threads.isdigit() and int(threads) > 0 else os.cpu_count(),
        "adapters": [],
        "gpu_adapter": None,
        "gpu_error": None,
    }
    try:
        info["adapters"] = gpu.adapters()
        info["gpu_adapter"] = gpu.adapter()  # the one renders use; raises with the reason
    except Exception as e:  # noqa: BLE001 - reported, not fatal: info still prints the rest
        info["gpu_error"] = str(e)
    return info


def run(args: argparse.Namespace) -> int:
    info = collect()
    if args.json:
        print(json.dumps(info, indent=2))
        return 0
    print(f"gridweave {info['version']} (native {info['native_version']}), Python {info['python']}")
    print(f"platform: {info['platform']}")
    print(f"CPU threads: {info['cpu_threads']}")
    if info["adapters"]:
        print(f"GPU adapters ({len(info['adapters'])}):")
        for a in info["adapters"]:
            print(f"  {a['name']} [{a['backend']}, {a['device_type']}] {a['driver']}")
        used = info["gpu_adapter"]
        if used:
            print(f"GPU renders use: {used['name']} [{used['backend']}]")
    else:
        print(f"GPU adapters: none ({info['gpu_error'] or 'none found'})")
    return 0
