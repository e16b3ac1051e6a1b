"""Write a fracture's files: ``fracture.stl``, ``<patch>.stl``, ``aperture_<segment>.npz``,
``fracture.msh``, ``midsurface.msh`` / ``midsurface.vtu`` (optional), ``summary.json``.

Everything is computed before the first file is written, and every file is
written atomically, so a failure leaves no half-written file.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

from roughfrac.io.heightmap import write_surface
from roughfrac.io.stl import write_patch_stls, write_stl
from roughfrac.surface import Surface

__all__ = ["write_fracture"]


def _plain(value):
    """JSON-ready: numpy scalars and arrays to Python numbers and lists."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value


_OUTPUT_FILES = {"fracture.stl", "fracture.msh", "summary.json", "inlet.stl", "outlet_main.stl",
                 "outlet_branch_1.stl", "outlet_branch_2.stl", "wall_main.stl", "wall_branch.stl",
                 "aperture_main.npz", "aperture_branch.npz", "midsurface.msh", "midsurface.vtu"}


def write_fracture(fracture, folder, *, volume_mesh=None, midsurface=None, extra: dict | None = None) -> dict:
    """Write the fracture's files into ``folder`` (created if missing); return the summary.

    Parameters
    ----------
    fracture : roughfrac.solids.Fracture
    folder : path
    volume_mesh : roughfrac.io.gmsh.VolumeMesh, optional
        Written as ``fracture.msh`` when given.
    midsurface : roughfrac.midsurface.MidSurface, optional
        Written as ``midsurface.msh`` and ``midsurface.vtu`` when given.
    extra : dict, optional
        More entries for ``summary.json`` (how the volume mesh was made, ...).
    """
    folder = Path(folder)
    summary = fracture.summary()
    summary.update(extra or {})
    files = ["fracture.stl"] + [f"{p}.stl" for p in fracture.mesh.present_patches()]
    apertures = {"main": fracture.main_walls}
    if fracture.branch_walls is not None:
        apertures["branch"] = fracture.branch_walls
    files += [f"aperture_{name}.npz" for name in apertures]
    if volume_mesh is not None:
        files.append("fracture.msh")
        summary["n_cells"] = int(volume_mesh.n_cells)
        summary["mesh_volume"] = float(volume_mesh.volume())
    if midsurface is not None:
        files += ["midsurface.msh", "midsurface.vtu"]
        summary["midsurface"] = midsurface.summary()
    files.append("summary.json")
    summary["files"] = files
    text = json.dumps(_plain(summary), indent=2)
    # stage every file in a scratch folder beside the target, then move them in: a failure
    # part-way leaves the target folder as it was
    folder.parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=f".{folder.name}.", dir=folder.parent))
    try:
        write_stl(fracture.mesh, stage / "fracture.stl", name="fracture")
        write_patch_stls(fracture.mesh, stage)
        for name, walls in apertures.items():
            # the local aperture along y on the wall grid, as a Surface (its "y" is z)
            dx = float(walls.x[1] - walls.x[0])
            dz = float(walls.z[1] - walls.z[0])
            write_surface(Surface(walls.aperture, (dx, dz)), stage / f"aperture_{name}.npz")
        if volume_mesh is not None:
            from roughfrac.layered import LayeredMesh, write_layered_msh

            if isinstance(volume_mesh, LayeredMesh):
                write_layered_msh(volume_mesh, stage / "fracture.msh")
            else:
                from roughfrac.io.gmsh import write_msh

                write_msh(volume_mesh, stage / "fracture.msh")
        if midsurface is not None:
            from roughfrac.io.midsurface import write_midsurface_msh, write_midsurface_vtu

            write_midsurface_msh(midsurface, stage / "midsurface.msh")
            write_midsurface_vtu(midsurface, stage / "midsurface.vtu")
        (stage / "summary.json").write_text(text)
        folder.mkdir(exist_ok=True)
        # outputs of an earlier run into the same folder that this run does not make (a patch
        # STL of a branch that is gone, an old mesh) would be taken for this run's: remove them
        stale = [p for p in folder.iterdir() if p.name not in files and p.name in _OUTPUT_FILES]
        for name in files:
            os.replace(stage / name, folder / name)
        for p in stale:
            p.unlink()
    finally:
        shutil.rmtree(stage, ignore_errors=True)
    return summary
