"""Document objects of a line-gear pair (FreeCAD App only: works in freecadcmd).

- ``LineGearPair`` (App::FeaturePython, ``Proxy.Type == "LineGearPair"``): one typed property
  per entry of ``core.params.INPUTS`` in its group, an ``Auto<Prop>`` switch for each input
  with a derived default, one enumeration per exactly-one-of group (``RangeBy``,
  ``PositionBy``), the ``DERIVED`` quantities as read-only outputs, ``MeshingAngle`` φ, and a
  ``Placement`` with FreeCAD's attachment (Part::AttachExtensionPython): moving or attaching
  the pair moves both wheels and their curves.
- ``DrivingGear`` / ``DrivenGear`` (Part::FeaturePython, ``Proxy.Type == "LineGearWheel"``):
  the wheel solids, placed in the assembly frame (docs/math.md §4) times the pair's
  Placement.
- eight curve features (Part::FeaturePython, ``Proxy.Type == "LineGearCurve"``): the contact
  curves R_j1, R_j2 and auxiliary curves R_j1c, R_j2c of tooth 0 of each wheel, B-spline edges.

Children link to the pair through their ``Pair`` property (so the pair recomputes first); the
pair finds them in its ``InList`` (see ``children``).  No link goes from the pair to a child,
so there is no dependency cycle.

An invalid design is reported, not raised: ``LineGearPair.execute`` prints the core's
DesignError message as one line (``LineGear: <label>: <message>``) and puts it into the
read-only ``Problem`` property (empty while the design is valid); the derived outputs and the
children keep their last valid values and shapes.  (FreeCAD 0.20 and 1.x print a Python
exception raised in ``execute`` with its whole traceback, and a Python feature has no other way
into FreeCAD's own error state.)  The pair remembers the last valid design it was built from
(``last_valid_design``, saved with the document).

A child rebuilds its shape only when the parameters its shape depends on changed (it keeps a
JSON signature of them in the hidden ``BuiltFrom`` property); otherwise — e.g. when only
``MeshingAngle`` or the pair's ``Placement`` changed — it only updates its ``Placement``
(pair Placement × meshing placement).

Documents of older proxy schema versions are migrated in ``onDocumentRestored``: renamed
properties (``InputSpec.old_props``) keep their values and Auto switches, properties whose type
changed are converted, new properties are added with their defaults (the Placement with the
identity), stale derived outputs are removed.
"""
from __future__ import annotations

import json

import FreeCAD

from . import restore
from ..core import params as P
from ..core.params import DEG, DesignError, PairParameters, from_design

PAIR_TYPE = "LineGearPair"
WHEEL_TYPE = "LineGearWheel"
CURVE_TYPE = "LineGearCurve"
# 1: first release.  2: Teeth → DrivingTeeth, N1Pitch → DrivingAdvance, N2Pitch →
# DrivenAdvance; Placement and attachment on the pair.
SCHEMA_VERSION = 2
PROBLEM = "Problem"            # the pair's read-only message property (see execute)

_KIND_PROPERTY = {
    "angle": "App::PropertyAngle",
    "length": "App::PropertyLength",
    "distance": "App::PropertyDistance",
    "float": "App::PropertyFloat",
    "int": "App::PropertyInteger",
    "bool": "App::PropertyBool",
    "choice": "App::PropertyEnumeration",
}
_SHOWN_UNIT = {"App::PropertyAngle": "°", "App::PropertyLength": "mm",
               "App::PropertyDistance": "mm"}                     # how FreeCAD shows them

WHEEL_ROLES = {1: "DrivingGear", 2: "DrivenGear"}
CURVE_ROLES = {(j, c): f"{'Driving' if j == 1 else 'Driven'}{label}"
               for j in (1, 2)
               for c, label in (("R1", "Contact1"), ("R2", "Contact2"),
                                ("R1c", "Aux1"), ("R2c", "Aux2"))}


