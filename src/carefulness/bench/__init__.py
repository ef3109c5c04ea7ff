"""Benchmarks behind `carefulness bench ...`; each module has `run(...) -> dict`."""
