"""The paper reproduced exactly: eq. (5)'s node matrix, Program 3's six-node
triangles and quads, Program 1's coordinates, for a single quadrilateral."""

import numpy as np
import pytest

import cadquad
from cadquad.schemes.paper.refine import paper_rr

from helpers import check_mesh

# Eq. (5) written out for n = 4 (rows from v = 0 upwards; 1-based node numbers):
# row 0: 1, 5, 6, ..., n+3, 2; row 1: 4n, 4n+1, ..., 5n-1, n+4; ...;
# row n-1: 3n+2, n^2+n+3, ..., (n+1)^2, 2n+2; row n: 4, 3n+1, 3n, ..., 2n+3, 3.
EQ5_N4 = [
    [1, 5, 6, 7, 2],
    [16, 17, 18, 19, 8],
    [15, 20, 21, 22, 9],
    [14, 23, 24, 25, 10],
    [4, 13, 12, 11, 3],
]


def test_rr_matches_eq5():
    assert paper_rr(4).tolist() == EQ5_N4


def program3_rr(n):
    """Program 3's loops, transcribed literally (1-based MATLAB indices)."""
    elm = {}
    elm[1] = 1
    elm[n + 1] = 2
    elm[(n + 1) * (n + 1)] = 3
    elm[(n + 1) * n + 1] = 4
    kk = 4
    for k in range(2, n + 1):
        kk += 1
        elm[k] = kk
    nni = 1
    for i in range(0, n - 1):
        nni += n + 1
        elm[nni] = 4 * n - i
    nni = n + 1
    for i in range(0, n - 1):
        nni += n + 1
        elm[nni] = (n + 4) + i
    nni = (n + 1) ** 2
    for i in range(0, n - 1):
        nni -= 1
        elm[nni] = (2 * n + 3) + i
    nni, jj = 1, 0
    for _i in range(1, n):
        nni += n + 1
        for j in range(1, n):
            jj += 1
            elm[nni + j] = 4 * n + jj
    rr = np.zeros((n + 1, n + 1), dtype=int)
    kk = 0
    for j in range(n + 1):
        for k in range(n + 1):
            kk += 1
            rr[j, k] = elm[kk]
    return rr


def program3_elements(n):
    rr = program3_rr(n)
    R = lambda i, j: rr[i - 1, j - 1]  # noqa: E731  (MATLAB indexing)
    eln = []
    N = n + 1
    for k in range(1, n + 1, 2):
        i = k
        for j in range(1, N - 1, 2):
            eln.append([R(i, j), R(i, j + 2), R(i + 2, j), R(i, j + 1), R(i + 1, j + 1), R(i + 1, j)])
        for jj in range(1, N - 1, 2):
            eln.append(
                [
                    R(i + 2, jj + 2),
                    R(i + 2, jj),
                    R(i, jj + 2),
                    R(i + 2, jj + 1),
                    R(i + 1, jj + 1),
                    R(i + 1, jj + 2),
                ]
            )
    nnd = N * N
    for e in eln:
        nnd += 1
        e.append(nnd)
    nodes = []
    for e in eln:
        nodes.append([e[6], e[5], e[0], e[3]])
        nodes.append([e[6], e[3], e[1], e[4]])
        nodes.append([e[6], e[4], e[2], e[5]])
    return np.array(eln), np.array(nodes)


def program1_coords(q, n):
    """Program 2's (u, v) for the grid, mapped as Program 1 does (piecewise affine
    about the diagonal u + v = 1), then Program 2's centroids."""
    (x1, y1), (x2, y2), (x3, y3), (x4, y4) = q
    ui = [0, 1, 1, 0]
    vi = [0, 0, 1, 1]
    ui += [i / n for i in range(1, n)]
    vi += [0] * (n - 1)
    ui += [1] * (n - 1)
    vi += [i / n for i in range(1, n)]
    ui += [1 - i / n for i in range(1, n)]
    vi += [1] * (n - 1)
    ui += [0] * (n - 1)
    vi += [1 - i / n for i in range(1, n)]
    for i in range(1, n):
        for j in range(1, n):
            ui.append(j / n)
            vi.append(i / n)
    eln, _ = program3_elements(n)
    g = []
    for U, V in zip(ui, vi, strict=True):
        if U + V < 1 - 1e-12:
            g.append((x1 + U * (x2 - x1) + V * (x4 - x1), y1 + U * (y2 - y1) + V * (y4 - y1)))
        elif abs(U + V - 1) <= 1e-12:
            g.append((x2 + V * (x4 - x2), y2 + V * (y4 - y2)))
        else:
            g.append(
                (
                    x3 + (1 - U) * (x4 - x3) + (1 - V) * (x2 - x3),
                    y3 + (1 - U) * (y4 - y3) + (1 - V) * (y2 - y3),
                )
            )
    g = np.array(g)
    cent = g[eln[:, :3] - 1].mean(axis=1)
    return np.vstack([g, cent])


@pytest.mark.parametrize("n", [2, 4, 6, 8, 10, 14])
def test_rr_matches_program3(n):
    assert np.array_equal(paper_rr(n), program3_rr(n))


QUADS = {
    "unit square (Program 1, skip=1)": [(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)],
    "arbitrary quadrilateral (skip=2)": [(1, 1), (5, 2), (4, 4), (2, 5)],
    "arbitrary quadrilateral (skip=3)": [(5, 2), (4, 4), (2, 5), (1, 1)],
}


@pytest.mark.parametrize("name", list(QUADS))
@pytest.mark.parametrize("n", [2, 4, 6, 8])
def test_paper_numbering_reproduces_programs_1_to_3(name, n):
    q = QUADS[name]
    m = cadquad.mesh(q, divisions=n, numbering="paper")
    eln, nodes = program3_elements(n)
    assert np.array_equal(m.triangles6, eln - 1)
    assert np.array_equal(m.quads, nodes - 1)
    np.testing.assert_allclose(m.points, program1_coords(q, n), rtol=0, atol=1e-14)
    check_mesh(m, q)


def test_paper_numbering_is_the_paper_figure_for_n2():
    # n = 2: 9 grid nodes + 2 centroids, 6 quads; the first quad is <c1, rr(2,1), rr(1,1), rr(1,2)>.
    m = cadquad.mesh([(0, 0), (1, 0), (1, 1), (0, 1)], divisions=2, numbering="paper")
    assert len(m.points) == 11 and len(m.quads) == 6
    assert (m.quads[0] + 1).tolist() == [10, 8, 1, 5]
    np.testing.assert_allclose(m.points[9], [1 / 3, 1 / 3])
    np.testing.assert_allclose(m.points[10], [2 / 3, 2 / 3])


def test_default_numbering_is_the_paper_mesh_along_the_better_diagonal():
    # The default numbering may take the other diagonal (the one whose quads score
    # better); the mesh is then the paper's for the vertex order starting one later.
    key = lambda m: sorted(map(tuple, np.round(np.sort(m.points[m.quads].reshape(-1, 8), axis=1), 12)))  # noqa: E731
    q = [(1, 1), (5, 2), (4, 4), (2, 5)]
    default = key(cadquad.mesh(q, divisions=6, scheme="quads"))
    paper = [key(cadquad.mesh(q[s:] + q[:s], divisions=6, numbering="paper")) for s in (0, 1)]
    assert paper[0] != paper[1]
    assert default in paper


def test_paper_numbering_needs_a_single_quadrilateral():
    with pytest.raises(cadquad.errors.ParameterError, match="single quadrilateral.*6 sides"):
        cadquad.mesh("six_sided", numbering="paper", scheme="quads")
