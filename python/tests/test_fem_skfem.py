"""Finite elements against scikit-fem: stiffness matrices, static solves, and the volumetric
locking of P1 tetrahedra at ν = 0.49 measured against quadratic (P2) elements."""

import numpy as np
import pytest
from skfem import Basis, ElementTetP1, ElementTetP2, ElementVector, MeshTet, asm, condense, solve
from skfem.models.elasticity import lame_parameters, linear_elasticity

from prehensa.fem import TetMesh

MESHES = {
    "box": lambda: TetMesh.box((0.02, 0.012, 0.008), 0.002),
    "sphere": lambda: TetMesh.sphere(0.01, 6),
    "ellipsoid": lambda: TetMesh.ellipsoid((0.012, 0.008, 0.006), 6),
    "shell": lambda: TetMesh.cylindrical_shell(0.004, 0.009, 0.02, np.pi, 2),
    # Unstructured: the thesis's 180-node, 200-triangle sphere and a Delaunay block.
    "thesis-sphere": lambda: TetMesh.sphere_delaunay(0.01, 102, 78, 0),
    "delaunay-block": lambda: TetMesh.box_delaunay((0.06, 0.04, 0.01), 60, 2),
    "capsule-shell": lambda: TetMesh.capsule_shell(0.005, 0.011, 0.03, 1),
}


def skfem_basis(mesh, element=ElementTetP1()):
    sk = MeshTet(mesh.nodes.T.copy(), mesh.tets.T.copy())
    return Basis(sk, ElementVector(element))


def node_major_permutation(basis, n):
    """Index of scikit-fem's dof for our dof 3 v + i."""
    dofs = basis.nodal_dofs  # (3, n)
    return np.array([dofs[i, v] for v in range(n) for i in range(3)])


@pytest.mark.parametrize("name", MESHES)
@pytest.mark.parametrize("nu", [0.3, 0.49])
def test_stiffness_matches_scikit_fem(name, nu):
    mesh = MESHES[name]()
    E = 1e5
    ours = mesh.stiffness(E, nu).toarray()
    basis = skfem_basis(mesh)
    ref = asm(linear_elasticity(*lame_parameters(E, nu)), basis).toarray()
    perm = node_major_permutation(basis, len(mesh.nodes))
    ref = ref[np.ix_(perm, perm)]
    err = np.abs(ours - ref).max() / np.abs(ref).max()
    print(f"{name} ν={nu}: {len(mesh.tets)} tets, relative error {err:.2e}")
    assert err <= 1e-9


@pytest.mark.parametrize("name", MESHES)
def test_static_displacements_match_scikit_fem(name):
    mesh = MESHES[name]()
    E, nu = 2e5, 0.45
    nodes = mesh.nodes
    # Fix the nodes on the lowest 20 % in z, push the rest with a smooth body-like load.
    z = nodes[:, 2]
    fixed = np.flatnonzero(z <= z.min() + 0.2 * (z.max() - z.min()))
    rng = np.random.default_rng(7)
    forces = rng.normal(0.0, 1e-2, nodes.shape)
    forces[fixed] = 0.0
    ours = mesh.solve_static(E, nu, fixed, forces)
    basis = skfem_basis(mesh)
    perm = node_major_permutation(basis, len(nodes))
    K = asm(linear_elasticity(*lame_parameters(E, nu)), basis)
    f = np.zeros(K.shape[0])
    f[perm] = forces.ravel()
    D = np.concatenate([basis.nodal_dofs[:, fixed].ravel()])
    u = solve(*condense(K, f, D=D))
    ref = u[perm].reshape(-1, 3)
    err = np.abs(ours - ref).max() / np.abs(ref).max()
    assert err <= 1e-9, err


def cantilever_compliance(spacing, nu, element=None, formulation=None):
    """Compliance fᵀu / |f| (m) of a 40 × 10 × 10 mm cantilever clamped at x = -20 mm under a
    uniform body force of 1 kN/m³ downwards: the work-conjugate mean deflection, which converges
    from below for conforming displacement elements."""
    mesh = TetMesh.box((0.04, 0.01, 0.01), spacing)
    nodes, tets = mesh.nodes, mesh.tets
    root = np.flatnonzero(np.isclose(nodes[:, 0], -0.02))
    E, q = 1e5, 1e3
    if formulation is not None:
        # Consistent P1 load: each node carries a quarter of each adjacent element's weight.
        p = nodes[tets]
        vol = np.abs(np.einsum("ij,ij->i", np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), p[:, 3] - p[:, 0])) / 6
        forces = np.zeros(nodes.shape)
        np.add.at(forces[:, 2], tets.ravel(), -np.repeat(vol / 4, 4) * q)
        u = mesh.solve_static(E, nu, root, forces, formulation=formulation)
        return float((forces * u).sum() / abs(forces.sum()))
    from skfem import LinearForm

    basis = skfem_basis(mesh, element)
    K = asm(linear_elasticity(*lame_parameters(E, nu)), basis)
    f = asm(LinearForm(lambda v, w: -q * v[2]), basis)
    u = solve(*condense(K, f, D=basis.nodal_dofs[:, root].ravel()))
    return float(f @ u / abs(f.sum()))


def test_p1_locks_at_nu_049_and_the_average_nodal_pressure_element_does_not():
    spacing = 0.0025
    results = {}
    for nu in (0.3, 0.49):
        reference = cantilever_compliance(spacing / 1.5, nu, ElementTetP2())
        p1 = cantilever_compliance(spacing, nu, formulation="p1")
        anp = cantilever_compliance(spacing, nu, formulation="anp")
        results[nu] = (p1 / reference, anp / reference)
        print(f"ν = {nu}: compliance P2 (h/1.5) {reference:.4e} m; P1 {p1 / reference:.3f}×, average nodal pressure {anp / reference:.3f}×")
    assert cantilever_compliance(spacing, 0.49, formulation="p1") == pytest.approx(cantilever_compliance(spacing, 0.49, ElementTetP1()), rel=1e-9)
    # P1 loses most of its compliance when ν goes from 0.3 to 0.49 (volumetric locking) …
    assert results[0.49][0] < 0.6 * results[0.3][0]
    # … the average-nodal-pressure element does not: it keeps what P1 has at ν = 0.3 (what is
    # left is the bending stiffness of any linear tetrahedron on four cells through the depth).
    assert results[0.49][1] > 0.95 * results[0.3][0]