# ---------------------------------------------------------------------------------------------
# proxies: JSON state only (never keep the document object)
# ---------------------------------------------------------------------------------------------
class _Proxy:
    Type = ""

    def __init__(self, obj=None):
        self.Type = type(self).Type
        self.version = SCHEMA_VERSION
        if obj is not None:
            obj.Proxy = self

    # 0.20 pickles with __getstate__/__setstate__, 0.21+ with dumps/loads
    def __getstate__(self):
        return {"Type": self.Type, "version": self.version}

    def __setstate__(self, state):
        state = state or {}
        self.Type = state.get("Type", type(self).Type)
        self.version = state.get("version", 1)

    def dumps(self):
        return self.__getstate__()

    def loads(self, state):
        self.__setstate__(state)

    def onDocumentRestored(self, obj):
        # on every restore: the migration does nothing to a current document
        self.migrate(obj, self.version)
        self.version = SCHEMA_VERSION
        restore.document_restored(obj, pair_parameters)   # lost shapes, unreadable values

    def migrate(self, obj, version):
        """Bring a restored document object of proxy schema ``version`` up to date."""


class LineGearPair(_Proxy):
    Type = PAIR_TYPE

    def __init__(self, obj):
        super().__init__(obj)
        self._writing = True
        self.last_valid = None         # the design (file layout) of the last valid recompute
        try:
            add_pair_properties(obj)
        finally:
            self._writing = False

    def __getstate__(self):
        state = super().__getstate__()
        if getattr(self, "last_valid", None) is not None:
            state["last_valid"] = self.last_valid
        return state

    def __setstate__(self, state):
        super().__setstate__(state)
        self._writing = False
        self.last_valid = (state or {}).get("last_valid")

    def onDocumentRestored(self, obj):
        self._writing = False
        super().onDocumentRestored(obj)
        for prop in [d.prop for d in P.DERIVED if d.prop] + [PROBLEM]:
            if prop in obj.PropertiesList:
                obj.setEditorMode(prop, 1)
        update_editor_modes(obj)
        _attach_views(obj)

    def migrate(self, obj, version):
        self._writing = True
        try:
            done = migrate_pair(obj)
        finally:
            self._writing = False
        if done:
            FreeCAD.Console.PrintLog(f"LineGear: {obj.Name} (proxy schema {version}) migrated: "
                                     + ", ".join(done) + "\n")

    def onChanged(self, obj, prop):
        if getattr(self, "_writing", False):
            return
        if prop in _mode_switches():
            update_editor_modes(obj)

    def execute(self, obj):
        # an invalid design is one line on the console and the Problem property, never an
        # exception (FreeCAD would print its traceback); the derived outputs and the children
        # (see _PairChild.execute) keep their last valid values and shapes.  The attachment
        # extension has placed the pair before this runs.
        try:
            restore.refuse_unread(obj)          # values the saved file could not give
            p = pair_parameters(obj)
        except DesignError as e:
            self._writing = True
            try:
                report_problem(obj, e)
            finally:
                self._writing = False
            return
        self._writing = True
        try:
            write_resolved(obj, p)
            _set_problem(obj, "")
        finally:
            self._writing = False
        self.last_valid = p.to_design()


_SHAPE_CACHE = {}              # (j, signature) -> solid: undo, redo, toggling back are instant
_SHAPE_CACHE_SIZE = 8


def _cached_wheel(p, j, sig):
    """(solid, what its flanks are: shapes.flanks_built) of wheel j, from the cache or built."""
    from . import shapes
    key = (j, sig)
    entry = _SHAPE_CACHE.pop(key, None)
    if entry is None:
        solid = shapes.build_wheel(p, j)
        entry = (solid, shapes.flanks_built(p, j))
    _SHAPE_CACHE[key] = entry                     # most recent last
    while len(_SHAPE_CACHE) > _SHAPE_CACHE_SIZE:
        _SHAPE_CACHE.pop(next(iter(_SHAPE_CACHE)))
    return entry[0].copy(), entry[1]


