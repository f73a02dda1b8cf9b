"""Naive rigid-body oracle for the dynamics tests, independent of Pinocchio.

Reads the URDF with xml.etree, chains homogeneous transforms joint by joint (URDF semantics:
``T_child = T_parent Trans(xyz) RPY(rpy) Rot(axis, q)``) and builds each body's geometric
Jacobian from the joint axes. From these: the joint-space inertia matrix as
``sum_i m_i Jv_i^T Jv_i + Jw_i^T R_i I_i R_i^T Jw_i`` and the gravity torque as
``-sum_i m_i Jv_i^T g``. Nothing here calls Pinocchio.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

GRAVITY = np.array([0.0, 0.0, -9.81])


def _rpy(r: float, p: float, y: float) -> np.ndarray:
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def _axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    k = axis / np.linalg.norm(axis)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * kx + (1 - np.cos(angle)) * kx @ kx


def _floats(text: str | None, default: str) -> np.ndarray:
    return np.array([float(x) for x in (text or default).split()])


@dataclass
class Body:
    mass: float
    com: np.ndarray  # in the link frame
    inertia: np.ndarray  # about the com, link axes


@dataclass
class Chain:
    joints: list[tuple[np.ndarray, np.ndarray, np.ndarray]]  # (xyz, R_origin, axis)
    bodies: list[Body]  # bodies[i] rides on joint i (0-based)
    tool: tuple[np.ndarray, np.ndarray]  # (xyz, R) of tool0 in link 6


def read_chain(path: str) -> Chain:
    root = ET.parse(path).getroot()
    links = {}
    for link in root.iter("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        origin = inertial.find("origin")
        xyz = _floats(origin.get("xyz") if origin is not None else None, "0 0 0")
        rpy = _floats(origin.get("rpy") if origin is not None else None, "0 0 0")
        i = inertial.find("inertia")
        assert i is not None
        names = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
        ixx, ixy, ixz, iyy, iyz, izz = (float(i.get(n, "0")) for n in names)
        tensor = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        r = _rpy(*rpy)
        mass_el = inertial.find("mass")
        assert mass_el is not None
        links[link.get("name")] = Body(float(mass_el.get("value", "0")), xyz, r @ tensor @ r.T)
    joints, bodies, tool = [], [], None
    for joint in root.iter("joint"):
        origin = joint.find("origin")
        xyz = _floats(origin.get("xyz") if origin is not None else None, "0 0 0")
        rot = _rpy(*_floats(origin.get("rpy") if origin is not None else None, "0 0 0"))
        child = joint.find("child")
        assert child is not None
        if joint.get("type") == "fixed":
            tool = (xyz, rot)
            continue
        axis_el = joint.find("axis")
        axis = _floats(axis_el.get("xyz") if axis_el is not None else None, "1 0 0")
        joints.append((xyz, rot, axis))
        bodies.append(links[child.get("link")])
    assert tool is not None
    return Chain(joints, bodies, tool)


def frames(chain: Chain, q: np.ndarray) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """World (R, p) of every link frame and the world joint axis, per joint."""
    r, p = np.eye(3), np.zeros(3)
    out = []
    for (xyz, rot, axis), angle in zip(chain.joints, q, strict=True):
        p = p + r @ xyz
        r = r @ rot
        world_axis = r @ (axis / np.linalg.norm(axis))
        r = r @ _axis_angle(axis, angle)
        out.append((r, p, world_axis))
    return out


def flange(chain: Chain, q: np.ndarray) -> np.ndarray:
    r, p, _ = frames(chain, q)[-1]
    out = np.eye(4)
    out[:3, :3] = r @ chain.tool[1]
    out[:3, 3] = p + r @ chain.tool[0]
    return out


def with_point_payload(chain: Chain, mass: float, com_in_flange: np.ndarray) -> Chain:
    """Add a point mass at ``com_in_flange`` (flange frame) to link 6, as a separate body."""
    xyz, rot = chain.tool
    body = Body(mass, xyz + rot @ com_in_flange, np.zeros((3, 3)))
    bodies = chain.bodies + [body]
    return Chain(chain.joints + [], bodies, chain.tool)


def _body_terms(chain: Chain, q: np.ndarray):
    fr = frames(chain, q)
    n = len(chain.joints)
    for index, body in enumerate(chain.bodies):
        link = min(index, n - 1)  # extra bodies (payloads) ride on the last link
        r, p, _ = fr[link]
        com = p + r @ body.com
        jv = np.zeros((3, n))
        jw = np.zeros((3, n))
        for j in range(link + 1):
            _, pj, aj = fr[j]
            jw[:, j] = aj
            jv[:, j] = np.cross(aj, com - pj)
        yield body, r, com, jv, jw


def mass_matrix(chain: Chain, q: np.ndarray) -> np.ndarray:
    m = np.zeros((len(chain.joints),) * 2)
    for body, r, _, jv, jw in _body_terms(chain, q):
        m += body.mass * jv.T @ jv + jw.T @ (r @ body.inertia @ r.T) @ jw
    return m


def gravity(chain: Chain, q: np.ndarray) -> np.ndarray:
    g = np.zeros(len(chain.joints))
    for body, _, _, jv, _ in _body_terms(chain, q):
        g -= body.mass * jv.T @ GRAVITY
    return g


def energy(chain: Chain, q: np.ndarray, qd: np.ndarray) -> float:
    """Kinetic plus potential energy (J), potential zero at the base origin."""
    kinetic = 0.5 * qd @ mass_matrix(chain, q) @ qd
    potential = sum(-body.mass * GRAVITY @ com for body, _, com, _, _ in _body_terms(chain, q))
    return float(kinetic + potential)


def scaled(chain: Chain, factors: np.ndarray) -> Chain:
    bodies = [
        Body(b.mass * f, b.com, b.inertia * f) for b, f in zip(chain.bodies, factors, strict=True)
    ]
    return Chain(chain.joints, bodies, chain.tool)
