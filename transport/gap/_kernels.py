"""numba kernels of the gap model: per-cell loops over the cell's faces (arrays and scalars only)."""

import numpy as np
from numba import njit


@njit(cache=True)
def cell_velocity(qf, face_r, cf_start, cf_face, inv_vol_per_b, normal):
    """Perot reconstruction ``ū_i = Σ_f (x_f - c_i) Q_f / (A α b)_i``, projected on the cell plane, (k, 3)."""
    k = cf_start.shape[0] - 1
    out = np.zeros((k, 3))
    for i in range(k):
        vx = 0.0
        vy = 0.0
        vz = 0.0
        for m in range(cf_start[i], cf_start[i + 1]):
            f = cf_face[m]
            q = qf[f]
            vx += face_r[f, 0] * q
            vy += face_r[f, 1] * q
            vz += face_r[f, 2] * q
        s = inv_vol_per_b[i]
        vx *= s
        vy *= s
        vz *= s
        dn = vx * normal[i, 0] + vy * normal[i, 1] + vz * normal[i, 2]
        out[i, 0] = vx - dn * normal[i, 0]
        out[i, 1] = vy - dn * normal[i, 1]
        out[i, 2] = vz - dn * normal[i, 2]
    return out


@njit(cache=True)
def advective_acceleration(qf, velocity, face_other, face_normal, face_flux_area, cf_start, cf_face, normal, vol,
                           factor):
    """``factor * Σ_inflow |Q| (ū_i - ū_up) / vol_i`` per cell (k, 3), and max ``factor Σ_inflow |Q| / vol``.

    The upwind velocity of an inflow face is the neighbour's (interior faces) projected on the
    cell plane, else the face-normal velocity ``Q / (α b l) n`` (junction, inlet, outlet backflow).
    """
    k = cf_start.shape[0] - 1
    acc = np.zeros((k, 3))
    rate_max = 0.0
    for i in range(k):
        ax = 0.0
        ay = 0.0
        az = 0.0
        rate = 0.0
        nx, ny, nz = normal[i, 0], normal[i, 1], normal[i, 2]
        for m in range(cf_start[i], cf_start[i + 1]):
            f = cf_face[m]
            q = qf[f]
            if q >= 0.0:
                continue
            j = face_other[f]
            if j >= 0:
                ux, uy, uz = velocity[j, 0], velocity[j, 1], velocity[j, 2]
            else:
                un = q / face_flux_area[f]
                ux, uy, uz = un * face_normal[f, 0], un * face_normal[f, 1], un * face_normal[f, 2]
            dn = ux * nx + uy * ny + uz * nz
            ux -= dn * nx
            uy -= dn * ny
            uz -= dn * nz
            ax += -q * (velocity[i, 0] - ux)
            ay += -q * (velocity[i, 1] - uy)
            az += -q * (velocity[i, 2] - uz)
            rate += -q
        s = factor / vol[i]
        acc[i, 0] = ax * s
        acc[i, 1] = ay * s
        acc[i, 2] = az * s
        if rate * s > rate_max:
            rate_max = rate * s
    return acc, rate_max


@njit(cache=True)
def link_component(cell_vec, link_a, link_b_cell, weight_a, link_n):
    """``n_k · (w_a v_a + (1 - w_a) v_b)`` for every link, from a (k, 3) cell field."""
    n = link_a.shape[0]
    out = np.empty(n)
    for t in range(n):
        a = link_a[t]
        b = link_b_cell[t]
        w = weight_a[t]
        s = 0.0
        for c in range(3):
            s += link_n[t, c] * (w * cell_vec[a, c] + (1.0 - w) * cell_vec[b, c])
        out[t] = s
    return out
