"""The "Rig experiment" task panel in the real FreeCAD GUI (xvfb): ratio from the selected
pair, a missing port reported in the panel, a recording from the simulated rig with the live
plot, and the automatic analysis in both directions."""
import os

from conftest import ROOT
from guiharness import assert_clean, run_gui_macro

MACRO = os.path.join(os.path.dirname(__file__), "gui", "rig_panel_macro.py")


def test_rig_panel_record_and_analyse(tmp_path):
    rc, log = run_gui_macro(MACRO, timeout=180, env={"LINEGEAR_ROOT": ROOT},
                            out_dir=str(tmp_path))
    assert_clean(rc, log)
    assert "CHECK FAIL" not in log
    assert log.count("CHECK ok") >= 16, log[-4000:]
