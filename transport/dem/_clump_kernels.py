"""Compiled kernels for rigid multi-sphere clumps: force sums, a quaternion integrator.

Only arrays and scalars (STYLE.md, principle 2); parallel over clumps, each
clump writing only its own row and the rows of its own spheres.

Quaternions are ``(w, x, y, z)`` and rotate the body (principal) frame to
space: ``v_space = R(q) v_body``. The angular momentum ``L`` is kept in the
space frame: a torque kick is ``L += h T``, and a free rotation over ``dt``
keeps ``L`` fixed while ``q`` follows ``dq/dt = q (0, omega_body) / 2`` with
``omega_body = I^-1 R(q)^T L``, integrated by the implicit midpoint rule
(symplectic and time reversible, and it keeps ``|q| = 1`` exactly; iterated to
round-off).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ._kernels import min_image


@njit(cache=True, inline="always")
def rotation_matrix(q0, q1, q2, q3, out):
    """``out`` (3, 3) = R(q) for a unit quaternion (w, x, y, z)."""
    out[0, 0] = 1.0 - 2.0 * (q2 * q2 + q3 * q3)
    out[0, 1] = 2.0 * (q1 * q2 - q0 * q3)
    out[0, 2] = 2.0 * (q1 * q3 + q0 * q2)
    out[1, 0] = 2.0 * (q1 * q2 + q0 * q3)
    out[1, 1] = 1.0 - 2.0 * (q1 * q1 + q3 * q3)
    out[1, 2] = 2.0 * (q2 * q3 - q0 * q1)
    out[2, 0] = 2.0 * (q1 * q3 - q0 * q2)
    out[2, 1] = 2.0 * (q2 * q3 + q0 * q1)
    out[2, 2] = 1.0 - 2.0 * (q1 * q1 + q2 * q2)


@njit(cache=True)
def body_omega(q, L, moments, rot):
    """Body-frame angular velocity ``I^-1 R(q)^T L`` for the quaternion ``q`` (normalised here)."""
    s = 1.0 / math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    rotation_matrix(q[0] * s, q[1] * s, q[2] * s, q[3] * s, rot)
    w = np.empty(3)
    for a in range(3):
        w[a] = (rot[0, a] * L[0] + rot[1, a] * L[1] + rot[2, a] * L[2]) / moments[a]
    return w


@njit(cache=True)
def free_rotation(q, L, moments, dt, rot):
    """``q`` after a torque-free rotation over ``dt`` with space-frame angular momentum ``L`` (implicit midpoint)."""
    q1 = q.copy()
    qm = np.empty(4)
    for _ in range(50):
        for a in range(4):
            qm[a] = 0.5 * (q[a] + q1[a])
        w = body_omega(qm, L, moments, rot)
        # q (0, w): quaternion product
        h = 0.5 * dt
        n0 = q[0] + h * (-qm[1] * w[0] - qm[2] * w[1] - qm[3] * w[2])
        n1 = q[1] + h * (qm[0] * w[0] + qm[2] * w[2] - qm[3] * w[1])
        n2 = q[2] + h * (qm[0] * w[1] + qm[3] * w[0] - qm[1] * w[2])
        n3 = q[3] + h * (qm[0] * w[2] + qm[1] * w[1] - qm[2] * w[0])
        change = abs(n0 - q1[0]) + abs(n1 - q1[1]) + abs(n2 - q1[2]) + abs(n3 - q1[3])
        q1[0], q1[1], q1[2], q1[3] = n0, n1, n2, n3
        if change < 1e-16:
            break
    s = 1.0 / math.sqrt(q1[0] * q1[0] + q1[1] * q1[1] + q1[2] * q1[2] + q1[3] * q1[3])
    for a in range(4):
        q1[a] *= s
    return q1


@njit(cache=True, parallel=True)
def clump_step(pos, vel, omega, force, torque, bstart, bmember, boffset, bpos, bvel, bq, bL, bmass, bmoments,
               bfext, gravity, period, dt, half, move, ref, skin, iref, iskin):
    """Sum the spheres' forces on each clump, kick it by ``half dt``, and (``move``) drift and rotate it by ``dt``;
    then set its spheres' positions (if moved), velocities and angular velocities.

    ``bmember[bstart[b]:bstart[b + 1]]`` are the storage indices of clump b's spheres,
    ``boffset`` their centres in the body frame [m]; ``bfext`` (n_clumps, 6) an external
    force and torque on each clump [N, N m] (fluid forces act at the clump's centre).
    Returns the numbers of spheres that moved more than skin/2 since ``ref`` and more than iskin/2
    since ``iref``.
    """
    nb = bpos.shape[0]
    lim = 0.25 * skin * skin
    ilim = 0.25 * iskin * iskin
    far = 0
    near = 0
    lx, ly, lz = period[0], period[1], period[2]
    for b in prange(nb):
        m = bmass[b]
        fx = m * gravity[0] + bfext[b, 0]
        fy = m * gravity[1] + bfext[b, 1]
        fz = m * gravity[2] + bfext[b, 2]
        tx = bfext[b, 3]
        ty = bfext[b, 4]
        tz = bfext[b, 5]
        for k in range(bstart[b], bstart[b + 1]):
            s = bmember[k]
            ax = min_image(pos[s, 0] - bpos[b, 0], lx)
            ay = min_image(pos[s, 1] - bpos[b, 1], ly)
            az = min_image(pos[s, 2] - bpos[b, 2], lz)
            fx += force[s, 0]
            fy += force[s, 1]
            fz += force[s, 2]
            tx += ay * force[s, 2] - az * force[s, 1] + torque[s, 0]
            ty += az * force[s, 0] - ax * force[s, 2] + torque[s, 1]
            tz += ax * force[s, 1] - ay * force[s, 0] + torque[s, 2]
        a = half * dt / m
        bvel[b, 0] += a * fx
        bvel[b, 1] += a * fy
        bvel[b, 2] += a * fz
        bL[b, 0] += half * dt * tx
        bL[b, 1] += half * dt * ty
        bL[b, 2] += half * dt * tz
        rot = np.empty((3, 3))
        if move:
            for c in range(3):
                bpos[b, c] += dt * bvel[b, c]
            q1 = free_rotation(bq[b], bL[b], bmoments[b], dt, rot)
            for c in range(4):
                bq[b, c] = q1[c]
        wb = body_omega(bq[b], bL[b], bmoments[b], rot)  # also leaves R(q) in rot
        wx = rot[0, 0] * wb[0] + rot[0, 1] * wb[1] + rot[0, 2] * wb[2]
        wy = rot[1, 0] * wb[0] + rot[1, 1] * wb[1] + rot[1, 2] * wb[2]
        wz = rot[2, 0] * wb[0] + rot[2, 1] * wb[1] + rot[2, 2] * wb[2]
        for k in range(bstart[b], bstart[b + 1]):
            s = bmember[k]
            ax = rot[0, 0] * boffset[k, 0] + rot[0, 1] * boffset[k, 1] + rot[0, 2] * boffset[k, 2]
            ay = rot[1, 0] * boffset[k, 0] + rot[1, 1] * boffset[k, 1] + rot[1, 2] * boffset[k, 2]
            az = rot[2, 0] * boffset[k, 0] + rot[2, 1] * boffset[k, 1] + rot[2, 2] * boffset[k, 2]
            if move:  # by the minimum-image step, so a sphere wrapped into a periodic box stays there
                pos[s, 0] += min_image(bpos[b, 0] + ax - pos[s, 0], lx)
                pos[s, 1] += min_image(bpos[b, 1] + ay - pos[s, 1], ly)
                pos[s, 2] += min_image(bpos[b, 2] + az - pos[s, 2], lz)
                d2 = 0.0
                e2 = 0.0
                for c in range(3):
                    dd = pos[s, c] - ref[s, c]
                    d2 += dd * dd
                    de = pos[s, c] - iref[s, c]
                    e2 += de * de
                if d2 > lim:
                    far += 1
                if e2 > ilim:
                    near += 1
            vel[s, 0] = bvel[b, 0] + wy * az - wz * ay
            vel[s, 1] = bvel[b, 1] + wz * ax - wx * az
            vel[s, 2] = bvel[b, 2] + wx * ay - wy * ax
            omega[s, 0] = wx
            omega[s, 1] = wy
            omega[s, 2] = wz
    return far, near
