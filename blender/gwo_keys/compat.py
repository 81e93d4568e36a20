"""Two fixes for Blender 3.4's own importers, applied at register() only
where this Blender needs them, and taken back at unregister().

- The BVH importer (io_anim_bvh/import_bvh.py) opens files with mode 'rU',
  which Python 3.11 rejects ('U' meant universal newlines, the default of
  text mode since Python 3). When the running Python rejects 'rU' (tried on
  os.devnull, not guessed from its version), the importer module gets an
  `open` of its own that drops the 'U'; the builtin `open` and every other
  module are left alone.
- The glTF importer names `numpy.bool`, which numpy 1.24 removed and numpy
  2 brought back as `numpy.bool_`. When numpy has no `numpy.bool`, it is set
  to `numpy.bool_`. This one is on numpy itself: the importer reaches numpy
  from several modules, and reloading the glTF add-on would undo a patch
  of its module's `np`.

Nothing here imports bpy, so the fixes can be tried in a plain Python.
"""

import builtins
import importlib
import os
import warnings

BVH_IMPORTER = "io_anim_bvh.import_bvh"

# (name, undo) for every fix in place, in the order applied.
_applied = []


def open_rejects_u(opener=None):
    """True when `opener` (default: the builtin open) refuses mode 'rU'."""
    opener = opener or builtins.open
    with warnings.catch_warnings():
        # Pythons before 3.11 accept it with a DeprecationWarning.
        warnings.simplefilter("ignore")
        try:
            opener(os.devnull, "rU").close()
        except ValueError:
            return True
    return False


def numpy_lacks_bool(numpy):
    with warnings.catch_warnings():
        # numpy 1.24 warns (FutureWarning) on the look-up of the removed name.
        warnings.simplefilter("ignore")
        return not hasattr(numpy, "bool")


def open_without_u(opener):
    """`opener` with any 'U' taken out of a text mode."""

    def open_(file, mode="r", *args, **kwargs):
        if isinstance(mode, str) and "U" in mode:
            mode = mode.replace("U", "") or "r"
        return opener(file, mode, *args, **kwargs)

    return open_


def _fix_bvh_open(import_module, opener):
    if not open_rejects_u(opener):
        return None
    try:
        module = import_module(BVH_IMPORTER)
    except ImportError:
        return None
    if "open" in vars(module):
        # Someone already gave the importer its own open: leave it be.
        return None
    wrapper = open_without_u(opener)
    module.open = wrapper

    def undo():
        if vars(module).get("open") is wrapper:
            del module.open

    return f"{BVH_IMPORTER}.open without 'U'", undo


def _fix_numpy_bool(import_module):
    try:
        numpy = import_module("numpy")
    except ImportError:
        return None
    if not numpy_lacks_bool(numpy):
        return None
    value = numpy.bool_
    numpy.bool = value

    def undo():
        if vars(numpy).get("bool") is value:
            del numpy.bool

    return "numpy.bool = numpy.bool_", undo


def apply(import_module=importlib.import_module, opener=None):
    """Puts in place the fixes this Python and numpy need and no others;
    returns their names ([] when none is needed). `import_module` and
    `opener` stand in for importlib.import_module and the builtin open
    (replaceable for tests). Calling it again adds nothing."""
    opener = opener or builtins.open
    if not _applied:
        for fix in (_fix_bvh_open(import_module, opener), _fix_numpy_bool(import_module)):
            if fix is not None:
                _applied.append(fix)
    return applied()


def applied():
    """Names of the fixes in place."""
    return [name for name, _ in _applied]


def undo():
    """Takes back every fix that is still the one put in place."""
    while _applied:
        _, take_back = _applied.pop()
        take_back()