class _PairChild(_Proxy):
    """A wheel or curve of a pair: linked to the pair, rebuilt only when the parameters of its
    shape change (``BuiltFrom``), placed on every recompute at the pair's Placement times the
    meshing placement of its wheel at MeshingAngle."""

    def __init__(self, obj, pair, j, role, built_doc):
        super().__init__(obj)
        obj.addProperty("App::PropertyLink", "Pair", "LineGear", "the line-gear pair")
        obj.addProperty("App::PropertyInteger", "Wheel", "LineGear", "1 driving, 2 driven")
        obj.addProperty("App::PropertyString", "Role", "LineGear", "role in the pair")
        obj.addProperty("App::PropertyString", "BuiltFrom", "LineGear", built_doc)
        for name in ("Wheel", "Role"):
            obj.setEditorMode(name, 1)
        obj.setEditorMode("BuiltFrom", 2)
        obj.setEditorMode("Placement", 1)     # follows the pair: move the pair instead
        obj.Pair = pair
        obj.Wheel = j
        obj.Role = role

    def migrate(self, obj, version):
        obj.setEditorMode("Placement", 1)

    def onDocumentRestored(self, obj):
        super().onDocumentRestored(obj)
        # a shape built by an older release from other rules (e.g. the teeth before issue 12:
        # no addendum) or parameters: the pair is touched, so the next recompute rebuilds it
        try:
            stale = bool(obj.BuiltFrom) and obj.Pair is not None and not pair_problem(obj.Pair) \
                and obj.BuiltFrom != wheel_signature(pair_parameters(obj.Pair), obj.Wheel)
        except DesignError:
            stale = False                       # the pair's own recompute reports it
        if stale:
            FreeCAD.Console.PrintLog(f"LineGear: {obj.Name}: built from other parameters or "
                                     "rules; rebuilt at the next recompute\n")
            obj.Pair.touch()

    def build(self, obj, p, sig):
        raise NotImplementedError

    def execute(self, obj):
        from . import shapes
        if obj.Pair is None:
            FreeCAD.Console.PrintError(f"LineGear: {obj.Label}: no pair (Pair is empty)\n")
            return
        if pair_problem(obj.Pair):
            return                  # the pair reports it; the last valid shape stays
        try:
            p = pair_parameters(obj.Pair)
        except DesignError:
            return                  # the pair's own recompute reports it
        sig = wheel_signature(p, obj.Wheel)
        if sig != obj.BuiltFrom or obj.Shape.isNull():
            obj.Shape = self.build(obj, p, sig)
            obj.BuiltFrom = sig
        obj.Placement = pair_placement(obj.Pair).multiply(
            shapes.wheel_placement(p, obj.Wheel, meshing_angle(obj.Pair)))


class LineGearWheel(_PairChild):
    Type = WHEEL_TYPE

    def __init__(self, obj, pair, j):
        super().__init__(obj, pair, j, WHEEL_ROLES[j], "parameters of the current solid (JSON)")
        self._add_flanks(obj)

    @staticmethod
    def _add_flanks(obj):
        if "Flanks" not in obj.PropertiesList:
            obj.addProperty("App::PropertyString", "Flanks", "LineGear",
                            "what the flanks of this solid are: swept (the paper's arc sweeps) "
                            "or generated (driven wheel, by the driving teeth); a driven wheel "
                            "that fell back to swept flanks says why")
        obj.setEditorMode("Flanks", 1)

    def migrate(self, obj, version):
        super().migrate(obj, version)
        self._add_flanks(obj)        # documents from before the property: set at the rebuild

    def build(self, obj, p, sig):
        solid, flanks = _cached_wheel(p, obj.Wheel, sig)
        obj.Flanks = flanks
        return solid


class LineGearCurve(_PairChild):
    Type = CURVE_TYPE

    def __init__(self, obj, pair, j, curve):
        super().__init__(obj, pair, j, CURVE_ROLES[(j, curve)],
                         "parameters of the current curve (JSON)")
        obj.addProperty("App::PropertyString", "Curve", "LineGear",
                        "R1/R2 first/second contact curve, R1c/R2c auxiliary curves (Eq. 9, "
                        "16, 23), tooth 0")
        obj.setEditorMode("Curve", 1)
        obj.Curve = curve

    def build(self, obj, p, sig):
        from . import shapes
        return shapes.curve_bspline(p, obj.Wheel, obj.Curve).toShape()


