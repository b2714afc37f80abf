"""The workbench in the real FreeCAD GUI under xvfb-run: one FreeCAD launch runs
tests/gui/workbench_macro.py (every command and panel, see that file), these tests read its
results.  Screenshots: build/screenshots/pair_editor.png, sliding_plot.png."""
import json
import os
import shutil

import pytest

from guiharness import ROOT, assert_clean, run_gui_macro

MACRO = os.path.join(os.path.dirname(__file__), "gui", "workbench_macro.py")
OUT = os.path.join(ROOT, "build", "gui")
SHOTS = os.path.join(ROOT, "build", "screenshots")

pytestmark = pytest.mark.skipif(shutil.which("freecad") is None or shutil.which("xvfb-run")
                                is None, reason="needs the FreeCAD GUI and xvfb-run")


@pytest.fixture(scope="module")
def gui_run():
    results = os.path.join(OUT, "workbench_results.json")
    if os.path.exists(results):
        os.remove(results)
    rc, log = run_gui_macro(MACRO, timeout=420, out_dir=OUT,
                            env={"LINEGEAR_SCREENSHOTS": SHOTS})
    with open(os.path.join(OUT, "workbench_gui.log"), "w") as fh:
        fh.write(log)
    data = {}
    if os.path.exists(results):
        with open(results) as fh:
            data = json.load(fh)
    return rc, log, data


def _failed(data, prefix=""):
    return {k: d for k, (ok, d) in data.items() if k.startswith(prefix) and not ok}


def test_session_clean(gui_run):
    rc, log, data = gui_run
    assert data, "the macro wrote no results:\n" + log[-8000:]
    assert not _failed(data), _failed(data)
    assert_clean(rc, log)
    assert "already exists" not in log, "the workbench was registered twice"


@pytest.mark.parametrize("group", ["workbench", "every command", "toolbar", "menu",
                                   "IsActive", "preset", "typing", "OK", "Cancel", "undo",
                                   "a parameter changed", "double-click", "both pairs",
                                   "curves follow", "forward", "reverse", "solids not rebuilt",
                                   "angle wraps", "export", "reopened", "rig without",
                                   "Rig experiment", "sliding plot without"])
def test_checks(gui_run, group):
    _rc, log, data = gui_run
    names = [k for k in data if k.startswith(group)]
    assert names, "no check named %r ran:\n%s" % (group, log[-6000:])
    assert not _failed(data, group), _failed(data, group)


def test_every_preset_created(gui_run):
    from freecad.linegear.core import presets
    _rc, _log, data = gui_run
    for key in presets.PRESETS:
        assert data.get("preset %s created by OK" % key, [False])[0], key
        assert data.get("preset %s parameters" % key, [False])[0], key


@pytest.mark.parametrize("name", ["pair_editor", "sliding_plot"])
def test_screenshots(gui_run, name):
    path = os.path.join(SHOTS, name + ".png")
    assert os.path.getsize(path) > 20000
    from PIL import Image
    with Image.open(path) as im:
        w, h = im.size
        colours = len(set(im.convert("RGB").resize((200, 125)).getdata()))
    assert w >= 1200 and h >= 700
    assert colours > 200, "screenshot looks blank (%d colours)" % colours
