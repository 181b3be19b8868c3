"""Linear tetrahedral finite elements for soft pads (metres, newtons, pascals).

``TetMesh`` wraps the native mesh and adds the SciPy view of the stiffness matrix.
"""

from __future__ import annotations

from os import PathLike
from typing import Literal, Union

import numpy as np
import numpy.typing as npt

from prehensa._native import TetMesh as _NativeTetMesh

Formulation = Literal["p1", "anp"]


class TetMesh:
    """A checked tetrahedral mesh: positively oriented elements, manifold boundary."""

    def __init__(self, native: _NativeTetMesh) -> None:
        self._native = native

    @staticmethod
    def sphere(radius: float, resolution: int) -> "TetMesh":
        """A ball of ``radius`` (m) with ``resolution`` cells across its diameter."""
        return TetMesh(_NativeTetMesh.sphere(radius, resolution))

    @staticmethod
    def capsule_shell(inner: float, outer: float, length: float, resolution: int = 2) -> "TetMesh":
        """A closed capsule shell (a tube with hemispherical caps) around the segment from
        x = -length/2 to length/2, between radii ``inner`` and ``outer`` (m), ``resolution`` cells
        through the thickness."""
        return TetMesh(_NativeTetMesh.capsule_shell(inner, outer, length, resolution))

    @staticmethod
    def sphere_delaunay(radius: float, surface: int, interior: int, seed: int = 0) -> "TetMesh":
        """An unstructured (Delaunay) ball: ``surface`` nodes on the sphere (its skin has
        2·surface − 4 triangles; 102 with 78 interior: the thesis's 180-node, 200-triangle
        sphere), ``interior`` nodes scattered inside by ``seed``."""
        return TetMesh(_NativeTetMesh.sphere_delaunay(radius, surface, interior, seed))

    @staticmethod
    def box_delaunay(size_xyz: tuple[float, float, float], interior: int, seed: int = 0) -> "TetMesh":
        """An unstructured (Delaunay) block, base at z = 0: its 8 corners and ``interior`` nodes
        scattered inside by ``seed``."""
        return TetMesh(_NativeTetMesh.box_delaunay(size_xyz, interior, seed))

    @staticmethod
    def ellipsoid(semi_axes: tuple[float, float, float], resolution: int) -> "TetMesh":
        """An ellipsoid of semi-axes (m) with ``resolution`` cells across."""
        return TetMesh(_NativeTetMesh.ellipsoid(tuple(semi_axes), resolution))

    @staticmethod
    def box(size_xyz: tuple[float, float, float], spacing: float) -> "TetMesh":
        """A box (m), base at z = 0, top at z = size_z, centred in x and y."""
        return TetMesh(_NativeTetMesh.box(tuple(size_xyz), spacing))

    @staticmethod
    def cylindrical_shell(inner: float, outer: float, length: float, span: float = np.pi, resolution: int = 2) -> "TetMesh":
        """A shell along x between two radii (m) over ``span`` radians around -z."""
        return TetMesh(_NativeTetMesh.cylindrical_shell(inner, outer, length, span, resolution))

    @staticmethod
    def load(path: Union[str, PathLike[str]]) -> "TetMesh":
        """Reads MEDIT ``.mesh`` or Gmsh 4 ``.msh``; raises ValueError naming the problem."""
        return TetMesh(_NativeTetMesh.load(path))

    @staticmethod
    def from_arrays(nodes: npt.ArrayLike, tets: npt.ArrayLike) -> "TetMesh":
        """A mesh from (n, 3) nodes and (m, 4) tetrahedra; inverted or bad elements raise ValueError."""
        return TetMesh(_NativeTetMesh.from_arrays(nodes, tets))

    @property
    def nodes(self) -> npt.NDArray[np.float64]:
        """(n, 3) node positions, m."""
        return self._native.nodes

    @property
    def tets(self) -> npt.NDArray[np.int64]:
        """(m, 4) tetrahedra."""
        return self._native.tets

    @property
    def volume(self) -> float:
        """Volume, m³."""
        return self._native.volume

    def boundary_faces(self) -> npt.NDArray[np.int64]:
        """(f, 3) outward-oriented boundary triangles."""
        return self._native.boundary_faces()

    def quality(self) -> dict[str, float]:
        """min/max dihedral angle (degrees) and min/mean radius ratio."""
        return self._native.quality()

    def stiffness(self, E: float, nu: float, formulation: Formulation = "p1"):
        """Global stiffness, scipy.sparse CSR (3n × 3n, node-major x, y, z)."""
        from scipy.sparse import csc_matrix

        indptr, indices, data = self._native.stiffness_csc(E, nu, formulation)
        n = 3 * len(self.nodes)
        return csc_matrix((data, indices, indptr), shape=(n, n)).tocsr()

    def solve_static(self, E: float, nu: float, fixed_nodes: npt.ArrayLike, forces: npt.ArrayLike,
                     formulation: Formulation = "p1") -> npt.NDArray[np.float64]:
        """(n, 3) displacements under (n, 3) nodal forces (N) with ``fixed_nodes`` held at zero."""
        return self._native.solve_static(E, nu, fixed_nodes, forces, formulation)

    def surface_compliance(self, E: float, nu: float, fixed_nodes: npt.ArrayLike,
                           formulation: Formulation = "p1") -> tuple[npt.NDArray[np.int64], npt.NDArray[np.float64]]:
        """(free boundary nodes, 3m × 3m compliance in m/N): u_surface = C f_surface."""
        return self._native.surface_compliance(E, nu, fixed_nodes, formulation)

    def to_medit(self) -> str:
        """The mesh as MEDIT ``.mesh`` text."""
        return self._native.to_medit()

    def __repr__(self) -> str:
        return f"TetMesh({len(self.nodes)} nodes, {len(self.tets)} tetrahedra)"
