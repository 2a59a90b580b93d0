"""Separate hosts on one machine for system tests: network namespaces, each joined by a veth pair to a bridge in a
switch namespace, addresses 10.<x>.0.<k>/24 that only this module creates (nothing reaches the host's interfaces).
Needs root (CAP_SYS_ADMIN, CAP_NET_ADMIN); raises NetnsError naming the failed command otherwise."""

from __future__ import annotations

import os
import subprocess
from dataclasses import dataclass, field


class NetnsError(RuntimeError):
    pass


def ip(*arguments: str) -> None:
    run = subprocess.run(["ip", *arguments], capture_output=True, text=True)
    if run.returncode != 0:
        raise NetnsError(f"'ip {' '.join(arguments)}' failed: {run.stderr.strip() or run.stdout.strip()}")


@dataclass
class Hosts:
    """names -> namespace and IPv4 address; create() builds them, delete() removes every namespace it made."""

    names: list[str]
    prefix: str = field(default_factory=lambda: f"mrg{os.getpid() % 100000}")
    namespaces: dict[str, str] = field(default_factory=dict)
    addresses: dict[str, str] = field(default_factory=dict)
    created: list[str] = field(default_factory=list)
    mtu: int = 1500  # bytes, of every link (Ethernet's)

    def create(self) -> None:
        subnet = f"10.{77 + os.getpid() % 100}.0"
        switch = f"{self.prefix}_sw"
        self._add(switch)
        ip("-n", switch, "link", "add", "br0", "type", "bridge")
        ip("-n", switch, "link", "set", "br0", "up")
        for k, name in enumerate(self.names, start=1):
            namespace = f"{self.prefix}_{name}"
            self._add(namespace)
            port = f"p{k}"
            ip("-n", switch, "link", "add", port, "type", "veth", "peer", "name", "eth0", "netns", namespace)
            ip("-n", switch, "link", "set", port, "mtu", str(self.mtu), "master", "br0", "up")
            ip("-n", namespace, "link", "set", "eth0", "mtu", str(self.mtu))
            ip("-n", namespace, "addr", "add", f"{subnet}.{k}/24", "dev", "eth0")
            ip("-n", namespace, "link", "set", "eth0", "up")
            ip("-n", namespace, "link", "set", "lo", "up")
            self.namespaces[name], self.addresses[name] = namespace, f"{subnet}.{k}"

    def _add(self, namespace: str) -> None:
        ip("netns", "add", namespace)
        self.created.append(namespace)

    def delete(self) -> None:
        for namespace in reversed(self.created):
            subprocess.run(["ip", "netns", "del", namespace], capture_output=True)
        self.created.clear()

    def command(self, name: str, command: list[str]) -> list[str]:
        """command run in host name's namespace."""
        return ["ip", "netns", "exec", self.namespaces[name], *command]
