"""Draw the README's pictures of CAD meshes: ``python docs/cad_pictures.py``.

The top face of the plate with bolt holes, coloured by scaled Jacobian, and the
L-bracket's watertight surface mesh in an isometric view (matplotlib).
"""

from __future__ import annotations

import warnings
from pathlib import Path

import build123d as bd
import matplotlib
import numpy as np

import cadquad
from cadquad.cad import NonPlanarFaceWarning

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402

HERE = Path(__file__).resolve().parent
MODELS = HERE.parent / "models" / "cad"


def plate_top_face() -> Path:
    plate = bd.import_step(MODELS / "plate_with_holes.step")
    top = plate.faces().sort_by(bd.Axis.Z)[-1]
    m = cadquad.mesh(top, size=2.0)
    sj = cadquad.quality(m).scaled_jacobian
    fig, ax = plt.subplots(figsize=(9, 5.6))
    from matplotlib.collections import PolyCollection

    pc = PolyCollection(m.points[m.quads][..., :2], array=sj, cmap="RdYlBu", edgecolors="k", linewidths=0.25)
    pc.set_clim(0.0, 1.0)
    ax.add_collection(pc)
    ax.autoscale()
    ax.set_aspect("equal")
    ax.set_title(
        f"plate_with_holes.step, top face, size 2: {len(m.quads)} quads, "
        f"scaled Jacobian min {sj.min():.3f}, mean {sj.mean():.3f}"
    )
    fig.colorbar(pc, ax=ax, label="scaled Jacobian", shrink=0.8)
    out = HERE / "plate_with_holes_top.png"
    fig.savefig(out, dpi=110, bbox_inches="tight")
    return out


def bracket_3d() -> Path:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NonPlanarFaceWarning)
        m = cadquad.mesh(MODELS / "l_bracket.step", size=2.5)
    fig = plt.figure(figsize=(8, 7))
    ax = fig.add_subplot(projection="3d")
    face_of = np.empty(len(m.quads), dtype=np.int64)
    for k, name in enumerate(m.cad.faces):
        face_of[m.cell_sets[name]] = k
    colours = plt.cm.tab20(face_of % 20)
    ax.add_collection3d(
        Poly3DCollection(m.points[m.quads], facecolors=colours, edgecolors="k", linewidths=0.3)
    )
    lo, hi = m.points.min(axis=0), m.points.max(axis=0)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    ax.set_box_aspect(hi - lo)
    ax.view_init(elev=25, azim=-60)
    ax.set_axis_off()
    ax.set_title(
        f"l_bracket.step, size 2.5: {len(m.quads)} quads on {len(m.cad.faces)} faces, "
        f"watertight: {m.is_watertight}"
    )
    out = HERE / "l_bracket_3d.png"
    fig.savefig(out, dpi=110, bbox_inches="tight")
    return out


def _top_face_picture(m: cadquad.QuadMesh, name: str, title: str, fontsize: float) -> Path:
    """The part's highest face coloured by scaled Jacobian, titled ``title`` followed by
    its counts (``{cut}`` in ``title``: the rows cut short on it), written as ``name``."""
    from matplotlib.collections import PolyCollection

    top = max(m.cad.faces, key=lambda f: m.points[m.quads[m.cell_sets[f]]][..., 2].mean())
    quads = m.quads[m.cell_sets[top]]
    sj = cadquad.quality(m).scaled_jacobian[m.cell_sets[top]]
    cut = [f.why.split(": ", 2)[2] for f in m.info.fallbacks if top + ":" in f.why]
    fig, ax = plt.subplots(figsize=(9, 5.6))
    pc = PolyCollection(m.points[quads][..., :2], array=sj, cmap="RdYlBu", edgecolors="k", linewidths=0.25)
    pc.set_clim(0.0, 1.0)
    ax.add_collection(pc)
    ax.autoscale()
    ax.set_aspect("equal")
    counts = dict(n=len(quads), total=len(m.quads), lo=sj.min(), mean=sj.mean(), cut="; ".join(cut) or "none")
    ax.set_title(title.format(**counts), fontsize=fontsize)
    fig.colorbar(pc, ax=ax, label="scaled Jacobian", shrink=0.8)
    out = HERE / name
    fig.savefig(out, dpi=110, bbox_inches="tight")
    return out


def plate_graded() -> Path:
    """The plate meshed whole at size 2, refined near one hole's wall (0.4, growth 1.2): its top face."""
    plate = bd.import_step(MODELS / "plate_with_holes.step")
    hole = max((f for f in plate.faces() if f.geom_type == bd.GeomType.CYLINDER), key=lambda f: f.center().X)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NonPlanarFaceWarning)
        m = cadquad.mesh(plate, size=[2.0, cadquad.Refine(near=hole, size=0.4, growth=1.2)])
    title = (
        "plate_with_holes.step, size 2, Refine(near=hole wall, size=0.4, growth=1.2): top face "
        "{n} of {total} quads, scaled Jacobian min {lo:.3f}, mean {mean:.3f}"
    )
    return _top_face_picture(m, "graded_cad_plate.png", title, 9)


def plate_layers() -> Path:
    """The plate meshed whole at size 2 with ``layers=2``: its top face (rows around the
    holes; the outer loop gives way, 5 mm from them)."""
    plate = bd.import_step(MODELS / "plate_with_holes.step")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NonPlanarFaceWarning)
        m = cadquad.mesh(plate, size=2.0, layers=2)
    title = (
        "plate_with_holes.step, size 2, layers=2: top face {n} quads, scaled Jacobian min "
        "{lo:.3f}, mean {mean:.3f}; cut: {cut}"
    )
    return _top_face_picture(m, "layers_cad_plate.png", title, 8)


def plate_ogrid() -> list[Path]:
    """A 10 x 10 plate with a hole of radius 2, and one with a 5 x 2 slot, at size 0.5: their
    top faces, O-grid faces (``docs/mapped.md``)."""
    out = []
    for name, cut, what in (
        ("ogrid_plate.png", None, "hole r = 2"),
        ("ogrid_slot.png", (5, 2), "slot 5 x 2"),
    ):
        with bd.BuildPart() as p:
            with bd.BuildSketch():
                bd.Rectangle(10, 10)
                if cut:
                    bd.SlotOverall(*cut, mode=bd.Mode.SUBTRACT)
                else:
                    bd.Circle(2, mode=bd.Mode.SUBTRACT)
            bd.extrude(amount=1)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", NonPlanarFaceWarning)
            m = cadquad.mesh(p.part, size=0.5)
        title = f"plate 10 x 10, {what}, size 0.5: an O-grid face, {{n}} quads, scaled Jacobian min {{lo:.3f}}, mean {{mean:.3f}}"
        out.append(_top_face_picture(m, name, title, 9))
    return out


if __name__ == "__main__":
    for path in (plate_top_face(), bracket_3d(), plate_graded(), plate_layers(), *plate_ogrid()):
        print(path)
