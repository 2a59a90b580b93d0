"""The CiA 402 power state machine as the profile (CiA 402-2, device control) defines it, table by table: every
state, every command; and each statusword reads back as its state."""

import pytest

from merging_core.cia402_profile import (
    DISABLE_VOLTAGE,
    ENABLE_OPERATION,
    FAULT_RESET,
    FOLLOWING_ERROR_BIT,
    QUICK_STOP,
    SHUTDOWN,
    SWITCH_ON,
    PowerState,
    next_state,
    power_state,
    statusword,
)

S = PowerState
RUNNING = [S.SWITCH_ON_DISABLED, S.READY_TO_SWITCH_ON, S.SWITCHED_ON, S.OPERATION_ENABLED, S.QUICK_STOP_ACTIVE]
# state -> the state after each command, CiA 402 transitions 2-12 and 16 (unchanged where none is defined)
TABLE = {
    S.SWITCH_ON_DISABLED: {SHUTDOWN: S.READY_TO_SWITCH_ON, SWITCH_ON: S.SWITCH_ON_DISABLED,
                           ENABLE_OPERATION: S.SWITCH_ON_DISABLED, DISABLE_VOLTAGE: S.SWITCH_ON_DISABLED,
                           QUICK_STOP: S.SWITCH_ON_DISABLED},
    S.READY_TO_SWITCH_ON: {SHUTDOWN: S.READY_TO_SWITCH_ON, SWITCH_ON: S.SWITCHED_ON,
                           ENABLE_OPERATION: S.READY_TO_SWITCH_ON, DISABLE_VOLTAGE: S.SWITCH_ON_DISABLED,
                           QUICK_STOP: S.SWITCH_ON_DISABLED},
    S.SWITCHED_ON: {SHUTDOWN: S.READY_TO_SWITCH_ON, SWITCH_ON: S.SWITCHED_ON, ENABLE_OPERATION: S.OPERATION_ENABLED,
                    DISABLE_VOLTAGE: S.SWITCH_ON_DISABLED, QUICK_STOP: S.SWITCH_ON_DISABLED},
    S.OPERATION_ENABLED: {SHUTDOWN: S.READY_TO_SWITCH_ON, SWITCH_ON: S.SWITCHED_ON,
                          ENABLE_OPERATION: S.OPERATION_ENABLED, DISABLE_VOLTAGE: S.SWITCH_ON_DISABLED,
                          QUICK_STOP: S.QUICK_STOP_ACTIVE},
    S.QUICK_STOP_ACTIVE: {ENABLE_OPERATION: S.OPERATION_ENABLED, DISABLE_VOLTAGE: S.SWITCH_ON_DISABLED,
                          QUICK_STOP: S.SWITCH_ON_DISABLED},
}  # fmt: skip


@pytest.mark.parametrize(
    "state, command, after", [(state, command, after) for state, row in TABLE.items() for command, after in row.items()]
)
def test_each_command_leads_where_the_profile_says(state, command, after):
    assert next_state(state, command, 0) is after


@pytest.mark.parametrize("state", [S.FAULT, S.FAULT_REACTION_ACTIVE])
def test_a_fault_is_left_only_on_the_rising_edge_of_fault_reset_and_only_once_reacted(state):
    for command in (SHUTDOWN, SWITCH_ON, ENABLE_OPERATION, DISABLE_VOLTAGE):
        assert next_state(state, command, 0) is state
    assert next_state(state, FAULT_RESET, FAULT_RESET) is state  # held, not rising
    assert next_state(state, FAULT_RESET, 0) is (S.SWITCH_ON_DISABLED if state is S.FAULT else state)


@pytest.mark.parametrize("state", list(PowerState))
@pytest.mark.parametrize("following_error", [False, True])
def test_every_statusword_reads_back_as_its_state(state, following_error):
    word = statusword(state, following_error)
    assert power_state(word) is state
    assert bool(word & FOLLOWING_ERROR_BIT) is following_error
    assert bool(word & 0x10) is (state in RUNNING[2:])  # voltage enabled with the power stage on
