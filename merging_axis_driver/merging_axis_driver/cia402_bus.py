"""One positioner's CAN bus seen from its driver as NMT master (python-canopen on python-can), ROS-free: what every
drive profile shares (merging_axis_driver.cia402_master for table, merging_axis_driver.cyclic_master for csp). SI units
inside, times in ns of the common clock.

- connect: the drives' nodes from their EDS, their heartbeats and emergencies watched, and the master heartbeat as
  the interface's cyclic transmission (python-can send_periodic: the kernel's broadcast manager on SocketCAN, the bus
  host's server here), from connect to close, independent of this process's scheduling.
- identify: waits for each drive's device type (0x1000) and checks that it is a CiA 402 device.
- enable: the power state machine to OPERATION ENABLED (a fault reset first).
- a heartbeat whose NMT state is not operational counts as missing (a rebooted drive in pre-operational is not
  executing); an emergency of the error-reset class (0x00xx) is no fault.
"""

from __future__ import annotations

import collections
import threading
import time
from collections.abc import Callable

import canopen

from merging_core import cia402_profile as profile
from merging_core import cia402_standard as standard

STATE_TIMEOUT = 1.0  # s for a drive to reach a power state it was commanded to
CONNECT_RETRY = 0.5  # s between attempts to reach drives that do not answer yet
SDO_TIMEOUT, SDO_RETRIES = 1.0, 3  # s per SDO response and retries (the emulated drives share a loaded core)
ERROR_RESET_CLASS = 0xFF00  # EMCY codes 0x00xx: error reset or no error


class Cia402Error(RuntimeError):
    """A drive that cannot be brought up or loaded; the message names the drive and the value."""


