"""Compiled DEM kernels: pair and wall forces, integration, state checks (the lists: ``_list_kernels.py``).

Only arrays and scalars here (STYLE.md, principle 2). Layout and races
(principle 3): the pair pass runs over the rows of the half list; row i sums its
pairs' force and torque on i into ``force[i]`` (one writer) and writes each pair's
force and torque on j to the pair's own row of ``jrow``, laid out by j (one writer
per row); the gather pass over grains adds grain p's rows of ``jrow`` (contiguous),
walls and gravity, and integrates. Contact laws: ``contact.py``
(LIGGGHTS 3.8 formulas).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba import njit, prange

from .contact import (
    ROLL_CDT,
    ROLL_EPSD2,
    ROLL_OFF,
    pair_contact,
    plane_contact,
)

# OpenMP is preferred over TBB (transport/__init__.py sets the priority before any parallel call).



# ------------------------------------------------------------------ geometry and checks


@njit(cache=True, inline="always")
def min_image(d, length):
    """The periodic image of a separation ``d`` on an axis of period ``length`` (0: not periodic)."""
    if length > 0.0:
        return d - length * math.floor(d / length + 0.5)
    return d


@njit(cache=True, parallel=True)
def worst_pair_overlap(pos, radius, start, nbr, period):
    """The listed pair with the largest overlap over the smaller diameter,
    ``(r_i + r_j - |x_i - x_j|) / (2 min(r_i, r_j))``: (pair index (-1: no pairs), row grain, overlap)."""
    n = start.size - 1
    best = np.full(n, -np.inf)
    best_k = np.full(n, -1, np.int64)
    for i in prange(n):
        for k in range(start[i], start[i + 1]):
            j = nbr[k]
            dx = min_image(pos[i, 0] - pos[j, 0], period[0])
            dy = min_image(pos[i, 1] - pos[j, 1], period[1])
            dz = min_image(pos[i, 2] - pos[j, 2], period[2])
            ov = (radius[i] + radius[j] - math.sqrt(dx * dx + dy * dy + dz * dz)) / (2.0 * min(radius[i], radius[j]))
            if ov > best[i]:
                best[i] = ov
                best_k[i] = k
    k_max, i_max, ov_max = -1, -1, -np.inf
    for i in range(n):  # the first pair of the largest overlap, in list order
        if best_k[i] >= 0 and best[i] > ov_max:
            k_max, i_max, ov_max = best_k[i], i, best[i]
    return k_max, i_max, ov_max


@njit(cache=True, parallel=True)
def worst_wall_depth(pos, radius, wall_p, wall_n):
    """The deepest sphere-wall overlap over the diameter, ``(r - d) / (2 r)`` with ``d`` the signed
    distance of the centre from the plane: (grain, wall, depth, d) of the first largest one."""
    n = pos.shape[0]
    n_walls = wall_p.shape[0]
    best = np.full(n, -np.inf)
    best_w = np.zeros(n, np.int64)
    best_d = np.zeros(n)
    for i in prange(n):
        for w in range(n_walls):
            d = ((pos[i, 0] - wall_p[w, 0]) * wall_n[w, 0] + (pos[i, 1] - wall_p[w, 1]) * wall_n[w, 1]
                 + (pos[i, 2] - wall_p[w, 2]) * wall_n[w, 2])
            depth = (radius[i] - d) / (2.0 * radius[i])
            if depth > best[i]:
                best[i] = depth
                best_w[i] = w
                best_d[i] = d
    i_max = 0
    for i in range(1, n):
        if best[i] > best[i_max]:
            i_max = i
    return i_max, best_w[i_max], best[i_max], best_d[i_max]


@njit(cache=True, parallel=True)
def kick(vel, omega, force, torque, mass, inertia, body, dt, half):
    """``v += half dt F/m``, ``w += half dt T/I`` from the stored force and torque (free spheres only)."""
    for i in prange(vel.shape[0]):
        if body[i] >= 0:
            continue
        for c in range(3):
            vel[i, c] += half * dt * force[i, c] / mass[i]
            omega[i, c] += half * dt * torque[i, c] / inertia[i]


# ---------------------------------------------------------------------- forces


_U = np.uint64
"""Index type of the hot loops (see ``pair_forces``)."""

LAW_BLOCK = 128
"""Touching pairs whose contact law is evaluated together: their inputs are copied into one
buffer, field after field (``_F_*`` below, ``_STRIDE`` doubles apart), and ``_pair_block`` maps
the law over them in one loop that the compiler vectorises (its selects become masks)."""

_STRIDE = LAW_BLOCK + 8
"""Doubles from one field of a staged block to the next: not a multiple of 4 kB in bytes, so that
the fields do not fall on the same cache sets (4k aliasing of the stores and loads)."""

ROW_BLOCK = 512
"""List rows (grains) a parallel iteration of ``pair_forces`` takes (it owns their force sums)."""

TOUCH_WORK = 5
"""What a touching pair costs the pair pass, in listed pairs (the law and its staging: about 25 ns
against 5 ns to test a listed pair, one thread, the settled slot-settle bed)."""

WALL_WORK = 2
"""What a planar-wall contact costs the gather, in grains (about 38 ns against 18 ns a grain)."""


@njit(cache=True)
def balanced_parts(work, n_parts):
    """Cut blocks ``0..work.size`` into ``n_parts`` runs of consecutive blocks of about equal total
    ``work``: run p is ``parts[p]:parts[p + 1]`` ((n_parts + 1,) int64). Each thread of a parallel
    pass takes one run, so the bottom of a bed (many contacts) and its top (few) are shared by
    work, not by rows; what a pass computes does not depend on the cut (each block writes only its
    own rows and its own entry of the per-block sums)."""
    n = work.size
    total = 0
    for b in range(n):
        total += work[b]
    parts = np.empty(n_parts + 1, np.int64)
    parts[0] = 0
    p = 1
    acc = 0
    for b in range(n):
        half = work[b] // 2  # (block b starts run p once its middle passes p shares of the work)
        while p < n_parts and (acc + half) * n_parts >= p * total:
            parts[p] = b
            p += 1
        acc += work[b]
    while p <= n_parts:
        parts[p] = n
        p += 1
    return parts

# fields of a staged block: separation, radii, masses, relative velocity, both spins, springs in;
# springs, force on i, torques on i and j out
(_F_DX, _F_DY, _F_DZ, _F_RI, _F_RJ, _F_MI, _F_MJ, _F_VX, _F_VY, _F_VZ, _F_WIX, _F_WIY, _F_WIZ, _F_WJX, _F_WJY,
 _F_WJZ, _F_SX, _F_SY, _F_SZ, _F_MX, _F_MY, _F_MZ, _F_FX, _F_FY, _F_FZ, _F_TIX, _F_TIY, _F_TIZ, _F_TJX, _F_TJY,
 _F_TJZ) = range(31)
N_FIELDS = 31


def pair_scratch_size() -> int:
    """Doubles of scratch one thread of ``pair_forces`` needs (one staged block)."""
    return N_FIELDS * _STRIDE


@njit(cache=True, error_model="numpy")
def _pair_block(m, S, y_star, g_star, beta, mu, mu_r, roll_model, k_coh, dt):
    """``pair_contact`` over the first ``m`` contacts staged in ``S`` (fields ``_STRIDE`` apart),
    results written back into ``S``. One buffer with fields at constant offsets: the compiler sees
    that the fields do not overlap and vectorises the loop. (``error_model="numpy"``: no
    division raises here, so the selects of the laws need no branches.)

    The loop is compiled once per rolling model without cohesion, the model a constant in each
    copy: a vectorised loop evaluates both sides of every select, so a model read from a
    variable would pay for the square roots and divisions of the models not in use."""
    if k_coh > 0.0:
        _pair_loop(m, S, y_star, g_star, beta, mu, mu_r, roll_model, k_coh, dt)
    elif roll_model == ROLL_CDT:
        _pair_loop(m, S, y_star, g_star, beta, mu, mu_r, ROLL_CDT, 0.0, dt)
    elif roll_model == ROLL_EPSD2:
        _pair_loop(m, S, y_star, g_star, beta, mu, mu_r, ROLL_EPSD2, 0.0, dt)
    else:
        _pair_loop(m, S, y_star, g_star, beta, mu, mu_r, ROLL_OFF, 0.0, dt)


@njit(cache=True, error_model="numpy", inline="always")
def _pair_loop(m, S, y_star, g_star, beta, mu, mu_r, roll_model, k_coh, dt):
    """The loop of ``_pair_block`` (inlined there with the model and cohesion as constants)."""
    B = _STRIDE
    for a in range(m):
        (fx, fy, fz, tix, tiy, tiz, tjx, tjy, tjz, sx, sy, sz, mx, my, mz) = pair_contact(
            S[_F_DX * B + a], S[_F_DY * B + a], S[_F_DZ * B + a], S[_F_RI * B + a], S[_F_RJ * B + a],
            S[_F_MI * B + a], S[_F_MJ * B + a], S[_F_VX * B + a], S[_F_VY * B + a], S[_F_VZ * B + a],
            S[_F_WIX * B + a], S[_F_WIY * B + a], S[_F_WIZ * B + a], S[_F_WJX * B + a], S[_F_WJY * B + a],
            S[_F_WJZ * B + a], S[_F_SX * B + a], S[_F_SY * B + a], S[_F_SZ * B + a], S[_F_MX * B + a],
            S[_F_MY * B + a], S[_F_MZ * B + a], y_star, g_star, beta, mu, mu_r, roll_model, k_coh, dt)
        S[_F_FX * B + a] = fx
        S[_F_FY * B + a] = fy
        S[_F_FZ * B + a] = fz
        S[_F_TIX * B + a] = tix
        S[_F_TIY * B + a] = tiy
        S[_F_TIZ * B + a] = tiz
        S[_F_TJX * B + a] = tjx
        S[_F_TJY * B + a] = tjy
        S[_F_TJZ * B + a] = tjz
        S[_F_SX * B + a] = sx
        S[_F_SY * B + a] = sy
        S[_F_SZ * B + a] = sz
        if roll_model == ROLL_EPSD2:  # (a constant here: the only model with a rolling spring)
            S[_F_MX * B + a] = mx
            S[_F_MY * B + a] = my
            S[_F_MZ * B + a] = mz


@njit(cache=True, inline="always")
def _stage_pair(S, a, i, j, dx, dy, dz, vel, omega, radius, mass, hist, k):
    """Copy pair k = (i, j) into slot ``a`` of the block ``S``."""
    B = _STRIDE
    S[_F_DX * B + a] = dx
    S[_F_DY * B + a] = dy
    S[_F_DZ * B + a] = dz
    S[_F_RI * B + a] = radius[i]
    S[_F_RJ * B + a] = radius[j]
    S[_F_MI * B + a] = mass[i]
    S[_F_MJ * B + a] = mass[j]
    S[_F_VX * B + a] = vel[i, 0] - vel[j, 0]
    S[_F_VY * B + a] = vel[i, 1] - vel[j, 1]
    S[_F_VZ * B + a] = vel[i, 2] - vel[j, 2]
    S[_F_WIX * B + a] = omega[i, 0]
    S[_F_WIY * B + a] = omega[i, 1]
    S[_F_WIZ * B + a] = omega[i, 2]
    S[_F_WJX * B + a] = omega[j, 0]
    S[_F_WJY * B + a] = omega[j, 1]
    S[_F_WJZ * B + a] = omega[j, 2]
    S[_F_SX * B + a] = hist[k, 0]
    S[_F_SY * B + a] = hist[k, 1]
    S[_F_SZ * B + a] = hist[k, 2]
    if hist.shape[1] == 6:  # (a rolling spring: epsd2; without one the law neither reads nor writes it)
        S[_F_MX * B + a] = hist[k, 3]
        S[_F_MY * B + a] = hist[k, 4]
        S[_F_MZ * B + a] = hist[k, 5]


@njit(cache=True, inline="always")
def _flush_block(m, S, slot, a0, hist, rpos, force, torque, jrow, y_star, g_star, beta, mu, mu_r, roll_model,
                 k_coh, dt):
    """Evaluate the ``m`` staged contacts and hand out the results: springs to ``hist[k]``, the
    force and torque on i added to ``force[i]``, ``torque[i]`` in staging order (= list order),
    the force and torque on j to ``jrow[rpos[k]]``. ``slot[0, a0 + a]``, ``slot[1, a0 + a]``: i and k
