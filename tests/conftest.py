"""Shared test set-up: tests marked `lcm` need udpm multicast on this host."""
import functools

import pytest


@functools.lru_cache(maxsize=1)
def _multicast_problem():
    import lcm

    try:
        lcm.LCM("udpm://239.255.76.67:7667?ttl=0")
    except RuntimeError as exc:
        return (f"LCM udpm is unavailable on this machine ({exc}): it needs a multicast route. "
                "As root: ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo")
    return None


def pytest_collection_modifyitems(items):
    # Every test over real LCM starts processes: out of the fast lane (-m "not slow").
    for item in items:
        if item.get_closest_marker("lcm") is not None:
            item.add_marker(pytest.mark.slow)


def pytest_runtest_setup(item):
    if item.get_closest_marker("lcm") is not None and (problem := _multicast_problem()):
        pytest.fail(problem, pytrace=False)
