"""Sliding-rate plot task panel: σ1 and σ2 (Eq. 26) against t for one or several pairs,
overlaid like the paper's Fig. 7, on a matplotlib canvas with its navigation toolbar.

The curves are the core's numbers (``core.sliding.sample`` of each pair's parameters), drawn by
the same ``draw_sliding`` as ``linegear sliding --png``.  A document observer redraws the plot
when a plotted pair's parameters change.  Needs matplotlib (imported when the panel opens)."""
import csv

import FreeCAD
import FreeCADGui

from ..core import sliding
from ..core.params import DesignError
from . import icon
from .qt import QtCore, QtGui, QtWidgets, is_valid

POINTS = 201


def _backend():
    """matplotlib's Qt canvas and toolbar for the Qt binding FreeCAD runs on."""
    try:
        from matplotlib.backends.backend_qtagg import FigureCanvasQTAgg, NavigationToolbar2QT
    except ImportError:                      # matplotlib < 3.5
        from matplotlib.backends.backend_qt5agg import FigureCanvasQTAgg
        from matplotlib.backends.backend_qt5agg import NavigationToolbar2QT
    return FigureCanvasQTAgg, NavigationToolbar2QT


class _PairObserver:
    """Redraws the panel (once, shortly after) when a plotted pair changes."""

    def __init__(self, panel):
        self.panel = panel

    def slotChangedObject(self, obj, prop):
        if prop in self.panel.watched_props and any(obj is p for p in self.panel.pairs):
            self.panel.schedule_refresh()

    def slotRecomputedObject(self, obj):
        if any(obj is p for p in self.panel.pairs):
            self.panel.schedule_refresh()

    def slotDeletedObject(self, obj):
        if any(obj is p for p in self.panel.pairs):
            self.panel.pairs = [p for p in self.panel.pairs if p is not obj]
            self.panel.schedule_refresh()


