"""Shared test set-up: a non-interactive matplotlib, and system tools some tests need.

Tests that need CalculiX or Chromium carry the marker ``needs_ccx`` or
``needs_chromium``. On a machine without the tool they are skipped with the
reason and the install command; under CI (``CI`` set, as ``.ci/run`` runs) a
missing tool is a failure, since ``.ci/run`` installs both.
"""

import os
import shutil

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")

TOOLS = {
    "needs_ccx": (("ccx",), "CalculiX not installed (apt-get install calculix-ccx)"),
    "needs_chromium": (("chromium", "chromium-browser", "google-chrome"),
                       "Chromium not installed (apt-get install chromium)"),
}


def pytest_configure(config):
    for marker, (_, reason) in TOOLS.items():
        config.addinivalue_line("markers", f"{marker}: needs a system tool; else {reason}")


def tool_path(marker: str) -> str | None:
    """Path of the first executable the marker's tool goes by, or None."""
    for name in TOOLS[marker][0]:
        path = shutil.which(name)
        if path:
            return path
    return None


def under_ci() -> bool:
    return os.environ.get("CI", "").lower() not in ("", "0", "false", "no")


def require_tool(marker: str) -> str:
    """The tool's path; skip (fail under CI) when it is absent."""
    path = tool_path(marker)
    if path is None:
        reason = TOOLS[marker][1]
        if under_ci():
            pytest.fail(f"{reason}: CI must install it (.ci/run)", pytrace=False)
        pytest.skip(reason)
    return path


def pytest_runtest_setup(item):
    for marker in TOOLS:
        if item.get_closest_marker(marker) is not None:
            require_tool(marker)