# ---------------------------------------------------------------------------------------------
# properties, generated from core.params (INPUTS, ALTERNATIVES, DERIVED)
# ---------------------------------------------------------------------------------------------
def property_type(kind: str, unit: str = "") -> str:
    """The FreeCAD property type of an input or derived quantity.  An angle in radians (the
    curve parameter t) is a float: App::PropertyAngle clamps its value to ±360°, and t spans
    several turns."""
    if kind == "angle" and unit == "rad":
        return "App::PropertyFloat"
    return _KIND_PROPERTY[kind]


def auto_prop(spec) -> str:
    """Name of the switch that derives ``spec`` from the geometry."""
    return "Auto" + spec.prop


def _mode_switches():
    """Properties that decide which inputs are inputs: Auto switches, the enumerations."""
    return {auto_prop(s) for s in P.inputs() if s.auto} | \
        {a.prop for a in P.ALTERNATIVES.values()}


def input_tooltip(spec) -> str:
    """The property's tooltip: symbol and label, the unit, the description."""
    text = spec.title + (f" [{spec.unit}]" if spec.unit else "") + ": " + spec.doc
    shown = _SHOWN_UNIT.get(property_type(spec.kind, spec.unit), "")
    if spec.unit and shown and spec.unit != shown:
        text += f" (the property editor shows {shown})"
    if spec.alt:
        members = [m.prop for m in P.alternative_members(spec.alt)]
        text += f"; an input when {P.ALTERNATIVES[spec.alt].prop} = {spec.prop}, else it " \
                f"shows the value the others give (alternatives: {', '.join(members)})"
    return text


def derived_tooltip(d) -> str:
    return d.title + (f" [{d.unit}]" if d.unit else "") + ": " + d.doc


def _add(obj, ptype, name, group, doc) -> bool:
    if name in obj.PropertiesList:
        return False
    obj.addProperty(ptype, name, group, doc)
    return True


def _add_attachment(obj):
    """FreeCAD's attachment (Part::AttachExtensionPython): the pair's Placement can follow
    a support, as any attachable feature's (freecad.gears does the same for its gears)."""
    if obj.hasExtension("Part::AttachExtension"):
        return
    import Part  # noqa: F401  (registers the extension)
    obj.addExtension("Part::AttachExtensionPython")
    obj.setEditorMode("Placement", 0)


def add_pair_properties(obj):
    """Add every property the pair lacks, with its default: a new pair, or a document saved
    before the property existed (the Placement of old documents is the identity)."""
    _add(obj, "App::PropertyString", "DesignName", "Pair", "name of the design")
    if _add(obj, "App::PropertyString", PROBLEM, "Pair",
            "why the pair is not rebuilt: the core's message for its invalid inputs (empty "
            "while the design is valid; the wheels keep their last valid shapes meanwhile)"):
        obj.setEditorMode(PROBLEM, 1)
    _add(obj, "App::PropertyPlacement", "Placement", "Base",
         "placement of the pair: both wheels and their curves move with it (wheel placement = "
         "this × the meshing placement); attach it in the Attachment group")
    _add_attachment(obj)
    for spec in P.inputs():
        if _add(obj, property_type(spec.kind, spec.unit), spec.prop, spec.group,
                input_tooltip(spec)):
            if spec.kind == "choice":
                setattr(obj, spec.prop, list(spec.choices))
            if spec.default is not None and not isinstance(spec.default, P.Default):
                set_input(obj, spec, spec.default)
        if spec.auto and _add(obj, "App::PropertyBool", auto_prop(spec), spec.group,
                              f"derive {spec.prop} from the geometry ({spec.default.text}); "
                              f"{spec.prop} then only shows the derived value"):
            setattr(obj, auto_prop(spec), True)
    for name, alt in P.ALTERNATIVES.items():
        members = P.alternative_members(name)
        if _add(obj, "App::PropertyEnumeration", alt.prop, members[0].group, alt.doc):
            setattr(obj, alt.prop, [m.prop for m in members])
    _add(obj, "App::PropertyAngle", "MeshingAngle", "Meshing",
         "φ: rotation of the driving wheel; the driven wheel turns by −φ/i")
    for d in P.DERIVED:
        if d.prop and _add(obj, property_type(d.kind, d.unit), d.prop, "Derived",
                           derived_tooltip(d)):
            obj.setEditorMode(d.prop, 1)