class SlidingPlotPanel:
    """Task panel plotting σ1, σ2 vs t for ``pairs`` (LineGearPair objects)."""

    def __init__(self, pairs, points=POINTS):
        from ..core.params import INPUTS
        from matplotlib.figure import Figure
        canvas_cls, toolbar_cls = _backend()
        self.pairs = list(pairs)
        self.points = int(points)
        self.watched_props = {s.prop for s in INPUTS}
        self.series = []          # (label, t, σ1, σ2) as drawn
        self.axes = ()
        self.refresh_count = 0

        self.form = QtWidgets.QWidget()
        self.form.setObjectName("LineGearSlidingPlot")
        self.form.setWindowTitle("Sliding rates σ1, σ2")
        self.form.setWindowIcon(QtGui.QIcon(icon("LineGear_SlidingPlot")))
        layout = QtWidgets.QVBoxLayout(self.form)
        self.figure = Figure(figsize=(6.0, 4.8), dpi=90)
        self.canvas = canvas_cls(self.figure)
        self.canvas.setMinimumSize(360, 480)
        self.toolbar = toolbar_cls(self.canvas, self.form)
        layout.addWidget(self.toolbar)
        layout.addWidget(self.canvas, 1)
        self.info = QtWidgets.QLabel()
        self.info.setObjectName("info")
        self.info.setWordWrap(True)
        self.info.setTextInteractionFlags(QtCore.Qt.TextSelectableByMouse)
        layout.addWidget(self.info)
        row = QtWidgets.QHBoxLayout()
        self.png_button = QtWidgets.QPushButton("Save PNG…")
        self.png_button.setObjectName("save_png")
        self.png_button.clicked.connect(lambda: self._ask_save("PNG image (*.png)", ".png",
                                                               self.save_png))
        self.csv_button = QtWidgets.QPushButton("Save CSV…")
        self.csv_button.setObjectName("save_csv")
        self.csv_button.clicked.connect(lambda: self._ask_save("CSV table (*.csv)", ".csv",
                                                               self.save_csv))
        self.optimize_button = QtWidgets.QPushButton(QtGui.QIcon(icon("LineGear_Optimize")),
                                                     "Optimise sliding…")
        self.optimize_button.setObjectName("optimize")
        self.optimize_button.setToolTip("Search m1, n1, θ1, m2 for the smallest sliding rates "
                                        "of the first plotted pair (needs scipy)")
        self.optimize_button.clicked.connect(self.open_optimizer)
        for b in (self.png_button, self.csv_button, self.optimize_button):
            row.addWidget(b)
        layout.addLayout(row)

        self._timer = QtCore.QTimer()
        self._timer.setSingleShot(True)
        self._timer.setInterval(150)
        self._timer.timeout.connect(self.refresh)
        self._observer = _PairObserver(self)
        FreeCAD.addDocumentObserver(self._observer)
        self.refresh()

    # -- plotting ---------------------------------------------------------------------------
    def compute_series(self):
        """(label, t, σ1, σ2) of every plotted pair, from the core; invalid pairs are skipped
        with their message."""
        from .. import model
        series, problems = [], []
        for obj in self.pairs:
            try:
                p = model.pair_parameters(obj)
            except DesignError as e:
                problems.append("%s: %s" % (obj.Label, e))
                continue
            t, s1, s2 = sliding.sample(p, self.points)
            series.append((obj.Label, t, s1, s2))
        return series, problems

    def refresh(self):
        if not self.alive():
            self._close()
            return
        from ..cli.design_cmds import draw_sliding
        from .. import model
        self.series, problems = self.compute_series()
        title = "Sliding rates (Eq. 26)" if len(self.series) != 1 else \
            "Sliding rates of %s" % self.series[0][0]
        self.axes = draw_sliding(self.figure, self.series, title)
        self.canvas.draw_idle()
        lines = []
        for obj in self.pairs:
            try:
                e = sliding.extrema(model.pair_parameters(obj))
            except DesignError:
                continue
            lines.append("%s: σ1 ∈ [%+.4f, %+.4f], σ2 ∈ [%+.4f, %+.4f]" % (
                obj.Label, e["sigma1_min"], e["sigma1_max"], e["sigma2_min"], e["sigma2_max"]))
        self.info.setText("\n".join(lines + ["⚠ " + p for p in problems]))
        self.refresh_count += 1

    def alive(self):
        """False once FreeCAD deleted the panel's widgets (dialog closed from elsewhere)."""
        return self.form is not None and is_valid(self.form)

    def schedule_refresh(self):
        if self.alive():
            self._timer.start()
        else:                        # closed without reject(): stop watching, outside the slot
            QtCore.QTimer.singleShot(0, self._close)

    # -- files ------------------------------------------------------------------------------
    def _ask_save(self, filt, suffix, save):
        path, _ = QtWidgets.QFileDialog.getSaveFileName(
            self.form, "Save sliding rates", "sliding" + suffix, filt)
        if path:
            if not path.lower().endswith(suffix):
                path += suffix
            save(path)
            FreeCAD.Console.PrintMessage("LineGear: sliding rates saved to %s\n" % path)

    def save_png(self, path):
        self.figure.savefig(path)
        return path

    def save_csv(self, path):
        """Columns t,sigma1,sigma2 (with several pairs: a design column first), like
        ``linegear sliding --csv``."""
        many = len(self.series) > 1
        with open(path, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow((["design"] if many else []) + ["t", "sigma1", "sigma2"])
            for label, t, s1, s2 in self.series:
                for row in zip(t, s1, s2):
                    w.writerow(([label] if many else []) + ["%.12g" % v for v in row])
        return path

    # -- the optimiser ----------------------------------------------------------------------
    def open_optimizer(self):
        from .commands import open_optimizer
        if self.pairs:
            open_optimizer(self.pairs[0])

    # -- task panel protocol ----------------------------------------------------------------
    def getStandardButtons(self):
        return int(QtWidgets.QDialogButtonBox.Close)

    def _close(self):
        self._timer.stop()
        if self._observer is not None:
            FreeCAD.removeDocumentObserver(self._observer)
            self._observer = None

    def reject(self):
        self._close()
        FreeCADGui.Control.closeDialog()
        return True

    def accept(self):
        return self.reject()

    def __del__(self):
        try:
            self._close()
        except Exception:
            pass