of slot a (unsigned indices, as in ``pair_forces``).

    The slots of one grain i are consecutive: its sums are carried in registers over them (the
    same additions in the same order as adding into ``force[i]`` each time, without waiting on
    the store of the last one)."""
    _pair_block(m, S, y_star, g_star, beta, mu, mu_r, roll_model, k_coh, dt)
    B = _STRIDE
    rolling = hist.shape[1] == 6
    i_run = slot[0, a0]
    fx_i, fy_i, fz_i = force[i_run, 0], force[i_run, 1], force[i_run, 2]
    tx_i, ty_i, tz_i = torque[i_run, 0], torque[i_run, 1], torque[i_run, 2]
    for a in range(m):
        i = slot[0, a0 + _U(a)]
        k = slot[1, a0 + _U(a)]
        if i != i_run:  # the next grain's run: store the sums of the last one
            force[i_run, 0], force[i_run, 1], force[i_run, 2] = fx_i, fy_i, fz_i
            torque[i_run, 0], torque[i_run, 1], torque[i_run, 2] = tx_i, ty_i, tz_i
            i_run = i
            fx_i, fy_i, fz_i = force[i, 0], force[i, 1], force[i, 2]
            tx_i, ty_i, tz_i = torque[i, 0], torque[i, 1], torque[i, 2]
        hist[k, 0] = S[_F_SX * B + a]
        hist[k, 1] = S[_F_SY * B + a]
        hist[k, 2] = S[_F_SZ * B + a]
        if rolling:
            hist[k, 3] = S[_F_MX * B + a]
            hist[k, 4] = S[_F_MY * B + a]
            hist[k, 5] = S[_F_MZ * B + a]
        fx = S[_F_FX * B + a]
        fy = S[_F_FY * B + a]
        fz = S[_F_FZ * B + a]
        fx_i += fx
        fy_i += fy
        fz_i += fz
        tx_i += S[_F_TIX * B + a]
        ty_i += S[_F_TIY * B + a]
        tz_i += S[_F_TIZ * B + a]
        q = rpos[k]
        jrow[q, 0] = -fx
        jrow[q, 1] = -fy
        jrow[q, 2] = -fz
        jrow[q, 3] = S[_F_TJX * B + a]
        jrow[q, 4] = S[_F_TJY * B + a]
        jrow[q, 5] = S[_F_TJZ * B + a]
    force[i_run, 0], force[i_run, 1], force[i_run, 2] = fx_i, fy_i, fz_i
    torque[i_run, 0], torque[i_run, 1], torque[i_run, 2] = tx_i, ty_i, tz_i


@njit(cache=True, inline="always")
def _set_touch(k, t, touch, hist, jrow, jtouch, rpos):
    """Pair k touches (``t`` 1) or not (0) in this pass: where that changed, ``touch[k]`` and
    ``jtouch[rpos[k]]`` follow, and a pair that separated forgets its history and clears j's row."""
    if touch[k] != t:  # (rare: a pair keeps its state over most steps)
        if t == _U(0):  # separated this step: forget the history and clear j's row (once)
            for c in range(hist.shape[1]):
                hist[k, c] = 0.0
            for c in range(6):
                jrow[rpos[k], c] = 0.0
        touch[k] = t
        jtouch[rpos[k]] = t


