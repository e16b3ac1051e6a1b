"""Fluid: volume-averaged incompressible laminar flow on a face-based finite-volume mesh.

- :mod:`.mesh`: :class:`FVMesh` from gmsh ``.msh`` (meshio) or arrays, any cell type; quality report.
- :mod:`.blocks`: structured hexahedral slots and junctions built in memory.
- :mod:`.boundary`: velocity / pressure inlets, pressure outlets, no-slip walls, symmetry planes.
- :mod:`.solver`: :class:`FluidSolver` (SIMPLEC steady, PISO transient, Rhie–Chow, AMG-CG pressure).
- :mod:`.sampling`: locate points in cells, sample velocity, pressure gradient, vorticity.
- :mod:`.output`: VTK ``.vtu`` cell fields.
- :mod:`.turbulence`: k–epsilon (standard, RNG) with wall functions, driven beside the solver.
"""

from .blocks import hex_grid_mesh, junction_mesh, slot_mesh
from .boundary import BoundaryConditions
from .mesh import FVMesh, MeshQuality, patch_kind, read_fv_mesh
from .output import write_fluid_vtu
from .solver import FluidSolver, SteadyResult, StepInfo
from .turbulence import RNG, STANDARD, KEpsilon, KEpsilonConstants

__all__ = [
    "FVMesh", "MeshQuality", "read_fv_mesh", "patch_kind",
    "hex_grid_mesh", "slot_mesh", "junction_mesh",
    "BoundaryConditions", "FluidSolver", "SteadyResult", "StepInfo", "write_fluid_vtu",
    "KEpsilon", "KEpsilonConstants", "STANDARD", "RNG",
]
