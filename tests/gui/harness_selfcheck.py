"""Self-check of tests/guiharness.py: console output reaches the log, main()'s value is the exit
status, an exception in main() is a Traceback in the log.  LINEGEAR_SELFCHECK picks the case."""
import os
import FreeCAD
import FreeCADGui


def main():
    FreeCAD.Console.PrintMessage("selfcheck console message\n")
    gui_log("selfcheck gui_log line; main window %s" % bool(FreeCADGui.getMainWindow()))
    gui_wait(20)
    if os.environ.get("LINEGEAR_SELFCHECK") == "raise":
        raise RuntimeError("selfcheck deliberate failure")
    if os.environ.get("LINEGEAR_SELFCHECK") == "check":
        gui_check(True, "selfcheck passing check")
        gui_check(False, "selfcheck failing check")
        return None
    return 3