@njit(cache=True, parallel=True)
def pair_forces(pos, vel, omega, radius, mass, start, nbr, rpos, hist, touch, ilist, icount, iblock, relist, inner_skin,
                fadd, tadd, force, torque, jrow, jtouch, slot, scratch, block_touch, n_parts, y_star, g_star, beta, mu,
                mu_r, roll_model, k_coh, period, dt):
    """Forces of every listed pair (``pair_contact``): summed into grain i's ``force``/``torque``,
    and written for grain j to the pair's row of ``jrow`` (laid out in the order the gather reads it).

    Row i of the half list is one writer: ``force[i]``, ``torque[i]`` receive ``fadd[i]``,
    ``tadd[i]`` (external and mesh-wall forces; empty arrays: none) plus the force and
    torque of its pairs in list order; pair k writes ``jrow[rpos[k]]`` = (force on j, torque on
    j) (n_pairs, 6) [N], [N m], the rows of grain j being ``rstart[j]:rstart[j + 1]`` (see
    ``gather_and_kick``). Rows of pairs that do not touch are zero (zeroed once, when the pair
    separates), so the gather sums them without a test; ``jtouch`` (n_pairs,) uint8 is ``touch`` in
    the order of the rows (``jtouch[rpos[k]] = touch[k]``; the gather skips the grains none of whose
    rows touch). A parallel iteration takes
    ``ROW_BLOCK`` rows; their touching pairs are evaluated ``LAW_BLOCK`` at a time.

    The inner list (a two-level Verlet list): with ``relist`` the pass tests every listed pair and
    keeps, in list order, those within ``r_i + r_j + inner_skin`` [m] (so every touching one) as the
    inner list: pair indices in ``ilist`` (p,) int32, those of the block of rows from ``i0`` at
    ``ilist[start[i0]:start[i0] + iblock[b]]`` (``iblock`` (blocks,) int64), ``icount[i]`` (n,) int32
    of them in row i. Without ``relist`` it tests only those. Same bits as testing all: a pair left
    out was at least ``inner_skin`` apart and has ``touch`` 0 after the relisting pass; while no
    grain has moved more than ``inner_skin / 2`` from where it was then (the caller relists before
    that: ``drift``), it cannot touch, so this pass would neither add its force nor change its state.
    Scratch (nothing is allocated inside the parallel loop: page faults there serialise the
    threads): ``slot`` (2, n_pairs) int32, ``scratch`` (threads, ``pair_scratch_size()``) float64,
    one row per thread (``numba.get_thread_id()``; what a row holds never outlives an iteration).

    ``hist[k] = (shear xyz, rolling torque xyz)`` is updated in place and zeroed
    when the pair separates (3 columns, shear only, where the rolling model keeps no
    history: cdt, off); ``touch[k]`` says whether pair k touches. ``k_coh`` [J/m³] adds SJKR
    cohesion (0: off); ``period`` [m] (3,) gives the minimum image on periodic axes
    (0: not periodic). Returns the number of touching pairs.
    """
    n = pos.shape[0]
    has_add = fadd.shape[0] > 0
    lx, ly, lz = period[0], period[1], period[2]
    # unsigned views of the index arrays: numba adds a wrap-around test for a negative value to
    # every array index of a signed type (the start and the ends of a row are not known >= 0)
    start_u = start.view(np.uint64)
    nbr_u = nbr.view(np.uint32)
    rpos_u = rpos.view(np.uint32)
    slot_u = slot.view(np.uint32)
    ilist_u = ilist.view(np.uint32)
    icount_u = icount.view(np.uint32)
    n_blocks = (n + ROW_BLOCK - 1) // ROW_BLOCK
    # (no np.zeros, nor .sum(): each would be a parallel region more)
    touching = block_touch if block_touch.size == n_blocks else np.empty(n_blocks, np.int64)
    work = np.empty(n_blocks, np.int64)
    for b in range(n_blocks):
        work[b] = start[min(n, b * ROW_BLOCK + ROW_BLOCK)] - start[b * ROW_BLOCK] if relist else iblock[b]
        if block_touch.size == n_blocks:
            work[b] += TOUCH_WORK * block_touch[b]
    parts = balanced_parts(work, n_parts)
    for p in prange(n_parts):
        for b in range(parts[p], parts[p + 1]):
            i0 = _U(b * ROW_BLOCK)
            i1 = _U(min(n, b * ROW_BLOCK + ROW_BLOCK))
            # 1. which listed pairs touch: those are compacted into the block's part of slot
            s0 = start_u[i0]
            m = _U(0)
            q = s0  # (the block's inner pairs are ilist[s0:s0 + iblock[b]], row after row)
            for i in range(i0, i1):
                for c in range(3):
                    force[i, c] = fadd[i, c] if has_add else 0.0
                    torque[i, c] = tadd[i, c] if has_add else 0.0
                xi, yi, zi, ri = pos[i, 0], pos[i, 1], pos[i, 2], radius[i]
                if relist:  # every listed pair of the row; the near ones listed again
                    c_in = _U(0)
                    for k in range(start_u[i], start_u[i + _U(1)]):
                        j = nbr_u[k]
                        dx = min_image(xi - pos[j, 0], lx)
                        dy = min_image(yi - pos[j, 1], ly)
                        dz = min_image(zi - pos[j, 2], lz)
                        d2 = dx * dx + dy * dy + dz * dz
                        rsum = ri + radius[j]
                        cut = rsum + inner_skin
                        t = _U(1) if d2 < rsum * rsum else _U(0)
                        ilist_u[q + c_in] = k
                        c_in += _U(1) if d2 < cut * cut else _U(0)
                        slot_u[0, s0 + m] = i
                        slot_u[1, s0 + m] = k
                        m += t
                        _set_touch(k, t, touch, hist, jrow, jtouch, rpos_u)
                    icount_u[i] = c_in
                    q += c_in
                else:  # the inner pairs of the row
                    q1 = q + icount_u[i]
                    for e in range(q, q1):
                        k = ilist_u[e]
                        j = nbr_u[k]
                        dx = min_image(xi - pos[j, 0], lx)
                        dy = min_image(yi - pos[j, 1], ly)
                        dz = min_image(zi - pos[j, 2], lz)
                        rsum = ri + radius[j]
                        t = _U(1) if dx * dx + dy * dy + dz * dz < rsum * rsum else _U(0)
                        slot_u[0, s0 + m] = i
                        slot_u[1, s0 + m] = k
                        m += t  # (no branch on t: which neighbours touch is unpredictable in a dense bed)
                        _set_touch(k, t, touch, hist, jrow, jtouch, rpos_u)
                    q = q1
            if relist:
                iblock[b] = np.int64(q - s0)
            touching[b] = m
            # 2. the touching pairs, LAW_BLOCK at a time: staged, evaluated, handed out
            S = scratch[numba.get_thread_id()]
            for a0 in range(s0, s0 + m, _U(LAW_BLOCK)):
                mb = np.int64(min(_U(LAW_BLOCK), s0 + m - a0))
                for a in range(mb):
                    i = slot_u[0, a0 + _U(a)]
                    k = slot_u[1, a0 + _U(a)]
                    j = nbr_u[k]
                    _stage_pair(S, a, i, j, min_image(pos[i, 0] - pos[j, 0], lx),
                                min_image(pos[i, 1] - pos[j, 1], ly), min_image(pos[i, 2] - pos[j, 2], lz), vel,
                                omega, radius, mass, hist, k)
                _flush_block(mb, S, slot_u, a0, hist, rpos_u, force, torque, jrow, y_star, g_star, beta, mu, mu_r,
                             roll_model, k_coh, dt)
    total = 0
    for b in range(n_blocks):
        total += touching[b]
    return total


