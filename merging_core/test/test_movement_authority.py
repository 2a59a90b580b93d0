"""Movement authority on the common grid: a grant's ramp starts at the latest grid instant within the lead, never
sooner than the shortest lead; a heard command grants its ramp, or nothing for a heartbeat."""

from hypothesis import given
from hypothesis import strategies as st

from merging_core.movement_authority import AUTHORITY_STEP_NS, HeardCommand, authority_start_ns, shortest_lead

NOW_NS = st.integers(0, 10**15)
LEAD = st.floats(0.1, 5.0)


@given(NOW_NS, LEAD)
def test_the_ramp_starts_on_the_grid_between_the_shortest_lead_and_the_lead(now_ns, lead):
    start_ns = authority_start_ns(now_ns, lead)
    assert start_ns % AUTHORITY_STEP_NS == 0
    assert now_ns + shortest_lead(lead) * 1e9 - 1 < start_ns <= now_ns + round(lead * 1e9)


@given(NOW_NS, LEAD)
def test_grants_within_one_grid_step_share_their_ramp_start(now_ns, lead):
    start_ns = authority_start_ns(now_ns, lead)
    assert authority_start_ns(start_ns - round(lead * 1e9), lead) == start_ns


def test_a_heartbeat_grants_nothing_and_a_command_its_ramp_designed_once():
    heartbeat = HeardCommand(1.0, 2.0, 0.0, 0.0, 0.0, 0.0, False)
    assert not heartbeat.grants and heartbeat.grant() is None
    command = HeardCommand(1.0, 2.0, 2.75, 4.0, 80.0, 0.0, True, "/positioner_1/axis_driver", "following error")
    grant = command.grant()
    assert grant.stopping and grant.trajectory_start == 2.0 and grant.ramp.start == 2.75
    assert (grant.origin, grant.reason) == ("/positioner_1/axis_driver", "following error")
    assert command.grant().ramp is grant.ramp  # the same ramp, designed once
