"""The test rig on the serial side (paper §3): port listing, the recorder and the simulator.

pyserial is imported lazily inside the functions that need it, so the workbench and the
analysis (``freecad.linegear.core.rig``) load without it.  The protocol, the parser and the
analysis are in the core; this package only moves bytes.
"""