@njit(cache=True, inline="always")
def sphere_plane_contact(i, nx_, ny_, nz_, delta, d, ux, uy, uz, omega, radius, mass, h, k,
                         y_star, g_star, beta, mu, mu_r, roll_model, k_coh, dt):
    """Hertz–Mindlin contact of sphere i with a plane (a mesh face, edge or vertex; ``plane_contact``):
    unit normal ``n`` towards the sphere, overlap ``delta``, centre distance ``d``, sphere velocity
    relative to the wall ``u``; history in ``h[k]`` (shear xyz, then the rolling spring xyz, read and
    written only by epsd2). Returns (F xyz, T xyz) on the sphere."""
    rolling = roll_model == ROLL_EPSD2
    fx, fy, fz, tx, ty, tz, sx, sy, sz, mx, my, mz = plane_contact(
        nx_, ny_, nz_, delta, d, radius[i], mass[i], ux, uy, uz, omega[i, 0], omega[i, 1], omega[i, 2],
        h[k, 0], h[k, 1], h[k, 2], h[k, 3] if rolling else 0.0, h[k, 4] if rolling else 0.0,
        h[k, 5] if rolling else 0.0, y_star, g_star, beta, mu, mu_r, roll_model, k_coh, dt)
    h[k, 0] = sx
    h[k, 1] = sy
    h[k, 2] = sz
    if rolling:
        h[k, 3] = mx
        h[k, 4] = my
        h[k, 5] = mz
    return fx, fy, fz, tx, ty, tz


