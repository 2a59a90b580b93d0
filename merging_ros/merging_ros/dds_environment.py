"""The DDS settings of the project's processes, as environment variables (no ROS import: env.sh runs it).

- UDP, no shared memory: FASTDDS_BUILTIN_TRANSPORTS=UDPv4 unless the environment sets it. A killed process leaves
  its shared-memory segments behind, and the clean-up of them (Fast DDS's watchdog, in every process at once ~3 s
  after a kill) held drivers off; a cell whose nodes run on separate hosts uses UDP anyway.
- This host only: where the environment asks for it (ROS_AUTOMATIC_DISCOVERY_RANGE LOCALHOST or unset, no
  ROS_DISCOVERY_SERVER, no Fast DDS profile file of its own), the profile config/fastdds_loopback.xml (UDP on
  127.0.0.1, no multicast) with ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT. LOCALHOST itself is not kept:
  with it rmw_fastrtps (Jazzy) adds the shared-memory transport whatever FASTDDS_BUILTIN_TRANSPORTS says, and a
  writer that matches a new reader over shared memory opens the reader's port while holding the writer's lock,
  sleeping until that port is ready. Every publish of the process waited behind it: drivers' control loops held
  off 300-450 ms whenever a participant joined or left (seen in gdb: the loop thread in DataWriterImpl's lock,
  the discovery thread in SharedMemGlobal::open_port_internal's sleep), so peers saw a heartbeat missing for
  400 ms and stopped the cell. With this profile the same joins hold no driver off for more than ~80 ms.
- Elsewhere (another range, a discovery server, the environment's own profile): the environment as it is, without
  this profile.

`python -m merging_ros.dds_environment` prints the shell commands that apply it to the current environment.
"""

from __future__ import annotations

import os
import shlex
from collections.abc import Mapping
from pathlib import Path

BUILTIN_TRANSPORTS = "FASTDDS_BUILTIN_TRANSPORTS"
PROFILES_FILE = "FASTRTPS_DEFAULT_PROFILES_FILE"
DISCOVERY_RANGE = "ROS_AUTOMATIC_DISCOVERY_RANGE"
LOOPBACK_PROFILE = Path(__file__).resolve().parent / "config" / "fastdds_loopback.xml"


def dds_environment(environment: Mapping[str, str]) -> dict[str, str]:
    """environment with the project's DDS settings (the module docstring says which)."""
    result = dict(environment)
    result.setdefault(BUILTIN_TRANSPORTS, "UDPv4")
    ours = result.get(PROFILES_FILE) == str(LOOPBACK_PROFILE)
    discovery_range = result.get(DISCOVERY_RANGE, "LOCALHOST")
    host_only = (
        not result.get("ROS_DISCOVERY_SERVER")
        and (ours or not result.get(PROFILES_FILE))
        and (discovery_range == "LOCALHOST" or (ours and discovery_range == "SYSTEM_DEFAULT"))
    )
    if host_only:
        result[PROFILES_FILE], result[DISCOVERY_RANGE] = str(LOOPBACK_PROFILE), "SYSTEM_DEFAULT"
    elif ours:
        del result[PROFILES_FILE]
    return result


def shell_commands(environment: Mapping[str, str]) -> str:
    """The export / unset lines that turn environment into dds_environment(environment)."""
    wanted = dds_environment(environment)
    lines = [f"export {key}={shlex.quote(value)}" for key, value in wanted.items() if environment.get(key) != value]
    lines += [f"unset {key}" for key in environment if key not in wanted]
    return "\n".join(lines)


if __name__ == "__main__":
    print(shell_commands(os.environ))
