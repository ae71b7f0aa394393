"""vdcgen's benchmarks, outside the runtime package (bench/README.md). Run `make bench` or
`python -m bench` from the repository."""