# fields of a staged block of planar-wall contacts (in the pair block's scratch): normal, overlap,
# centre distance, radius, mass, velocity relative to the wall, spin, springs in (and out); force
# and torque out
(_W_NX, _W_NY, _W_NZ, _W_DELTA, _W_D, _W_R, _W_M, _W_UX, _W_UY, _W_UZ, _W_WX, _W_WY, _W_WZ, _W_SX, _W_SY, _W_SZ,
 _W_MX, _W_MY, _W_MZ, _W_FX, _W_FY, _W_FZ, _W_TX, _W_TY, _W_TZ) = range(25)

GATHER_BLOCK = 256
"""Grains a parallel iteration of ``gather_and_kick`` takes (their planar-wall contacts are
evaluated ``LAW_BLOCK`` at a time)."""


@njit(cache=True, error_model="numpy")
def _wall_block(m, S, y_star, g_star, beta, mu, mu_r, roll_model, k_coh, dt):
    """``plane_contact`` over the first ``m`` wall contacts staged in ``S`` (as ``_pair_block``,
    one compiled loop per rolling model without cohesion)."""
    if k_coh > 0.0:
        _wall_loop(m, S, y_star, g_star, beta, mu, mu_r, roll_model, k_coh, dt)
    elif roll_model == ROLL_CDT:
        _wall_loop(m, S, y_star, g_star, beta, mu, mu_r, ROLL_CDT, 0.0, dt)
    elif roll_model == ROLL_EPSD2:
        _wall_loop(m, S, y_star, g_star, beta, mu, mu_r, ROLL_EPSD2, 0.0, dt)
    else:
        _wall_loop(m, S, y_star, g_star, beta, mu, mu_r, ROLL_OFF, 0.0, dt)


