"""GUI test of the "Rig experiment" task panel: the design ratio comes from the selected pair,
a missing port is a clear error in the panel, then a real recording from the simulated rig on a
pseudo-terminal with a live plot, and the automatic analysis (both directions, Fig. 10 plot).
Prints CHECK lines; exit status 0 only when every check holds."""
import os
import threading

import FreeCAD
import FreeCADGui


class _PairStandIn:
    """A stand-in with the contract the panel relies on — ``Proxy.Type == "LineGearPair"`` and a
    ``Ratio`` property — so the test does not wait ~20 s for a real pair's solids."""
    Type = "LineGearPair"

    def __init__(self, obj):
        obj.addProperty("App::PropertyFloat", "Ratio", "Pair", "transmission ratio i")
        obj.Ratio = 8.0
        obj.Proxy = self

    def execute(self, obj):
        pass

    def __getstate__(self):
        return None

    def __setstate__(self, state):
        return None


def main():
    from freecad.linegear.gui.rig_panel import RigTaskPanel
    from freecad.linegear.rig.simulator import PtySimulator, RigModel
    check = gui_check                       # the harness logs it and fails the run on FAIL

    def wait_until(cond, seconds):
        for _ in range(int(seconds * 10)):
            if cond():
                return True
            gui_wait(100)
        return cond()

    out_dir = GUI_OUT or os.getcwd()
    doc = FreeCAD.newDocument("RigPanelTest")
    pair = doc.addObject("App::FeaturePython", "Pair")
    _PairStandIn(pair)
    FreeCADGui.Selection.clearSelection()
    FreeCADGui.Selection.addSelection(pair)
    panel = RigTaskPanel()
    FreeCADGui.Control.showDialog(panel)
    gui_wait(200)
    check(panel.ratio.value() == 8.0, "design ratio from the selected pair: %g"
          % panel.ratio.value())

    # a port that does not exist: an error in the panel, no traceback
    panel.port.setEditText("/dev/linegear-no-such-port")
    panel.out.setText(os.path.join(out_dir, "rig_missing.csv"))
    check(panel.start_recording(), "recording thread started")
    check(wait_until(lambda: not panel.running(), 10) and panel.wait(5), "thread ended")
    check(panel.error is not None and "no such device" in panel.error,
          "missing port reported: %s" % panel.error)
    check("no such device" in panel.status.text(), "shown in the panel")

    # the simulated rig, in real time, reversing every 1.2 s
    model = RigModel(8.0, speed_rpm=120.0, period_ms=5.0, reverse_after=1.2, ramp=0.1, seed=2)
    sim = PtySimulator(model, corrupt=0.02, realtime=True, header_every=20, seed=2)
    stop = threading.Event()
    t = threading.Thread(target=sim.run, kwargs=dict(duration=60.0, stop_event=stop),
                         daemon=True)
    t.start()
    csv_path = os.path.join(out_dir, "rig_panel.csv")
    panel.port.setEditText(sim.device)
    panel.out.setText(csv_path)
    panel.interval.setValue(0.05)
    panel.seconds.setValue(3.0)
    try:
        check(panel.start_recording(), "recording from %s" % sim.device)
        gui_wait(1500)
        check(panel.running() and len(panel._xs) > 50,
              "live plot fills while recording (%d points)" % len(panel._xs))
        check("samples" in panel.status.text(), "progress shown: %s" % panel.status.text())
        check(wait_until(lambda: not panel.running(), 15) and panel.wait(5), "recording ended")
    finally:
        stop.set()
        t.join(5)
        sim.unplug()
    res = panel.result
    check(res is not None and res.status == "time" and res.samples > 400,
          "recorded: %s" % (res.summary() if res else panel.error))
    check(res is not None and res.counts.get("checksum", 0) + res.counts.get("malformed", 0) > 0,
          "corrupt lines counted")
    a = panel.analysis
    check(a is not None, "analysed automatically: %s" % panel.report.toPlainText()[:300])
    if a is not None:
        for d in ("forward", "reverse"):
            s = a.stats[d]
            check(s is not None and s.n >= 5 and abs(s.rel_error_mean) < 1e-3,
                  "%s: %s" % (d, s))
        check(len(panel.figure.axes) == 2, "Fig. 10 plot: forward and reverse panels")
    check("mean ratio" in panel.report.toPlainText(), "figures in the report")
    gui_wait(300)
    try:
        from PySide2 import QtWidgets
        mw = FreeCADGui.getMainWindow()
        shot = QtWidgets.QApplication.primaryScreen().grabWindow(mw.winId())
        shot.save(os.path.join(out_dir, "rig_panel.png"))
        panel.figure.savefig(os.path.join(out_dir, "rig_panel_plot.png"))
    except Exception as e:                        # a screenshot is a bonus, not a check
        gui_log("screenshot skipped: %s" % e)
    panel.reject()
    gui_wait(100)
    check(not FreeCADGui.Control.activeDialog(), "panel closed")
    return 0
