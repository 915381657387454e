"""_find.py: finds and loads libskirt the way users expect, and says where it looked when it cannot:
SKIRT_LIBRARY (an explicit choice, never silently replaced), the package's own folder, the prefix the
package is installed under (<prefix>/lib/libskirt.so for <prefix>/lib/python3.x/site-packages/skirt,
also lib64 and Debian's lib/<multiarch>), the active environment's prefix, a build tree when the
package runs from a source checkout or a venv inside a build folder, then the system loader
(ctypes.util.find_library, then a plain dlopen of the soname, which honours LD_LIBRARY_PATH)."""
import ctypes
import ctypes.util
import os
import sys
import sysconfig
from pathlib import Path

_NAMES = ("libskirt.so", "libskirt.so.0")  # the dev link, then the soname (SOVERSION = major version)


def _lib_dirs(prefix):
    prefix = Path(prefix)
    dirs = [prefix / "lib", prefix / "lib64"]
    multiarch = sysconfig.get_config_var("MULTIARCH")
    if multiarch:
        dirs.append(prefix / "lib" / multiarch)
    return dirs


def _installed_prefix(package_dir):
    """The prefix whose lib/ (or lib64/) holds the site-packages folder the package is in, or None."""
    for parent in package_dir.parents:
        if parent.name in ("site-packages", "dist-packages"):
            for up in parent.parents:
                if up.name in ("lib", "lib64"):
                    return up.parent
            return None
    return None


def _build_trees(package_dir):
    """libskirt.so of build trees above the package: a build folder holding the package's venv (as
    ctest makes), or build*/ folders of the source checkout the package runs from."""
    for parent in package_dir.parents:
        if (parent / "CMakeCache.txt").exists():
            yield parent / "lib"
        if (parent / ".git").exists():  # the checkout's root
            yield from sorted(parent.glob("build*/lib"))
            return


def candidates(package_dir=None):
    """(path or loader name, where it comes from) in the order they are tried."""
    package_dir = Path(package_dir or Path(__file__).resolve().parent)
    env = os.environ.get("SKIRT_LIBRARY")
    if env:
        return [(env, "SKIRT_LIBRARY")]
    out = []
    dirs = [(package_dir, "the package folder")]
    prefix = _installed_prefix(package_dir)
    if prefix is not None:
        dirs += [(d, "the package's install prefix") for d in _lib_dirs(prefix)]
    dirs += [(d, "the Python environment's prefix") for d in _lib_dirs(sys.prefix)]
    dirs += [(d, "a build tree") for d in _build_trees(package_dir)]
    seen = set()
    for d, why in dirs:
        for name in _NAMES:
            p = str(d / name)
            if p not in seen:
                seen.add(p)
                out.append((p, why))
    found = ctypes.util.find_library("skirt")
    if found:
        out.append((found, "ctypes.util.find_library"))
    out += [(name, "the system loader path") for name in _NAMES]
    return out


def load(package_dir=None):
    """The loaded CDLL; ImportError listing every place tried (and why each failed) otherwise."""
    tried = {}  # (folder, why) -> file names missing there, or (message, None) -> None: one line each
    for path, why in candidates(package_dir):
        if os.sep in path and not os.path.exists(path):
            folder, name = os.path.split(path)
            tried.setdefault((folder, why), []).append(name)
            continue
        try:
            return ctypes.CDLL(path)
        except OSError as e:
            tried[(f"{path} ({why}): {e}", None)] = None
    tried = [f"{k[0]}/{','.join(v)} ({k[1]}): not there" if v else k[0] for k, v in tried.items()]
    raise ImportError("skirt: cannot find libskirt. Install it (cmake --install build --prefix <prefix>) next to "
                      "this package, or set SKIRT_LIBRARY to the path of libskirt.so. Looked in:\n  " +
                      "\n  ".join(tried))