def is_input(obj, spec) -> bool:
    """Whether ``spec``'s property is an input now (not derived by its Auto switch, not the
    alternative its enumeration did not choose)."""
    if spec.auto and getattr(obj, auto_prop(spec), False):
        return False
    if spec.alt and getattr(obj, P.ALTERNATIVES[spec.alt].prop, spec.prop) != spec.prop:
        return False
    return True


def update_editor_modes(obj):
    """Inputs editable, the properties that only show a derived value read-only (a hidden one,
    a quantity that does not exist for the design, stays hidden until the next recompute)."""
    props = set(obj.PropertiesList)
    for spec in P.inputs():
        if (spec.auto or spec.alt) and spec.prop in props:
            if is_input(obj, spec):
                obj.setEditorMode(spec.prop, 0)
            elif "Hidden" not in obj.getEditorMode(spec.prop):
                obj.setEditorMode(spec.prop, 1)


def input_value(obj, spec):
    """The value of ``spec``'s property in design-file units."""
    return _interface_value(spec, getattr(obj, spec.prop))


def _interface_value(spec, raw, from_degrees=False):
    """A property value in ``spec``'s design-file units; ``from_degrees``: an angle property
    read for an input in rad (a migration)."""
    v = raw
    if hasattr(v, "Value"):                  # Quantity: angles in degrees, lengths in mm
        v = float(v.Value)
        if from_degrees and spec.unit == "rad":
            v *= DEG
    if spec.kind == "int":
        return int(v)
    if spec.kind in P.NUMBER_KINDS:
        return float(v)
    return bool(v) if spec.kind == "bool" else str(v)


def set_input(obj, spec, value):
    """Set ``spec``'s property to a design-file value (the property has the design-file
    unit: degrees, mm, rad)."""
    setattr(obj, spec.prop, value)


def _same(old, value):
    if isinstance(value, float):
        return old is not None and abs(float(old) - value) <= 1e-12 * max(1.0, abs(value))
    return old == value


def _set_input_if_changed(obj, spec, value):
    if not _same(input_value(obj, spec), value):
        set_input(obj, spec, value)


def _set_if_changed(obj, prop, value):
    old = getattr(obj, prop)
    if not _same(float(old.Value) if hasattr(old, "Value") else old, value):
        setattr(obj, prop, value)


def design_from_properties(obj) -> dict:
    """The design dictionary (design-file layout) described by the pair's properties."""
    d = {"name": obj.DesignName or "line gear pair"}
    for spec in P.inputs():
        if is_input(obj, spec):
            d.setdefault(spec.section, {})[spec.key] = input_value(obj, spec)
    return d


def pair_parameters(obj) -> PairParameters:
    """The validated core parameters of a LineGearPair object (DesignError if invalid)."""
    if obj is None:
        raise DesignError("Pair", None, "a LineGearPair object", "the feature has no pair")
    return from_design(design_from_properties(obj))


def pair_problem(obj) -> str:
    """The message of the pair's invalid design at its last recompute ("" when it was valid;
    see ``LineGearPair.execute``)."""
    return getattr(obj, PROBLEM, "") if obj is not None else "no pair"


def report_problem(obj, error):
    """Print the pair's DesignError as one line and keep it in its ``Problem`` property."""
    FreeCAD.Console.PrintError(f"LineGear: {obj.Label}: {error}\n")
    _set_problem(obj, str(error))


def _set_problem(obj, text):
    if PROBLEM in obj.PropertiesList and getattr(obj, PROBLEM) != text:
        setattr(obj, PROBLEM, text)


def last_valid_design(obj):
    """The design dictionary (design-file layout) of the pair's last valid recompute, or None
    (never recomputed while valid since it was made or saved by an earlier release)."""
    design = getattr(getattr(obj, "Proxy", None), "last_valid", None)
    return json.loads(json.dumps(design)) if design is not None else None


def meshing_angle(obj) -> float:
    """MeshingAngle φ of the pair in radians."""
    return float(obj.MeshingAngle.Value) * DEG


def pair_placement(obj) -> "FreeCAD.Placement":
    """The pair's Placement (the identity for a pair not migrated yet)."""
    pl = getattr(obj, "Placement", None)
    return pl.copy() if pl is not None else FreeCAD.Placement()


