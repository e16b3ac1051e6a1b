"""Gap-averaged (thin-fracture) flow on the fracture mid-surfaces, beside the 3-D solver.

The fluid lives on the mid-surfaces of the main and branch fractures with the
local aperture as cell data (``roughfrac fracture --midsurface`` writes such a
mesh); the velocity profile across the gap is the laminar parabola, so the wall
friction is the local cubic law by construction. See docs/gap_model.md.

    from transport.gap import read_gap_mesh, GapFlow, Velocity, Pressure
    flow = GapFlow(read_gap_mesh("frac/midsurface.msh"), mu=1e-3, rho=1000.0,
                   bc={"inlet": Velocity(0.3), "outlet_main": Pressure(0.0), ...})
    flow.solve_steady(); flow.flow_rates(); flow.write_vtu("gap.vtu")
"""

from .flow import CLOSURES, GapFlow, Pressure, StepInfo, Velocity
from .laws import (
    PROFILE_FACTOR,
    brinkman_friction_factor,
    brinkman_lambda,
    brinkman_shear,
    brinkman_velocity,
    brinkman_vorticity,
    cubic_law_flow_rate,
    development_length,
    friction_coefficient,
    parabolic_velocity,
    parabolic_vorticity,
    transmissivity,
    wall_shear_stress,
)
from .mesh import LINE_GROUPS, GapMesh, read_gap_mesh, slot_mesh
from .vtu import write_gap_vtu

__all__ = [
    "GapMesh",
    "read_gap_mesh",
    "slot_mesh",
    "LINE_GROUPS",
    "GapFlow",
    "CLOSURES",
    "Velocity",
    "Pressure",
    "StepInfo",
    "write_gap_vtu",
    "PROFILE_FACTOR",
    "transmissivity",
    "friction_coefficient",
    "wall_shear_stress",
    "parabolic_velocity",
    "parabolic_vorticity",
    "cubic_law_flow_rate",
    "development_length",
    "brinkman_lambda",
    "brinkman_friction_factor",
    "brinkman_velocity",
    "brinkman_shear",
    "brinkman_vorticity",
]
