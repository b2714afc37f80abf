"""The workbench in a FreeCAD whose Python cannot import scipy, pyserial or matplotlib (one GUI
launch, ~10 s): it loads from start-up, makes a pair, and the commands needing them say so.

A throw-away user dir holds Mod/LineGear (the checkout) and Mod/LineGearTestBlocker
(tests/gui/blocker_mod: its Init.py, run before any InitGui.py, blocks those imports)."""
import json
import os
import shutil
import tempfile

import pytest

from guiharness import ROOT, assert_clean, run_gui_macro

HERE = os.path.dirname(__file__)
OUT = os.path.join(ROOT, "build", "gui")

pytestmark = pytest.mark.skipif(shutil.which("freecad") is None or shutil.which("xvfb-run")
                                is None, reason="needs the FreeCAD GUI and xvfb-run")


def test_workbench_without_optional_modules():
    home = tempfile.mkdtemp(prefix="linegear-nodeps-")
    os.makedirs(os.path.join(home, "Mod"))
    os.symlink(ROOT, os.path.join(home, "Mod", "LineGear"))
    os.symlink(os.path.join(HERE, "gui", "blocker_mod"),
               os.path.join(home, "Mod", "LineGearTestBlocker"))
    results_path = os.path.join(OUT, "nodeps_results.json")
    if os.path.exists(results_path):
        os.remove(results_path)
    rc, log = run_gui_macro(os.path.join(HERE, "gui", "nodeps_macro.py"), timeout=240,
                            env={"FREECAD_USER_HOME": home}, out_dir=OUT)
    assert os.path.exists(results_path), log[-6000:]
    with open(results_path) as fh:
        results = json.load(fh)
    failed = {k: d for k, (ok, d) in results.items() if not ok}
    assert len(results) >= 8 and not failed, (failed, log[-6000:])
    assert_clean(rc, log)
    shutil.rmtree(home, ignore_errors=True)
