"""The backend names: each node and tool takes them from one enum, and an unknown one is refused with the
choices."""

import pytest

from merging_ros.backends import BACKEND_HELP, DEFAULT_BACKEND, Backend, backend_of


def test_every_backend_is_reached_by_its_name_and_listed_in_the_help():
    for backend in Backend:
        assert backend_of(backend.value) is backend and backend.value in BACKEND_HELP
    assert DEFAULT_BACKEND is Backend.SIM


def test_an_unknown_backend_is_refused_with_the_choices():
    with pytest.raises(ValueError, match=r"backend 'ethercat': expected one of \['sim', 'cia402'\]"):
        backend_of("ethercat")