def write_resolved(obj, p: PairParameters):
    """Show derived values: the outputs, and the inputs that are currently not inputs (hidden
    where the quantity does not exist for the design, e.g. a at θ0 = 90°)."""
    for d in P.DERIVED:
        if d.prop:
            value = d.value(p)
            _set_if_changed(obj, d.prop, int(value) if d.kind == "int" else float(value))
    for spec in P.inputs():
        if not (spec.auto or spec.alt) or is_input(obj, spec):
            continue
        value = P.to_interface(spec, p.value(spec.key))
        if value is None:
            obj.setEditorMode(spec.prop, 2)
            continue
        if "Hidden" in obj.getEditorMode(spec.prop):
            obj.setEditorMode(spec.prop, 1)
        _set_input_if_changed(obj, spec, value)


def set_parameters(obj, design):
    """Set all inputs of a pair from a PairParameters, a design dict or a design-file path.

    The design is validated first (DesignError); nothing is changed if it is invalid.  A
    design dict keeps its choices (height or t_end, m2 or center_distance, given or derived
    sizes); the other properties show the resolved values."""
    if not isinstance(design, (PairParameters, dict)):
        design = _read(design)
    p = as_parameters(design)
    given = P.read_inputs(design if isinstance(design, dict) else p.to_design())
    obj.DesignName = p.name
    for alt, spec in _chosen(given).items():
        setattr(obj, P.ALTERNATIVES[alt].prop, spec.prop)
    for spec in P.inputs():
        if spec.auto:
            setattr(obj, auto_prop(spec), spec.key not in given)
        value = given[spec.key] if spec.key in given else P.to_interface(spec, p.value(spec.key))
        if value is not None:
            set_input(obj, spec, value)
    obj.touch()
    return p


def _chosen(given):
    """alternative group -> the member a design gives (the one with a field by default)."""
    out = {}
    for alt in P.ALTERNATIVES:
        members = P.alternative_members(alt)
        out[alt] = next((m for m in members if m.key in given),
                        next(m for m in members if m.convert is None))
    return out


def migrate_pair(obj) -> list:
    """A restored pair brought to the current tables, keeping every value; returns what was
    done (empty for a current document, which is left untouched).  Renamed properties
    (``InputSpec.old_props``, with their Auto switches) and properties whose type changed are
    re-created with the old value; missing properties are added with their defaults (so a new
    table entry reaches old documents without a schema bump); stale derived outputs are
    removed; enumerations follow the table's members and choices."""
    props = set(obj.PropertiesList)
    chosen = {a.prop: getattr(obj, a.prop) for a in P.ALTERNATIVES.values() if a.prop in props}
    done, carried = [], []
    for spec in P.inputs():
        source = next((n for n in (spec.prop,) + spec.old_props if n in props), None)
        if source is None or (source == spec.prop and obj.getTypeIdOfProperty(source)
                              == property_type(spec.kind, spec.unit)):
            continue
        in_degrees = obj.getTypeIdOfProperty(source) == "App::PropertyAngle"
        value = _interface_value(spec, getattr(obj, source), from_degrees=in_degrees)
        auto = getattr(obj, "Auto" + source) if "Auto" + source in props else None
        obj.removeProperty(source)
        if auto is not None and source != spec.prop:
            obj.removeProperty("Auto" + source)
        for enum, member in chosen.items():
            if member == source:
                chosen[enum] = spec.prop
        carried.append((spec, value, auto))
        done.append(f"{source} → {spec.prop}" if source != spec.prop else f"{source} retyped")
    outputs = {d.prop for d in P.DERIVED if d.prop}
    for name in obj.PropertiesList:
        if obj.getGroupOfProperty(name) == "Derived" and name not in outputs:
            obj.removeProperty(name)
            done.append(f"{name} removed")
    before = set(obj.PropertiesList)
    add_pair_properties(obj)
    done += [f"{name} added" for name in obj.PropertiesList if name not in before]
    for spec, value, auto in carried:
        set_input(obj, spec, value)
        if auto is not None and spec.auto:
            setattr(obj, auto_prop(spec), auto)
    enums = {alt.prop: ([m.prop for m in P.alternative_members(name)], chosen.get(alt.prop))
             for name, alt in P.ALTERNATIVES.items()}
    enums.update({s.prop: (list(s.choices), getattr(obj, s.prop)) for s in P.inputs()
                  if s.kind == "choice"})
    for prop, (values, current) in enums.items():
        if obj.getEnumerationsOfProperty(prop) != values or getattr(obj, prop) != current:
            setattr(obj, prop, values)
            setattr(obj, prop, current if current in values else values[0])
            done.append(f"{prop} values")
    if done:
        try:
            write_resolved(obj, pair_parameters(obj))
        except DesignError:
            pass                                   # an invalid pair stays invalid
    return done


