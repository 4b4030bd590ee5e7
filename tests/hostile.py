"""Hostile model files for the safe-loading tests: a pickle that writes a marker file when
it is unpickled (what a malicious model would do), and SB3 zips that carry it."""

from __future__ import annotations

import base64
import json
import pickle
import zipfile
from pathlib import Path


class Payload:
    """Unpickling this runs ``open(marker, 'w')``: what a hostile model file would do."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (exec, (f"open({str(self.marker)!r}, 'w').write('pwned')",))


def payload_bytes(marker: Path) -> bytes:
    """The pickled :class:`Payload`."""
    return pickle.dumps(Payload(marker))


def inject_zip(zip_path: Path, marker: Path) -> None:
    """Replace the cloudpickled observation space in an SB3 zip's ``data`` by the payload."""
    with zipfile.ZipFile(zip_path) as archive:
        entries = {n: archive.read(n) for n in archive.namelist()}
    data = json.loads(entries["data"])
    data["observation_space"][":serialized:"] = base64.b64encode(payload_bytes(marker)).decode()
    entries["data"] = json.dumps(data).encode()
    with zipfile.ZipFile(zip_path, "w") as archive:
        for name, raw in entries.items():
            archive.writestr(name, raw)