@njit(cache=True, error_model="numpy", inline="always")
def _wall_loop(m, S, y_star, g_star, beta, mu, mu_r, roll_model, k_coh, dt):
    """The loop of ``_wall_block``."""
    B = _STRIDE
    for a in range(m):
        (fx, fy, fz, tx, ty, tz, sx, sy, sz, mx, my, mz) = plane_contact(
            S[_W_NX * B + a], S[_W_NY * B + a], S[_W_NZ * B + a], S[_W_DELTA * B + a], S[_W_D * B + a],
            S[_W_R * B + a], S[_W_M * B + a], S[_W_UX * B + a], S[_W_UY * B + a], S[_W_UZ * B + a],
            S[_W_WX * B + a], S[_W_WY * B + a], S[_W_WZ * B + a], S[_W_SX * B + a], S[_W_SY * B + a],
            S[_W_SZ * B + a], S[_W_MX * B + a], S[_W_MY * B + a], S[_W_MZ * B + a],
            y_star, g_star, beta, mu, mu_r, roll_model, k_coh, dt)
        S[_W_FX * B + a] = fx
        S[_W_FY * B + a] = fy
        S[_W_FZ * B + a] = fz
        S[_W_TX * B + a] = tx
        S[_W_TY * B + a] = ty
        S[_W_TZ * B + a] = tz
        S[_W_SX * B + a] = sx
        S[_W_SY * B + a] = sy
        S[_W_SZ * B + a] = sz
        if roll_model == ROLL_EPSD2:
            S[_W_MX * B + a] = mx
            S[_W_MY * B + a] = my
            S[_W_MZ * B + a] = mz


@njit(cache=True, inline="always")
def _stage_wall(S, a, i, w, e, nx_, ny_, nz_, delta, d, vel, omega, radius, mass, wall_v, whist):
    """Copy the contact of grain i with wall w (history entry e) into slot ``a`` of the block ``S``."""
    B = _STRIDE
    S[_W_NX * B + a] = nx_
    S[_W_NY * B + a] = ny_
    S[_W_NZ * B + a] = nz_
    S[_W_DELTA * B + a] = delta
    S[_W_D * B + a] = d
    S[_W_R * B + a] = radius[i]
    S[_W_M * B + a] = mass[i]
    S[_W_UX * B + a] = vel[i, 0] - wall_v[w, 0]
    S[_W_UY * B + a] = vel[i, 1] - wall_v[w, 1]
    S[_W_UZ * B + a] = vel[i, 2] - wall_v[w, 2]
    S[_W_WX * B + a] = omega[i, 0]
    S[_W_WY * B + a] = omega[i, 1]
    S[_W_WZ * B + a] = omega[i, 2]
    S[_W_SX * B + a] = whist[e, 0]
    S[_W_SY * B + a] = whist[e, 1]
    S[_W_SZ * B + a] = whist[e, 2]
    if whist.shape[1] == 6:  # (a rolling spring: epsd2; without one the law neither reads nor writes it)
        S[_W_MX * B + a] = whist[e, 3]
        S[_W_MY * B + a] = whist[e, 4]
        S[_W_MZ * B + a] = whist[e, 5]


