import re

import pytest

from merging_core import cia402_profile as profile
from merging_core import cia402_standard as standard

CSP, IP = standard.CYCLIC_SYNCHRONOUS_POSITION, standard.INTERPOLATED_POSITION
CSP_EDS, IP_EDS = standard.default_eds(CSP), standard.default_eds(IP)


@pytest.fixture
def vendor_od():
    return standard.load_eds(CSP_EDS, 11)


def edited_eds(tmp_path, section: str, key: str, value: str | None):
    """The vendor EDS with key of [section] set to value (None: the whole section removed)."""
    text = CSP_EDS.read_text()
    if value is None:
        text = re.sub(rf"\[{section}\]\n(?:[^\[]*\n)", "", text)
    else:
        text = re.sub(rf"(\[{section}\][^\[]*?\n{key}=)[^\n]*", rf"\g<1>{value}", text)
    path = tmp_path / "edited.eds"
    path.write_text(text)
    return standard.load_eds(path, 11)


def test_the_vendor_eds_serves_csp_with_what_it_has(vendor_od):
    layout = standard.cyclic_layout(vendor_od, 11, "vendor", CSP)
    assert layout.rpdo == ((profile.CONTROLWORD, 0, 16), (standard.TARGET_POSITION, 0, 32))
    assert layout.tpdos == (
        ((profile.STATUSWORD, 0, 16), (profile.POSITION_ACTUAL, 0, 32)),
        ((profile.VELOCITY_ACTUAL, 0, 32),),
    )
    assert layout.buffer_depth == 1 and not layout.guarding
    assert not layout.reports_force
    assert profile.CONSUMER_HEARTBEAT in layout.protections and standard.QUICK_STOP_DECELERATION in layout.protections
    assert standard.ABORT_CONNECTION_OPTION not in layout.protections  # its EDS lists no 0x6007
    assert any("0x6007" in why for why in layout.unprotected) and any("0x6077" in why for why in layout.unprotected)


def test_an_eds_without_an_object_the_profile_needs_is_refused_naming_it(tmp_path):
    od = edited_eds(tmp_path, "607A", "", None)
    with pytest.raises(standard.EdsError, match=r"drive 11: .* has no 0x607A, which cyclic synchronous position"):
        standard.cyclic_layout(od, 11, "edited.eds", CSP)


def test_an_unmappable_or_read_only_object_is_refused_naming_it(tmp_path):
    od = edited_eds(tmp_path, "607A", "PDOMapping", "0")
    with pytest.raises(standard.EdsError, match=r"drive 11: 0x607A sub 0 is not PDO-mappable in edited.eds \(RPDO 1\)"):
        standard.cyclic_layout(od, 11, "edited.eds", CSP)
    od = edited_eds(tmp_path, "6060", "AccessType", "ro")
    with pytest.raises(standard.EdsError, match=r"drive 11: 0x6060 sub 0 is read-only"):
        standard.cyclic_layout(od, 11, "edited.eds", CSP)


def test_a_missing_or_unreadable_eds_is_refused_naming_the_file(tmp_path):
    with pytest.raises(standard.EdsError, match=r"drive 12: EDS .*nowhere.eds does not exist"):
        standard.load_eds(tmp_path / "nowhere.eds", 12)
    broken = tmp_path / "broken.eds"
    broken.write_text("ParameterName=Device type, outside any section\n")
    with pytest.raises(standard.EdsError, match=r"drive 12: EDS .*broken.eds cannot be read"):
        standard.load_eds(broken, 12)


def test_device_type_modes_and_interpolation_period():
    assert standard.is_drive_profile(0x00060192) and standard.is_drive_profile(0xFFFF0192)
    assert not standard.is_drive_profile(0x00020191)
    assert standard.supports_mode(165, standard.CYCLIC_SYNCHRONOUS_POSITION)  # the vendor EDS's 0x6502
    assert not standard.supports_mode(0x05, standard.CYCLIC_SYNCHRONOUS_POSITION)
    assert standard.interpolation_period(0.02) == (20, -3)
    assert standard.period_of(*standard.interpolation_period(0.04)) == pytest.approx(0.04)
    with pytest.raises(ValueError, match=r"0\.3 s: 0x60C2 holds 1\.\.255 ms"):
        standard.interpolation_period(0.3)


def test_interpolated_position_from_a_drive_with_a_buffer_and_node_guarding():
    """Ingenia's Everest XCR: 0x60C1 sub 1 as the set-point, a FIFO of 16 (the master keeps IP_BUFFER_DEPTH), node
    guarding where it has no heartbeat consumer; ros2_canopen's slave has no 0x60C1 for ip."""
    od = standard.load_eds(IP_EDS, 21)
    layout = standard.cyclic_layout(od, 21, "xcr", IP)
    assert layout.rpdo == ((profile.CONTROLWORD, 0, 16), (standard.INTERPOLATION_DATA_RECORD, 1, 32))
    assert layout.set_point == (standard.INTERPOLATION_DATA_RECORD, 1)
    assert layout.buffer_depth == standard.IP_BUFFER_DEPTH and layout.guarding and layout.reports_force
    assert not any("lost master" in why for why in layout.unprotected)
    csp = standard.cyclic_layout(od, 21, "xcr", CSP)
    assert csp.buffer_depth == 1
    with pytest.raises(standard.EdsError, match=r"drive 21: .* has no 0x60C1, which interpolated position needs"):
        standard.cyclic_layout(standard.load_eds(CSP_EDS, 21), 21, "slave", IP)


def test_values_outside_the_limits_an_eds_gives_are_refused():
    od = standard.load_eds(standard.VENDOR_EDS_DIRECTORY / "maxon_epos4.eds", 11)
    assert not standard.within_limits(od, standard.FOLLOWING_ERROR_TIMEOUT, 0, 50)  # its 0x6066 is 0..0
    assert standard.within_limits(od, standard.FOLLOWING_ERROR_TIMEOUT, 0, 0)
    assert not standard.within_limits(od, 0x2FFF, 0, 0)  # an object it lacks
