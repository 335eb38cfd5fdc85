"""pytest plugin of lvictl's test suites (python/tests, tests/view): a skipped test is a failed
test (tools/test.sh), so every skip is turned into a failure. Loaded by their conftest.py files
(`pytest_plugins`); the build copies it next to the lvictl package (build/python, the suites'
PYTHONPATH). Not part of the installed package."""
import pytest


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """Turns a skip into a failure that says so."""
    outcome = yield
    rep = outcome.get_result()
    if rep.skipped:
        rep.outcome = "failed"
        rep.longrepr = f"skipped tests fail the suite: {rep.longrepr}"
