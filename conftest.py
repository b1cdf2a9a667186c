"""pytest configuration: doctests of the package run too; benchmark modules are not
collected (they import optional, benchmark-only packages)."""

collect_ignore_glob = ["python/gridweave/bench_*.py", "target/*", "crates/*"]
