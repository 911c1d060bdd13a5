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
    # With pytest-xdist (-n 2 --dist loadgroup) they run one after another on one worker
    # (they share the host's multicast ports and its real time); the rest spread.
    for item in items:
        if item.get_closest_marker("lcm") is not None:
            item.add_marker(pytest.mark.slow)
            item.add_marker(pytest.mark.xdist_group("lcm"))
        elif (shared := _shared_parameters(item)):
            # The tests of one value of a module's parametrized fixture (a reference run)
            # go to one worker: spread, each worker would compute it again.
            item.add_marker(pytest.mark.xdist_group(f"{item.module.__name__}:{shared}"))


def _shared_parameters(item) -> str:
    """The values of the parametrized fixtures wider than a test that `item` uses, as text."""
    callspec = getattr(item, "callspec", None)
    if callspec is None:
        return ""
    definitions = item._fixtureinfo.name2fixturedefs
    shared = [f"{name}#{callspec.indices[name]}" for name in callspec.params
              if name in definitions and definitions[name][-1].scope != "function"]
    return ",".join(shared)


def pytest_collection_finish(session):
    """The background work the selected tests need (tests/background.py) starts now."""
    import background

    # Under pytest-xdist each worker collects every test and starts the work they need: a
    # wall-clock run costs the worker that does not use it little, and is done in time
    # for the one that does.
    wanted = {name for item in session.items for name in getattr(item, "fixturenames", ())}
    for name in wanted & background.RUNS.keys():
        run = background.RUNS[name]
        if not run.lcm or _multicast_problem() is None:
            run.start()


def pytest_sessionfinish(session):
    import background

    for run in background.RUNS.values():
        run.stop()


def pytest_runtest_setup(item):
    if item.get_closest_marker("lcm") is not None and (problem := _multicast_problem()):
        pytest.fail(problem, pytrace=False)
