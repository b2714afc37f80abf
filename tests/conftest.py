"""Test set-up: the checkout importable as ``freecad.linegear``; FreeCAD (when a test needs it)
runs with an isolated user dir whose Mod/LineGear links to this checkout, as after install."""
import os
import sys
import tempfile

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EXAMPLES = os.path.join(ROOT, "examples")
FREECAD_LIB = os.environ.get("PATH_TO_FREECAD_LIBDIR", "/usr/lib/freecad-python3/lib")

_user_home = tempfile.mkdtemp(prefix="linegear-fc-")
os.makedirs(os.path.join(_user_home, "Mod"))
os.symlink(ROOT, os.path.join(_user_home, "Mod", "LineGear"))
os.environ["FREECAD_USER_HOME"] = _user_home
# import the add-on through its Mod link, as FreeCAD does: saved proxies then restore (the
# Debian FreeCAD restores a proxy only from a module file under a Mod directory)
MOD_LINK = os.path.join(_user_home, "Mod", "LineGear")
sys.path.insert(0, MOD_LINK)


def example(name):
    return os.path.join(EXAMPLES, name)


@pytest.fixture(scope="session")
def user_home():
    return _user_home


@pytest.fixture(scope="session")
def fc():
    """The FreeCAD module (App only), imported from the system FreeCAD with the isolated user
    dir above; ``Part`` is imported too."""
    if FREECAD_LIB not in sys.path:
        sys.path.append(FREECAD_LIB)
    import FreeCAD
    import Part  # noqa: F401  (registers the Part types)
    return FreeCAD


@pytest.fixture
def new_doc(fc):
    """Factory for fresh FreeCAD documents, all closed after the test."""
    docs = []

    def make(name="LineGearTest"):
        doc = fc.newDocument(name)
        docs.append(doc.Name)
        return doc

    yield make
    for name in docs:
        try:
            fc.closeDocument(name)
        except Exception:
            pass
