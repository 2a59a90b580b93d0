"""Every interface of merging_interfaces imports after setup, and is installed as text for recorders."""

from pathlib import Path

from ament_index_python.packages import get_package_share_directory

import merging_interfaces.action as actions
import merging_interfaces.msg as messages
import merging_interfaces.srv as services
from merging_core.errors import ErrorCode

SOURCE = Path(__file__).resolve().parents[1] / "merging_interfaces"


def test_every_interface_imports_and_is_installed():
    share = Path(get_package_share_directory("merging_interfaces"))
    for kind, module in (("msg", messages), ("srv", services), ("action", actions)):
        files = sorted((SOURCE / kind).glob(f"*.{kind}"))
        assert files
        for path in files:
            interface = getattr(module, path.stem)
            assert interface is not None
            assert (share / kind / path.name).read_text() == path.read_text()


def test_error_codes_match_the_planning_core():
    for code in ErrorCode:
        assert getattr(messages.MergePlan, code.name) == code.value
