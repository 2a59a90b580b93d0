"""Suite-wide fixtures (the shipped cell), the one hypothesis profile, and the report: which tests are system tests
(real node processes over DDS) and what each kind cost.

Hypothesis: every property test runs under the profile "merging" (no per-example deadline, which a VM pause trips;
the too_slow health check off for the planner's properties; each test's own fixed max_examples) with one seed for
the session, drawn at random unless --hypothesis-seed gives it, and printed in the header so that a failure can be
replayed exactly."""

import secrets

import pytest
from hypothesis import HealthCheck, settings

from merging_core.system_model import default_model_path, load_model

settings.register_profile(
    "merging", deadline=None, print_blob=True, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large]
)
settings.load_profile("merging")

_DURATIONS: dict[str, list[float]] = {"system": [], "unit": []}


@pytest.hookimpl(tryfirst=True)
def pytest_configure(config):
    """One hypothesis seed for the session (before hypothesis' own plugin reads the option)."""
    if config.getoption("hypothesis_seed", default=None) is None:
        config.option.hypothesis_seed = str(secrets.randbelow(2**32))


def pytest_report_header(config):
    seed = config.getoption("hypothesis_seed")
    return f"hypothesis profile 'merging', seed {seed} (replay a failure with --hypothesis-seed={seed})"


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
    terminalreporter.write_line(f"hypothesis seed {terminalreporter.config.getoption('hypothesis_seed')}")


@pytest.fixture(scope="session")
def config_path():
    """The shipped cell's YAML."""
    return default_model_path()


@pytest.fixture(scope="session")
def model(config_path):
    return load_model(config_path)
