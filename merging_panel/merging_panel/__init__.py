"""The operator panel (merging-panel)."""

DEFAULT_PORT = 8080  # TCP port the panel serves on unless --port says otherwise
