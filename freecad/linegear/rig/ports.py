"""Serial-port listing (pyserial)."""
from __future__ import annotations

from typing import List, Tuple


def list_ports() -> List[Tuple[str, str, str]]:
    """(device, description, hardware id) of every serial port pyserial finds, sorted.
    Pseudo-terminals (``linegear rig simulate``) are not listed: use the path it prints."""
    from serial.tools import list_ports as lp
    found = [(p.device, p.description or "", p.hwid or "") for p in lp.comports()]
    return sorted(found)