@njit(cache=True, inline="always")
def _flush_walls(m, S, wslot, whist, force, torque, wall_n, servo, y_star, g_star, beta, mu, mu_r, roll_model,
                 k_coh, dt):
    """Evaluate the ``m`` staged wall contacts and add each force and torque to its grain (in staging
    order); springs to ``whist``. ``wslot[:, a]`` = (grain, wall, entry) of slot a. Returns the
    normal load on wall ``servo`` [N]."""
    _wall_block(m, S, y_star, g_star, beta, mu, mu_r, roll_model, k_coh, dt)
    B = _STRIDE
    rolling = whist.shape[1] == 6
    load = 0.0
    for a in range(m):
        i = wslot[0, a]
        w = wslot[1, a]
        e = wslot[2, a]
        whist[e, 0] = S[_W_SX * B + a]
        whist[e, 1] = S[_W_SY * B + a]
        whist[e, 2] = S[_W_SZ * B + a]
        if rolling:
            whist[e, 3] = S[_W_MX * B + a]
            whist[e, 4] = S[_W_MY * B + a]
            whist[e, 5] = S[_W_MZ * B + a]
        fx = S[_W_FX * B + a]
        fy = S[_W_FY * B + a]
        fz = S[_W_FZ * B + a]
        force[i, 0] += fx
        force[i, 1] += fy
        force[i, 2] += fz
        torque[i, 0] += S[_W_TX * B + a]
        torque[i, 1] += S[_W_TY * B + a]
        torque[i, 2] += S[_W_TZ * B + a]
        if np.int64(w) == servo:
            load += fx * wall_n[w, 0] + fy * wall_n[w, 1] + fz * wall_n[w, 2]
    return load


