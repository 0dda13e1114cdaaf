"""Where benchmarks write: ``results/<name>.json`` (and PNG plots) under a chosen folder."""

from __future__ import annotations

import json
import pathlib
import platform
import sys
import time
from typing import Any


def write_json(folder: pathlib.Path, name: str, payload: dict[str, Any], command: str) -> pathlib.Path:
    """Write ``payload`` with the command that reproduces it and the machine it ran on."""
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.json"
    record = {
        "command": command,
        "date": time.strftime("%Y-%m-%d %H:%M:%S"),
        "machine": {"python": sys.version.split()[0], "platform": platform.platform(), "processor": platform.processor()},
        **payload,
    }
    path.write_text(json.dumps(record, indent=2))
    return path
