"""Packaging: one version, pytest only in the test extra, the checkout's venv ignored."""
from __future__ import annotations

import importlib.metadata
import re
from pathlib import Path

import tturt

ROOT = Path(__file__).resolve().parents[2]


def test_the_installed_distribution_has_the_packages_one_version():
    assert importlib.metadata.version("tturt") == tturt.__version__
    pyproject = (ROOT / "pyproject.toml").read_text()
    assert not re.search(r"^version\s*=", pyproject, re.M)  # not written a second time
    assert 'dynamic = ["version"]' in pyproject


def test_pytest_is_only_in_the_test_extra():
    requirements = importlib.metadata.requires("tturt") or []
    pytest_lines = [r for r in requirements if r.split()[0].lower().startswith("pytest")]
    assert pytest_lines and all('extra == "test"' in r for r in pytest_lines), pytest_lines


def test_a_venv_in_the_checkout_is_ignored():
    ignored = (ROOT / ".gitignore").read_text().split()
    assert ".venv/" in ignored
