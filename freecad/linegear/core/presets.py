"""The shipped example designs (``examples/`` in the add-on folder) as presets."""
from __future__ import annotations

import os
from typing import Dict

from .design import load_design, read_design
from .params import PairParameters

EXAMPLES_DIR = os.path.normpath(os.path.join(os.path.dirname(__file__), "..", "..", "..",
                                             "examples"))
# preset key -> file name; the order is the order shown to users
PRESETS = {
    "table1_no1": "table1_no1.toml",
    "table1_no2": "table1_no2.toml",
    "table1_no3": "table1_no3.toml",
    "parallel_0deg": "parallel_0deg.toml",
    "intersecting_60deg": "intersecting_60deg.toml",
    "intersecting_120deg": "intersecting_120deg.toml",
}
DEFAULT = "table1_no2"


def preset_path(key: str) -> str:
    return os.path.join(EXAMPLES_DIR, PRESETS[key])


def preset_design(key: str = DEFAULT) -> Dict:
    return read_design(preset_path(key))


def preset(key: str = DEFAULT) -> PairParameters:
    return load_design(preset_path(key))
