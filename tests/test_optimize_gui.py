"""The "Optimise sliding" task panel in the real FreeCAD GUI (xvfb): run θ1, m1 free on Table 1
No. 1, the curves and table show, Apply is one undo step, undo restores the pair."""
import os

from conftest import ROOT
from guiharness import assert_clean, run_gui_macro

MACRO = os.path.join(os.path.dirname(__file__), "gui", "optimize_panel_macro.py")


def test_optimize_panel_run_apply_undo():
    rc, log = run_gui_macro(MACRO, timeout=300, env={"LINEGEAR_ROOT": ROOT})
    assert_clean(rc, log)
    assert "CHECK FAIL" not in log
    assert log.count("CHECK ok") >= 15, log[-4000:]
