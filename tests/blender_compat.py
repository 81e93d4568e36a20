#!/usr/bin/env python3
"""Checks the add-on's importer fixes (blender/gwo_keys/compat.py) in a plain
Python, without Blender, on stand-in modules: a numpy with or without
`numpy.bool`, a BVH importer module with or without an `open` of its own, and
an `open` that accepts or refuses mode 'rU'. Each fix must be applied exactly
when its stand-in needs it, report itself, leave everything else as it was,
and be taken back by undo(). Also checks that the detection agrees with this
Python (3.11 removed 'rU'). tests/blender_addon.py runs it; so can
    python3 tests/blender_compat.py
"""
import importlib.util
import os
import sys
import types
import warnings

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BVH_FIX = "io_anim_bvh.import_bvh.open without 'U'"
NUMPY_FIX = "numpy.bool = numpy.bool_"


def load_compat():
    """compat.py alone (the package's __init__ needs bpy)."""
    path = os.path.join(ROOT, "blender", "gwo_keys", "compat.py")
    spec = importlib.util.spec_from_file_location("gwo_keys_compat_under_test", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


class Opener:
    """An `open` that records its calls; refuses 'U' modes like Python 3.11 when asked to."""

    def __init__(self, refuses_u):
        self.refuses_u = refuses_u
        self.calls = []

    def __call__(self, file, mode="r", *args, **kwargs):
        if self.refuses_u and "U" in mode:
            raise ValueError(f"invalid mode: '{mode}'")
        self.calls.append((file, mode, args, kwargs))
        return types.SimpleNamespace(close=lambda: None, mode=mode)


def fake_numpy(has_bool):
    numpy = types.ModuleType("numpy")
    numpy.bool_ = type("bool_", (), {})
    if has_bool:
        numpy.bool = numpy.bool_
    else:
        def missing(name):
            # What numpy 1.24 does on the removed alias: a warning, then AttributeError.
            warnings.warn(f"In the future `np.{name}` will be defined", FutureWarning)
            raise AttributeError(f"module 'numpy' has no attribute '{name}'")
        numpy.__getattr__ = missing
    return numpy


def fake_importer(own_open=None):
    module = types.ModuleType("io_anim_bvh.import_bvh")
    if own_open is not None:
        module.open = own_open
    return module


def importer_of(modules):
    asked = []

    def import_module(name):
        asked.append(name)
        if name not in modules:
            raise ImportError(f"No module named '{name}'")
        return modules[name]

    return import_module, asked


def snapshot(modules):
    return {name: dict(vars(m)) for name, m in modules.items()}


def case(compat, name, refuses_u, numpy_has_bool, importer="plain"):
    """Runs apply() and undo() on one set of stand-ins; returns the problems found."""
    opener = Opener(refuses_u)
    modules = {"numpy": fake_numpy(numpy_has_bool)}
    own_open = Opener(False)
    if importer == "plain":
        modules["io_anim_bvh.import_bvh"] = fake_importer()
    elif importer == "own open":
        modules["io_anim_bvh.import_bvh"] = fake_importer(own_open)
    before = snapshot(modules)
    import_module, _ = importer_of(modules)
    problems = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        fixed = compat.apply(import_module=import_module, opener=opener)
    if caught:
        problems.append(f"apply() let out a warning: {caught[0].message}")
    want = []
    if refuses_u and importer == "plain":
        want.append(BVH_FIX)
    if not numpy_has_bool:
        want.append(NUMPY_FIX)
    if fixed != want:
        problems.append(f"applied {fixed}, wanted {want}")
    if compat.applied() != fixed:
        problems.append(f"applied() says {compat.applied()}, apply() returned {fixed}")
    if compat.apply(import_module=import_module, opener=opener) != fixed:
        problems.append("a second apply() changed what is applied")
    numpy = modules["numpy"]
    bvh = modules.get("io_anim_bvh.import_bvh")
    if NUMPY_FIX in want and vars(numpy).get("bool") is not numpy.bool_:
        problems.append("numpy.bool is not numpy.bool_")
    if BVH_FIX in want:
        opener.calls.clear()
        bvh.open("clip.bvh", "rU")
        bvh.open("clip.bvh", "rb", 0, encoding=None)
        bvh.open("clip.bvh")
        seen = [(c[1], c[2], c[3]) for c in opener.calls]
        if seen != [("r", (), {}), ("rb", (0,), {"encoding": None}), ("r", (), {})]:
            problems.append(f"the importer's open passed on {seen}")
    if importer == "own open" and bvh.open is not own_open:
        problems.append("the importer's own open was replaced")
    changed = {n for n in modules if vars(modules[n]) != before[n]}
    expected_changed = {"numpy"} if NUMPY_FIX in want else set()
    if BVH_FIX in want:
        expected_changed.add("io_anim_bvh.import_bvh")
    if changed != expected_changed:
        problems.append(f"changed {sorted(changed)}, expected {sorted(expected_changed)}")
    compat.undo()
    if compat.applied():
        problems.append(f"after undo() still applied: {compat.applied()}")
    after = snapshot(modules)
    if after != before:
        problems.append("undo() did not restore " + ", ".join(
            n for n in modules if after[n] != before[n]))
    return problems


def undo_keeps_others(compat):
    """undo() leaves a value someone else put in after the fix."""
    modules = {"numpy": fake_numpy(False), "io_anim_bvh.import_bvh": fake_importer()}
    import_module, _ = importer_of(modules)
    compat.apply(import_module=import_module, opener=Opener(True))
    theirs, their_open = object(), Opener(False)
    modules["numpy"].bool = theirs
    modules["io_anim_bvh.import_bvh"].open = their_open
    compat.undo()
    problems = []
    if vars(modules["numpy"]).get("bool") is not theirs:
        problems.append("undo() removed a numpy.bool set after the fix")
    if vars(modules["io_anim_bvh.import_bvh"]).get("open") is not their_open:
        problems.append("undo() removed an importer open set after the fix")
    return problems


def nothing_asked_when_nothing_needed(compat):
    """On a Python that takes 'rU', the BVH importer is not even imported."""
    modules = {"numpy": fake_numpy(True), "io_anim_bvh.import_bvh": fake_importer()}
    import_module, asked = importer_of(modules)
    compat.apply(import_module=import_module, opener=Opener(False))
    compat.undo()
    if "io_anim_bvh.import_bvh" in asked:
        return ["the BVH importer was imported anyway"]
    return []


def main():
    compat = load_compat()
    problems = []
    cases = [
        ("Python 3.11 and numpy 1.24 (Debian's Blender 3.4)", True, False, "plain"),
        ("a Python that takes 'rU' and a numpy with numpy.bool", False, True, "plain"),
        ("Python 3.11 and numpy 2", True, True, "plain"),
        ("an older Python and numpy 1.24", False, False, "plain"),
        ("no BVH importer", True, False, "absent"),
        ("a BVH importer with its own open", True, True, "own open"),
    ]
    for name, refuses_u, has_bool, importer in cases:
        found = case(compat, name, refuses_u, has_bool, importer)
        problems += found
        print(f"FAILED compat, {name}: {'; '.join(found)}" if found else f"ok compat, {name}")
    for name, check in (("undo() leaves what others set after the fixes", undo_keeps_others),
                        ("nothing needed, nothing imported", nothing_asked_when_nothing_needed)):
        found = check(compat)
        problems += found
        print(f"FAILED compat, {name}: {'; '.join(found)}" if found else f"ok compat, {name}")
    version = sys.version.split()[0]
    refuses = compat.open_rejects_u()
    if refuses != (sys.version_info >= (3, 11)):
        problems.append(version)
        print(f"FAILED compat, this Python {version}: open_rejects_u() is {refuses}")
    else:
        print(f"ok compat, this Python {version} {'refuses' if refuses else 'takes'} 'rU' "
              "and the check says so")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
