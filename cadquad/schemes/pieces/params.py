"""The pieces mesher's parameters: one frozen :class:`PiecesParams`, :data:`DEFAULT`.

These are algorithm choices (how fine, how graded, when triangles merge), each chosen
or checked by measurement where it says so; geometric tolerances are in
:data:`cadquad._base.tolerance.TOL`. Every step takes a ``params`` argument
(default :data:`DEFAULT`), so an experiment changes one value without touching the
module. The switches that were always on (a layer of nodes along the boundary, the
extra layer nodes at reflex corners, the worst-quad search after smoothing) are no
longer switches: their code always runs.

Examples
--------
>>> DEFAULT.merge_min_sj, DEFAULT.grading
(0.5, 0.5)
>>> from dataclasses import replace
>>> replace(DEFAULT, grading=0.3).grading
0.3
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["PiecesParams", "DEFAULT"]


@dataclass(frozen=True)
class PiecesParams:
    """The parameters of the pieces mesher (see the module docstring)."""

    # -- the lattice of interior nodes (:mod:`~cadquad.schemes.pieces.lattice`) -------------

    #: Interior lattice nodes keep at least this many spacings from the boundary.
    boundary_clearance: float = 0.45
    #: How fast the node spacing may grow away from a finer boundary: the size field
    #: is ``min_j (len_j + grading * distance to segment j)``.
    grading: float = 0.5
    #: Boundary segments shorter than this fraction of the spacing refine the lattice as
    #: if they were this long: a very short edge must not blow up the count (measured
    #: in ``tests/test_pieces_mesher.py``: it stays within 3x of a square's; 1/8 gave 3.25x).
    min_refined: float = 0.25
    #: A boundary loop whose bounding box is smaller across than this many spacings (a
    #: small hole, not a long thin slot) is graded down to its own segments, whatever
    #: ``min_refined`` says.
    small_loop: float = 1.0
    #: A lattice cell is split in four while the size field at its centre is below
    #: this fraction of its side (so spacings halve towards fine boundary segments).
    split_below: float = 0.8
    #: With a graded size, a lattice cell stays whole while its side is at most twice this
    #: many sizes at its centre (its quads' edges: half the side), and a piece edge has no
    #: midpoint added below twice it. 1.0 (the size itself) is the old behaviour; 1.1 (the
    #: split's own allowance) made under 1 % fewer quads on ``benchmarks/graded_count.py``'s
    #: regions but left a centre node in the corner piece at the quarter plate's hole
    #: (h = 0.8, ``tests/test_pieces_corners.py``), splitting its right angle.
    graded_cell: float = 1.05
    #: With a graded size, smoothing and the worst-quad search may stretch an edge to this
    #: many sizes at its midpoint: the split's own allowance
    #: (:data:`~cadquad.schemes.pieces.split.GRADED_SLACK`), under the promise's 1.25. At
    #: 1.0 (before) the caps held still the nodes of edges near the size, and the worst
    #: quads with them (docs/graded.md).
    graded_stretch: float = 1.1
    #: With a graded size, the quadtree steps by ``sqrt 2`` as well as by 2: a cell that
    #: a turned lattice ``sqrt 2`` finer would fit gets its centre node only
    #: (:func:`~cadquad.schemes.pieces.lattice.interior`), so cells sit nearer the size.
    half_levels: bool = True
    #: Cells whose centre is this many spacings from the boundary need no refinement and
    #: no clearance tests for their corners (nor a test against the boundary layer).
    far: float = 3.2
    #: Lattice cells whose centre is at least this many spacings from the boundary, and
    #: with no refined cell around, are pieces as they are (not triangulated).
    direct_clearance: float = 1.6

    # -- the layer of nodes one segment inside the boundary ---------------------------------

    #: How deep the layer sits, as a fraction of its segments' length.
    layer_depth: float = 0.9
    #: Lattice nodes keep this many of their spacings from every layer node.
    layer_clearance: float = 0.75
    #: Reflex corners get two more layer nodes, along their segments' normals, at
    #: corners turning more than 45 degrees (the cosine of the turn below this).
    reflex_cos: float = 0.7
    #: A layer node within this many spacings of a lattice node moves onto it.
    layer_snap: float = 0.3

    # -- merging triangles into quadrilaterals (:mod:`~cadquad.schemes.pieces.merge`) -------

    #: Pairs of triangles merge into a quadrilateral piece only if its scaled
    #: Jacobian is at least this (0.2 to 0.65 measured on seven CAD cases gave the same
    #: worst and mean quads within noise; 0.5 is the middle).
    merge_min_sj: float = 0.5
    #: A convex boundary corner of at most this (degrees) in exactly two triangles: their
    #: pair merges first, so the corner ends in one quad of its whole angle, not two halves.
    corner_max: float = 130.0
    #: After the best-first merge, rounds of augmenting paths (free triangle - merged
    #: pair(s) - free triangle, re-paired) leave fewer triangles over, each new pair at
    #: least this scaled Jacobian, a flip only where its pieces split no worse (None: no
    #: rounds). Off: at 0.5, on the CAD corpus, irregular interior nodes -12 % and the
    #: mean up on 28 of 36 parts, but the worst quad down on 8 (docs/graded.md, "Fewer
    #: triangles left over").
    augment_min_sj: float | None = None
    #: A triangle joins no quadrilateral as a pentagon that would hold alone a boundary
    #: node's whole angle above this (degrees): the quad there keeps it, between the node's
    #: boundary midpoints, whatever the smoothing does.
    lone_corner_max: float = 150.0
    #: Rounds in which triangles left over by the pair merge join a neighbouring
    #: quadrilateral as a pentagon (split into five quads) where that splits better ...
    absorb_rounds: int = 1
    #: ... by more than this in the worst scaled Jacobian of the split.
    absorb_gain: float = 1e-3

    # -- the boundary of a region (:mod:`~cadquad.schemes.pieces.boundary`) -----------------

    #: Sides meeting at less than this (degrees) make a sharp corner: the nodes of one side
    #: near it lie in the diametral circles of the other's segments unless both are divided
    #: alike, which the triangulation's recovery cannot always reach.
    sharp_corner: float = 30.0
    #: Chords meeting at less than this (degrees) make a cusp (two tangent curves): dividing
    #: the curves finer there gives the same shapes smaller, so a quad made not strictly
    #: convex by a curve's midpoint near a cusp is not a reason to divide them finer.
    cusp_corner: float = 5.0
    #: Rounds of pairing boundary nodes across narrow gaps before each meshing try (a round
    #: adds the feet of the nodes that keep a segment out; near a sharp corner the feet of
    #: feet stop after a round or two).
    pairing_rounds: int = 30
    #: Pairing puts no node closer to another than this fraction of its side's even
    #: division (as the even division's retries stop at 64 times finer) ...
    pairing_finest: float = 1.0 / 64
    #: ... and stops once the boundary has this many times the even division's nodes (a
    #: sliver a few 1e-5 wide, ``tests/test_pieces_regions.py``, needs about 5x): a boundary that
    #: still keeps segments out then is refused, not meshed for minutes.
    pairing_nodes: int = 16
    #: A ring vertex turning at most 180 minus this (degrees) ...
    flat_vertex: float = 160.0
    #: ... at the end of a coarse segment under the first of these times the one on its other
    #: side, and at least the second times the size, is the midpoint node of one segment
    #: joining the two (:func:`~cadquad.schemes.pieces.boundary.flat_vertex_mids`; (0, 0):
    #: never). Under 1e-3 sizes (near-duplicate vertices, ``tests/test_robust_s26.py``) the
    #: quad at the short side's far end got a corner of sine 6e-8 or an edge 1.4 % over the size.
    flat_short: tuple[float, float] = (0.25, 1e-3)
    #: A hole (or part) smaller across than this fraction of the size is a tiny one: Qhull's
    #: Delaunay test loses its triangles there.
    tiny_loop: float = 0.01

    # -- boundary-aligned layers (:mod:`~cadquad.schemes.pieces.layers`) ---------------------

    #: Rows of quads along every boundary loop before the pieces mesh the rest (0: none,
    #: the meshes as before).
    rows: int = 0
    #: A ring node with an interior angle below this (degrees) is a convex corner: one
    #: corner quad ...
    layer_convex: float = 135.0
    #: ... above this, a re-entrant corner: a fan of quads.
    layer_reentrant: float = 225.0
    #: A row stops where it would come within this many sizes of another ring (or of its
    #: own ring's other side): room left for the pieces between.
    layer_gap: float = 1.0
    #: A row whose quads (before smoothing) have a scaled Jacobian below this is not made.
    layer_min_sj: float = 0.2
    #: The offset ring grows (a node takes three) where its edges would be longer than
    #: this many sizes ...
    layer_stretch: float = 0.8
    #: ... and more than this many times longer than the edge it is offset from.
    layer_longer: float = 1.05
    #: Where a node grows the ring: its middle offset node this many depths out ...
    layer_lift: float = 1.15
    #: ... and the two beside it this many depths along the boundary.
    layer_spread: float = 0.577
    #: Where the worst quad of a face with rows is below this, the region inside the rows
    #: is meshed again with its lattice graded down to the innermost rings' own segments
    #: (:attr:`min_refined` taken as :attr:`layer_min_refined`), and kept where its worst
    #: is higher: the worst quads sat where the pieces met a ring much finer than the size
    #: (a lattice node joined to several ring segments). Only then, for the count: graded
    #: so on every face, ``benchmarks/layers_quality.py``'s regions got 21-35 % more quads
    #: (docs/graded.md). 0: never.
    layer_regrade_below: float = 0.5
    #: ... the inner region's :attr:`min_refined` then (0: graded down to any segment) ...
    layer_min_refined: float = 0.0
    #: ... and its :attr:`grading`, each in turn while the worst stays below
    #: :attr:`layer_regrade_below`: the steeper first, for the count (0.75 alone left the
    #: plate with 4 holes at ``layers=3`` 0.461, under its 0.477 without rows; 0.5 alone
    #: made 10-30 % more quads there and on the bracket, docs/graded.md).
    layer_regradings: tuple[float, ...] = (0.75, 0.5)

    #: Smoothing's moves cut to the size before its back-off (``smoothing.smooth``'s
    #: ``shorten``, on for the structured meshes). Off here, measured (session 27): on the
    #: 217 random polygons the pieces mesh it raised the mean (0.9110 -> 0.9142) but moved the
    #: worst quad both ways (down by over 0.01 on 28, up on 30); on the CAD corpus's 72
    #: meshes the worst fell on 8 by over 0.005 (``slit_face`` at /80 by 0.071), rose on 12.
    shorten_moves: bool = False

    # -- topological clean-up of the band's quads (:mod:`cadquad.kernels.cleanup`) ---------

    #: After smoothing, the band's worst quads are raised once (the floor), then these steps
    #: run, none taking a quad below it: the face's worst after the last raise
    #: (``improve_faces``, which never lowers a worst) is no lower than without them on a
    #: one-face region. Measured together on ``benchmarks/pieces_origin.py``'s 33 regions
    #: (session 29, docs/graded.md "Where the mean is lost"): mean scaled Jacobian 0.922 ->
    #: 0.932, irregular interior nodes -10 %, the worst up on 26 and down on none, 1.75x the
    #: CPU time; the CAD corpus's mean 0.918 -> 0.927 at ``--divisions 25``. Session 30 fixed
    #: what they broke in the suite (the bent-segment check now before them, none without
    #: merging, no boundary node left further from its ideal count) and cut the clean-up's
    #: rounds: the corpus then 0.9184 -> 0.9263 (worst 0.490 -> 0.503, down on 3 by at most
    #: 0.0055, ``bolt_plate_stack``), irregular -12 %, but still +13 % CPU at ``--divisions
    #: 25`` (the steps 11-13 % of the corpus's CPU at 25 and 80), over the +8 % allowed against
    #: issue 14's speed goal: off by default. ``PiecesParams(cleanup=True, repair=True,
    #: resmooth="laplace")`` turns them on.
    #:
    #: Edge swaps, diagonal collapses, pair merges and doublet removals lower the band's
    #: irregular nodes (:mod:`cadquad.kernels.cleanup`; docs/graded.md, "Topological
    #: clean-up"): 4060 -> 3753 on the 33 regions alone.
    cleanup: bool = False
    #: A left-over triangle, a merged pair and a triangle re-paired as two pairs
    #: (:mod:`~cadquad.schemes.pieces.repair`), before the clean-up: 3753 -> 3646 with it.
    repair: bool = False
    #: Then the band smoothed again by this method (``None``: not): the mean 0.9248 ->
    #: 0.9320 with laplace, 0.9339 with condition (2.2x the CPU time of no steps).
    resmooth: str | None = None
    #: An operation may lower its quads' worst scaled Jacobian down to this.
    cleanup_min_sj: float = 0.1
    #: At most this many rounds of operations.
    cleanup_rounds: int = 10
    #: Edge swaps too: none gains on the split's quads (every edge has an end at a piece
    #: edge's midpoint, in four quads; none was taken on 5 corpus parts and the three
    #: plates of ``benchmarks/layers_quality.py``), and looking costs 30 % of the clean-up.
    cleanup_swaps: bool = False
    #: Smoothing sweeps of the quads about what the clean-up changed (an operation places
    #: its new node only): 5 raised the mean scaled Jacobian of a third of the changed
    #: fingerprint cases by 0.039 on average against 0.025 without (30: 0.040).
    cleanup_sweeps: int = 5


#: The parameters cadquad meshes with.
DEFAULT = PiecesParams()
