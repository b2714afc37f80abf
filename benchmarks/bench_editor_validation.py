"""How long the pair editor's check of one keystroke takes, without Qt: what
PairEditorPanel.validate() computes — core.params.from_design, derived_quantities and
core.sliding.extrema — for every preset.  Prints milliseconds per keystroke (median of 30)."""
import os
import statistics
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from freecad.linegear.core import presets, sliding                      # noqa: E402
from freecad.linegear.core.params import derived_quantities, from_design  # noqa: E402


def one_keystroke(design):
    p = from_design(design)
    derived_quantities(p)
    sliding.extrema(p)


def main():
    print("pair editor: core work per keystroke (from_design + derived + σ extrema)")
    for key in presets.PRESETS:
        design = presets.preset_design(key)
        times = []
        for _ in range(30):
            t0 = time.perf_counter()
            one_keystroke(design)
            times.append((time.perf_counter() - t0) * 1e3)
        print("  %-22s median %6.2f ms   max %6.2f ms" % (key, statistics.median(times),
                                                       max(times)))


if __name__ == "__main__":
    main()