def as_parameters(design) -> PairParameters:
    """PairParameters from a PairParameters, a design dict or a design-file path."""
    if isinstance(design, PairParameters):
        return design
    if isinstance(design, dict):
        return from_design(design)
    from ..core.design import load_design
    return load_design(design)


def wheel_signature(p: PairParameters, j: int) -> str:
    """JSON of everything the solid (and curves) of wheel j depend on: the wheel, its tooth
    and body sizes, its shaft interface (which also depends on the mate: the neck), and the
    inputs kept in ``extra`` that shape the solids (only when there are any, so older
    signatures stay valid)."""
    w = p.wheel(j)
    sig = {"wheel": [w.j, w.k, w.m, w.n, w.theta, w.N, w.phiFR, w.t_start, w.t_end],
           "r": p.r, "phi": p.profile_angle, "depth": p.depth,
           "margin": p.margin, "thickness": p.thickness, "bore": p.bore(j),
           "shaft": list(p.shaft(j))}          # hub, neck, bore: also follow the mate
    extra = [[k, v] for k, v in p.extra if P.input_spec(k).shape]
    if extra:
        sig["extra"] = extra
    return json.dumps(sig, sort_keys=True)


# ---------------------------------------------------------------------------------------------
# creation
# ---------------------------------------------------------------------------------------------
def make_pair(doc, design=None, name="LineGearPair", recompute=True, curves=True):
    """Create a LineGearPair with its wheels and curve features in ``doc``.

    ``design``: a design-file path, a design dict or a core PairParameters (None: the default
    preset, Table 1 pair No. 2).  With the GUI up the objects get their view providers here.
    Returns the pair object."""
    if design is None:
        from ..core.presets import preset
        design = preset()
    p = as_parameters(design)            # validate before touching the document
    pair = doc.addObject("App::FeaturePython", name)
    LineGearPair(pair)
    set_parameters(pair, design)
    pair.Label = p.name if p.name else name
    for j in (1, 2):
        wheel = doc.addObject("Part::FeaturePython", WHEEL_ROLES[j])
        LineGearWheel(wheel, pair, j)
        wheel.Label = WHEEL_ROLES[j]
    if curves:
        for (j, c), role in CURVE_ROLES.items():
            cobj = doc.addObject("Part::FeaturePython", role)
            LineGearCurve(cobj, pair, j, c)
            cobj.Label = role
    _attach_views(pair)
    if recompute:
        doc.recompute()
    return pair


def _attach_views(pair):
    """With the GUI up, give the pair and its children their view providers: the GUI layer
    registers its attacher in ``freecad.linegear.view_attachers`` (the model never imports
    the GUI)."""
    if not FreeCAD.GuiUp or getattr(pair, "ViewObject", None) is None:
        return
    from .. import view_attachers
    for attach in view_attachers:
        attach(pair)


def _read(path):
    from ..core.design import read_design
    return read_design(path)


def children(pair) -> dict:
    """Role -> child object (wheels and curves) of a pair."""
    out = {}
    for o in pair.InList:
        proxy = getattr(o, "Proxy", None)
        if getattr(proxy, "Type", None) in (WHEEL_TYPE, CURVE_TYPE) and \
                getattr(o, "Pair", None) == pair:
            out[o.Role] = o
    return out


def wheels(pair):
    """(DrivingGear, DrivenGear) objects of a pair."""
    c = children(pair)
    return c.get("DrivingGear"), c.get("DrivenGear")


def is_pair(obj) -> bool:
    return getattr(getattr(obj, "Proxy", None), "Type", None) == PAIR_TYPE
