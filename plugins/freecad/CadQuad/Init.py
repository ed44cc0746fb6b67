# FreeCAD runs this at start-up, with or without the GUI: make cadquad importable.
#
# plugins/freecad/install.sh writes the site-packages folder that holds cadquad and
# shapely (a venv over the system Python that FreeCAD runs) into "cadquad-site.txt"
# in FreeCAD's user data folder; CADQUAD_SITE, if set, overrides it. The folder goes
# first on sys.path, so its shapely wins over an older one of the system's.


def _cadquad_site():
    # Imports inside: FreeCAD runs this file with separate globals and locals.
    import os
    import site
    import sys

    import FreeCAD

    path = os.environ.get("CADQUAD_SITE")
    if not path:
        record = os.path.join(FreeCAD.getUserAppDataDir(), "cadquad-site.txt")
        if os.path.isfile(record):
            with open(record) as fh:
                path = fh.read().strip()
    if path and os.path.isdir(path) and path not in sys.path:
        before = list(sys.path)
        site.addsitedir(path)  # also runs its .pth files (an editable cadquad is one)
        added = [p for p in sys.path if p not in before]
        sys.path[:] = added + before
    elif path and not os.path.isdir(path):
        FreeCAD.Console.PrintWarning(
            f"CadQuad: the cadquad site folder {path!r} does not exist; run install.sh\n"
        )


_cadquad_site()
