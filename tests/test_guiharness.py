"""The GUI harness itself (one FreeCAD launch per case, ~5 s each)."""
import os

from guiharness import run_gui_macro

MACRO = os.path.join(os.path.dirname(__file__), "gui", "harness_selfcheck.py")


def test_status_and_console_reach_the_caller():
    rc, log = run_gui_macro(MACRO, timeout=120)
    assert rc == 3, log
    assert "selfcheck console message" in log
    assert "selfcheck gui_log line; main window True" in log
    assert "Traceback" not in log


def test_exception_in_macro_is_a_traceback_and_exit_1():
    rc, log = run_gui_macro(MACRO, timeout=120, env={"LINEGEAR_SELFCHECK": "raise"})
    assert rc == 1, log
    assert "Traceback" in log and "selfcheck deliberate failure" in log


def test_a_failed_gui_check_fails_the_run():
    rc, log = run_gui_macro(MACRO, timeout=120, env={"LINEGEAR_SELFCHECK": "check"})
    assert rc == 1, log
    assert "CHECK ok selfcheck passing check" in log
    assert "CHECK FAIL selfcheck failing check" in log