@njit(cache=True, parallel=True)
def gather_and_kick(pos, vel, omega, radius, mass, inertia, body, rstart, jrow, jtouch,
                    wall_p, wall_n, wall_v, wnear, wstart, whist, wtouch, force, torque, gravity, scratch, wslot,
                    block_walls, n_parts, y_star, g_star, beta, mu, mu_r, roll_model, k_coh, servo, dt, half, ref,
                    skin, iref, iskin):
    """Add to ``force``/``torque`` (which ``pair_forces`` left holding each grain's pairs as i and
    its external and mesh-wall forces) the rows of its pairs as j, the planar walls and gravity,
    then ``v += half dt F/m``, ``w += half dt T/I``.

    Grain p sums ``jrow[rstart[p]:rstart[p + 1]]`` in order (rows of pairs that do not touch are
    zero; none is read where ``jtouch`` says that none of them touches), then its walls in
    increasing wall index, then gravity. Spheres of clumps (``body[i] >= 0``) get no gravity and
    no kick here: the clump integrator sums them. ``servo`` is a wall index (or -1) whose normal
    load from the grains is returned (summed per
    ``GATHER_BLOCK`` of grains, the blocks in order: the same at any thread count).

    With ``half = 1`` (the second half kick of this step fused with the first of the next)
    the next drift ``x += dt v`` follows in the same pass (one parallel region less per step).
    ``wnear[i]`` is a bit mask of the walls grain i may reach before the next
    rebuild (set at the rebuild); only those are tested. Their contact histories are the entries
    ``wstart[i]:wstart[i + 1]`` of ``whist`` (3 or 6) and ``wtouch``, in increasing wall index.
    The touching ones are staged, ``LAW_BLOCK`` at a time, in the thread's row of ``scratch``
    (``pair_scratch_size()`` doubles) with their (grain, wall, entry) in ``wslot`` (threads, 3,
    ``LAW_BLOCK``) uint64, and evaluated in one vectorised loop (``plane_contact``).
    The blocks are cut into one run per thread of about equal work (``balanced_parts``: grains plus
    ``WALL_WORK`` per wall contact of the last pass, ``block_walls`` (blocks,) int64, which this
    pass overwrites; a wrong size: grains alone); ``n_parts`` as in ``pair_forces``.
    Returns (wall contacts, grains that moved more than skin/2 since ``ref``, grains that moved more
    than iskin/2 since ``iref`` (the inner list's reference, ``pair_forces``), servo load [N]).
    """
    n = pos.shape[0]
    n_walls = wall_p.shape[0]
    rstart_u = rstart.view(np.uint64)
    n_blocks = (n + GATHER_BLOCK - 1) // GATHER_BLOCK
    loads = np.empty(n_blocks)
    walls = block_walls if block_walls.size == n_blocks else np.empty(n_blocks, np.int64)
    work = np.empty(n_blocks, np.int64)
    for b in range(n_blocks):
        work[b] = min(n, b * GATHER_BLOCK + GATHER_BLOCK) - b * GATHER_BLOCK
        if block_walls.size == n_blocks:
            work[b] += WALL_WORK * block_walls[b]
    parts = balanced_parts(work, n_parts)
    wall_touch = 0
    far = 0
    moved = 0
    lim = 0.25 * skin * skin
    ilim = 0.25 * iskin * iskin
    for p in prange(n_parts):
        for b in range(parts[p], parts[p + 1]):
            i0 = b * GATHER_BLOCK
            i1 = min(n, i0 + GATHER_BLOCK)
            tid = numba.get_thread_id()
            S = scratch[tid]
            W = wslot[tid]
            mw = 0
            mb = 0  # (wall contacts of the block)
            load = 0.0
            # 1. the rows of each grain's pairs as j; its touching walls staged (evaluated when the block is full)
            for i in range(_U(i0), _U(i1)):
                fx = force[i, 0]
                fy = force[i, 1]
                fz = force[i, 2]
                tx = torque[i, 0]
                ty = torque[i, 1]
                tz = torque[i, 2]
                q0, q1 = rstart_u[i], rstart_u[i + _U(1)]
                live = np.uint8(0)
                for q in range(q0, q1):
                    live |= jtouch[q]
                for q in range(q0, q1 if live else q0):  # (while grains fall freely, most have no contact)
                    fx += jrow[q, 0]
                    fy += jrow[q, 1]
                    fz += jrow[q, 2]
                    tx += jrow[q, 3]
                    ty += jrow[q, 4]
                    tz += jrow[q, 5]
                force[i, 0] = fx
                force[i, 1] = fy
                force[i, 2] = fz
                torque[i, 0] = tx
                torque[i, 1] = ty
                torque[i, 2] = tz
                near = wnear[i]
                e = _U(wstart[i])
                for w in range(n_walls):
                    if not (near >> w) & 1:
                        continue
                    nx_, ny_, nz_ = wall_n[w, 0], wall_n[w, 1], wall_n[w, 2]
                    d = ((pos[i, 0] - wall_p[w, 0]) * nx_ + (pos[i, 1] - wall_p[w, 1]) * ny_
                         + (pos[i, 2] - wall_p[w, 2]) * nz_)
                    delta = radius[i] - d
                    if delta > 0.0:
                        wtouch[e] = 1
                        _stage_wall(S, mw, i, w, e, nx_, ny_, nz_, delta, d, vel, omega, radius, mass, wall_v, whist)
                        W[0, mw] = i
                        W[1, mw] = w
                        W[2, mw] = e
                        mw += 1
                        if mw == LAW_BLOCK:
                            load += _flush_walls(mw, S, W, whist, force, torque, wall_n, servo, y_star, g_star, beta,
                                                 mu, mu_r, roll_model, k_coh, dt)
                            wall_touch += mw
                            mb += mw
                            mw = 0
                    elif wtouch[e]:  # left the wall this step: forget the history (once)
                        for c in range(whist.shape[1]):
                            whist[e, c] = 0.0
                        wtouch[e] = 0
                    e += _U(1)
            if mw > 0:
                load += _flush_walls(mw, S, W, whist, force, torque, wall_n, servo, y_star, g_star, beta, mu, mu_r,
                                     roll_model, k_coh, dt)
                wall_touch += mw
                mb += mw
            loads[b] = load
            walls[b] = mb
            # 2. gravity and the kick (and the drift)
            for i in range(_U(i0), _U(i1)):
                if body[i] >= 0:  # a clump's sphere: no gravity, no kick (the clump integrator takes it)
                    continue
                m = mass[i]
                fx = force[i, 0] + m * gravity[0]
                fy = force[i, 1] + m * gravity[1]
                fz = force[i, 2] + m * gravity[2]
                force[i, 0] = fx
                force[i, 1] = fy
                force[i, 2] = fz
                a = half * dt / m
                c = half * dt / inertia[i]
                vel[i, 0] += a * fx
                vel[i, 1] += a * fy
                vel[i, 2] += a * fz
                omega[i, 0] += c * torque[i, 0]
                omega[i, 1] += c * torque[i, 1]
                omega[i, 2] += c * torque[i, 2]
                if half == 1.0:
                    f, e = _drift_one(i, pos, vel, dt, ref, lim, iref, ilim)
                    far += f
                    moved += e
    servo_load = 0.0
    for b in range(n_blocks):
        servo_load += loads[b]
    return wall_touch, far, moved, servo_load


@njit(cache=True, inline="always")
def _drift_one(i, pos, vel, dt, ref, lim, iref, ilim):
    """``x_i += dt v_i``; (1 if grain i is now more than ``sqrt(lim)`` from ``ref_i``, else 0;
    the same for ``ilim`` from ``iref_i``)."""
    d2 = 0.0
    e2 = 0.0
    for c in range(3):
        pos[i, c] += dt * vel[i, c]
        dd = pos[i, c] - ref[i, c]
        d2 += dd * dd
        de = pos[i, c] - iref[i, c]
        e2 += de * de
    return (1 if d2 > lim else 0), (1 if e2 > ilim else 0)


@njit(cache=True, parallel=True)
def drift(pos, vel, body, dt, ref, skin, iref, iskin):
    """``x += dt v`` (free spheres); returns (some particle moved more than skin/2 since ``ref``,
    some moved more than iskin/2 since ``iref``)."""
    n = pos.shape[0]
    lim = 0.25 * skin * skin
    ilim = 0.25 * iskin * iskin
    far = 0
    near = 0
    for i in prange(n):
        if body[i] >= 0:
            continue
        f, e = _drift_one(i, pos, vel, dt, ref, lim, iref, ilim)
        far += f
        near += e
    return far > 0, near > 0
