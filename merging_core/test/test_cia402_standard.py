import re

import pytest

from merging_core import cia402_profile as profile
from merging_core import cia402_standard as standard


@pytest.fixture
def vendor_od():
    return standard.load_eds(standard.STANDARD_EDS_FILE, 11)


def edited_eds(tmp_path, section: str, key: str, value: str | None):
    """The vendor EDS with key of [section] set to value (None: the whole section removed)."""
    text = standard.STANDARD_EDS_FILE.read_text()
    if value is None:
        text = re.sub(rf"\[{section}\]\n(?:[^\[]*\n)", "", text)
    else:
        text = re.sub(rf"(\[{section}\][^\[]*?\n{key}=)[^\n]*", rf"\g<1>{value}", text)
    path = tmp_path / "edited.eds"
    path.write_text(text)
    return standard.load_eds(path, 11)


def test_the_vendor_eds_serves_csp_with_what_it_has(vendor_od):
    layout = standard.csp_layout(vendor_od, 11, "vendor")
    assert layout.rpdo == ((profile.CONTROLWORD, 16), (standard.TARGET_POSITION, 32))
    assert layout.tpdos == (((profile.STATUSWORD, 16), (profile.POSITION_ACTUAL, 32)), ((profile.VELOCITY_ACTUAL, 32),))
    assert not layout.reports_force
    assert profile.CONSUMER_HEARTBEAT in layout.protections and standard.QUICK_STOP_DECELERATION in layout.protections
    assert standard.ABORT_CONNECTION_OPTION not in layout.protections  # its EDS lists no 0x6007
    assert any("0x6007" in why for why in layout.unprotected) and any("0x6077" in why for why in layout.unprotected)


def test_an_eds_without_an_object_the_profile_needs_is_refused_naming_it(tmp_path):
    od = edited_eds(tmp_path, "607A", "", None)
    with pytest.raises(standard.EdsError, match=r"drive 11: .* has no 0x607A, which cyclic synchronous position"):
        standard.csp_layout(od, 11, "edited.eds")


def test_an_unmappable_or_read_only_object_is_refused_naming_it(tmp_path):
    od = edited_eds(tmp_path, "607A", "PDOMapping", "0")
    with pytest.raises(standard.EdsError, match=r"drive 11: 0x607A is not PDO-mappable in edited.eds \(RPDO 1\)"):
        standard.csp_layout(od, 11, "edited.eds")
    od = edited_eds(tmp_path, "6060", "AccessType", "ro")
    with pytest.raises(standard.EdsError, match=r"drive 11: 0x6060 is read-only"):
        standard.csp_layout(od, 11, "edited.eds")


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