class Cia402Bus:
    """One positioner's bus: its three drives (x, y, z) from eds and this driver as NMT master."""

    def __init__(self, positioner, node_ids, config, eds, now_ns: Callable[[], int]):
        """positioner: merging_core.system_model.Positioner; config: its Canopen; eds: the drives' EDS file;
        now_ns: the common clock (ns)."""
        self.joint_names = positioner.joint_names
        self.config, self.eds = config, str(eds)
        self.now_ns = now_ns
        self.units = profile.axis_units(positioner, config.increments_per_metre)
        self.network = canopen.Network()
        self.nodes = [canopen.RemoteNode(node_id, self.eds) for node_id in node_ids]
        self.lock = threading.Lock()
        self.heartbeats: dict[int, int] = {}  # drive -> ns of its newest heartbeat in NMT operational
        self.emergencies: collections.deque[tuple[str, bool]] = collections.deque()  # (why, on the path)
        self.warnings: collections.deque[str] = collections.deque()  # what needs no stop, for the log
        self.heartbeat_task = None
        self.latest_report = None  # the profile's DriveReport of the newest SYNC answered
        self.ready_ns = 0  # when the drives were enabled
        self.ready = False

    def name(self, k: int) -> str:
        return f"drive {self.nodes[k].id} ({self.joint_names[k]})"

    def connect(self, interface: str, channel: str) -> None:
        for k, node in enumerate(self.nodes):
            self.network.add_node(node)
            node.nmt.add_heartbeat_callback(self._heartbeat_callback(k))
            node.emcy.add_callback(self._emcy_callback(k))
        self.subscribe()
        self.network.connect(interface=interface, channel=channel, receive_own_messages=self.hears_own_frames)
        self.heartbeat_task = self.network.send_periodic(
            0x700 + self.config.master_node_id, bytes([profile.NMT_OPERATIONAL]), self.config.heartbeat_period
        )

    hears_own_frames = False  # whether the profile needs the bus's own SYNC frames back, with their timestamps

    def subscribe(self) -> None:
        """The profile's TPDO callbacks, before the bus is connected."""

    def close(self) -> None:
        if self.heartbeat_task is not None:
            self.heartbeat_task.stop()
        self.network.disconnect()

    def _heartbeat_callback(self, k: int):
        def on_heartbeat(state: int) -> None:
            if state == profile.NMT_OPERATIONAL or not self.ready:
                self.heartbeats[k] = self.now_ns()

        return on_heartbeat

    def on_path_emergency(self, code: int) -> bool:
        """Whether the drives still follow the path after this emergency (the profile's)."""
        return False

    def _emcy_callback(self, k: int):
        def on_emcy(error) -> None:
            if error.code & ERROR_RESET_CLASS == 0:
                return  # error reset: the drive's fault is gone
            if error.code == profile.EMCY_HEARTBEAT:
                self.warnings.append(f"{self.name(k)} missed this master's heartbeat")
                if self.on_path_emergency(error.code):
                    return
            self.emergencies.append(
                (
                    f"{self.joint_names[k]}: drive {self.nodes[k].id} EMCY 0x{error.code:04X} "
                    f"({error.get_desc() or 'manufacturer'})",
                    self.on_path_emergency(error.code),
                )
            )

        return on_emcy

    def identify(self, stop: threading.Event) -> bool:
        """Wait until every drive answers, and check its device type; False when stop was set first; Cia402Error
        naming the drive otherwise."""
        for k, node in enumerate(self.nodes):
            node.sdo.RESPONSE_TIMEOUT, node.sdo.MAX_RETRIES = SDO_TIMEOUT, SDO_RETRIES
            while not stop.is_set():
                try:
                    device_type = node.sdo[profile.DEVICE_TYPE].raw
                    break
                except canopen.SdoCommunicationError:
                    time.sleep(CONNECT_RETRY)
                except canopen.SdoAbortedError as error:
                    raise Cia402Error(f"{self.name(k)}: device type 0x1000 refused: {error}") from error
            if stop.is_set():
                return False
            self.check_device_type(k, device_type)
        return True

    def check_device_type(self, k: int, device_type: int) -> None:
        if not standard.is_drive_profile(device_type):
            raise Cia402Error(
                f"{self.name(k)}: device type 0x{device_type:08X} is not a CiA 402 drive (low 16 bits 0x0192)"
            )

    def enable(self, k: int) -> None:
        """The power state machine of drive k to OPERATION ENABLED."""
        node = self.nodes[k]
        if profile.power_state(node.sdo[profile.STATUSWORD].raw) in profile.FAULT_STATES:
            node.sdo[profile.CONTROLWORD].raw = 0
            node.sdo[profile.CONTROLWORD].raw = profile.FAULT_RESET
        for command, state in profile.ENABLE_SEQUENCE:
            node.sdo[profile.CONTROLWORD].raw = command
            deadline = time.monotonic() + STATE_TIMEOUT
            while (reached := profile.power_state(node.sdo[profile.STATUSWORD].raw)) != state:
                if time.monotonic() > deadline:
                    raise Cia402Error(
                        f"{self.name(k)}: in {reached} {STATE_TIMEOUT:.1f} s after controlword 0x{command:04X}, "
                        f"expected {state}"
                    )
                time.sleep(0.01)

    def unprotected(self) -> list[str]:
        """What the drives cannot protect against, for the bring-up's log (nothing the profile knows of)."""
        return []

    def heartbeat_times(self) -> list[int]:
        """ns of each drive's newest heartbeat in NMT operational (of the bring-up for one never heard)."""
        return [self.heartbeats.get(k, self.ready_ns) for k in range(len(self.nodes))]

    def drive_fault(self) -> tuple[str, bool] | None:
        """(why, on_path): an emergency heard, or a drive whose newest report's statusword shows a fault or a
        following error; on_path when the drives still follow the path (an emergency of ON_PATH_EMERGENCIES: they
        keep to their authority). None if none."""
        if self.emergencies:
            return self.emergencies.popleft()
        report = self.latest_report
        if report is None:
            return None
        for k, word in enumerate(report.statuswords):
            state = profile.power_state(word)
            if state is not profile.PowerState.OPERATION_ENABLED or word & profile.FOLLOWING_ERROR_BIT:
                what = "following error" if word & profile.FOLLOWING_ERROR_BIT else state
                return (
                    f"{self.joint_names[k]}: drive {self.nodes[k].id} reports {what} (statusword 0x{word:04X})",
                    False,
                )
        return None


def map_pdo(pdo_map, layout, cob_id: int, transmission: int) -> None:
    """Map layout ((index, subindex, bits), ...) into a PDO with this COB-ID and transmission type, enabled, and
    write it."""
    pdo_map.clear()
    for index, subindex, bits in layout:
        pdo_map.add_variable(index, subindex, bits)
    pdo_map.cob_id, pdo_map.trans_type, pdo_map.enabled = cob_id, transmission, True
    pdo_map.save()
