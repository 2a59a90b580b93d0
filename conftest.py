"""Suite-wide fixtures (the shipped cell) and report: which tests are system tests (real node processes over DDS)
and what each kind cost."""

import pytest

from merging_core.system_model import default_model_path, load_model

_DURATIONS: dict[str, list[float]] = {"system": [], "unit": []}


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    report = outcome.get_result()
    if report.when == "call":
        kind = "system" if item.get_closest_marker("system") else "unit"
        _DURATIONS[kind].append(report.duration)


def pytest_terminal_summary(terminalreporter):
    system, unit = _DURATIONS["system"], _DURATIONS["unit"]
    terminalreporter.write_line(
        f"ran {len(unit)} unit tests in {sum(unit):.1f} s and {len(system)} system tests (real node processes) "
        f"in {sum(system):.1f} s; the slowest are listed above (--durations)"
    )


@pytest.fixture(scope="session")
def config_path():
    """The shipped cell's YAML."""
    return default_model_path()


@pytest.fixture(scope="session")
def model(config_path):
    return load_model(config_path)
