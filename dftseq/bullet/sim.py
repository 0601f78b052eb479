"""One headless pybullet client with a name -> body-id map (panda-gym's ``PyBullet`` layout).

Every pybullet call of the world goes through :class:`Sim` or :mod:`robot`, so the rest of the
package (and all DFT/learning code) never touches pybullet. ``deterministicOverlappingPairs``
makes two fresh clients bit-identical (reference youbot-pybullet.md section 10).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from dftseq.bullet import require_pybullet
from dftseq.bullet.localise import RGBD, gl_matrix
from dftseq.bullet.quiet import quiet_stdout

require_pybullet()
with quiet_stdout():
    import pybullet as pb
    from pybullet_utils.bullet_client import BulletClient

Colour = tuple[float, float, float, float]


class _BoundClient(BulletClient):
    """A BulletClient that binds each pybullet function to its client once: BulletClient's
    ``__getattr__`` builds a new ``functools.partial`` (after an ``inspect`` test) at every
    call, which cost ~20 % of the time the loop spends outside physics and rendering."""

    def __getattr__(self, name: str):  # pybullet's functions are untyped
        attribute = super().__getattr__(name)
        if name != "disconnect":
            object.__setattr__(self, name, attribute)  # later lookups skip __getattr__
        return attribute


class Sim:
    """A BulletClient at ``hz`` with gravity, ``solver_iterations`` and named bodies: DIRECT
    (headless), or pybullet's GUI window with ``gui`` (its side panels and shadows off)."""

    def __init__(self, hz: int = 240, solver_iterations: int = 50, gui: bool = False) -> None:
        with quiet_stdout():
            self.client = _BoundClient(connection_mode=pb.GUI if gui else pb.DIRECT)
        if gui:
            self.client.configureDebugVisualizer(pb.COV_ENABLE_GUI, 0)
            self.client.configureDebugVisualizer(pb.COV_ENABLE_SHADOWS, 0)
        self.hz = int(hz)
        self.dt = 1.0 / self.hz
        self.solver_iterations = int(solver_iterations)
        self.bodies: dict[str, int] = {}
        self._configure()

    def _configure(self) -> None:
        c = self.client
        c.setPhysicsEngineParameter(fixedTimeStep=self.dt,
                                    numSolverIterations=self.solver_iterations,
                                    deterministicOverlappingPairs=1)
        c.setGravity(0.0, 0.0, -9.81)

    def close(self) -> None:
        if self.client is not None:
            self.client.disconnect()
            self.client = None

    def step(self, n: int = 1) -> None:
        for _ in range(n):
            self.client.stepSimulation()

    # ----- bodies -------------------------------------------------------------------------
    def uid(self, name: str) -> int:
        return self.bodies[name]

    def load_urdf(self, name: str, path: str, position: Sequence[float] = (0, 0, 0),
                  fixed: bool = True) -> int:
        """Load with the URDF's inertias and self-collision between non-adjacent links."""
        flags = (pb.URDF_USE_INERTIA_FROM_FILE | pb.URDF_USE_SELF_COLLISION
                 | pb.URDF_USE_SELF_COLLISION_EXCLUDE_PARENT)
        uid = self.client.loadURDF(str(path), basePosition=list(position), useFixedBase=fixed,
                                   flags=flags)
        self.bodies[name] = uid
        return uid

    def create_box(self, name: str, half: Sequence[float], position: Sequence[float],
                   colour: Colour, mass: float = 0.0, friction: float = 1.0) -> int:
        c = self.client
        col = c.createCollisionShape(pb.GEOM_BOX, halfExtents=list(half))
        vis = c.createVisualShape(pb.GEOM_BOX, halfExtents=list(half), rgbaColor=list(colour))
        uid = c.createMultiBody(baseMass=mass, baseCollisionShapeIndex=col,
                                baseVisualShapeIndex=vis, basePosition=list(position))
        c.changeDynamics(uid, -1, lateralFriction=friction, spinningFriction=0.001)
        self.bodies[name] = uid
        return uid

    def create_cylinder(self, name: str, radius: float, height: float,
                        position: Sequence[float], colour: Colour) -> int:
        c = self.client
        col = c.createCollisionShape(pb.GEOM_CYLINDER, radius=radius, height=height)
        vis = c.createVisualShape(pb.GEOM_CYLINDER, radius=radius, length=height,
                                  rgbaColor=list(colour))
        uid = c.createMultiBody(baseMass=0.0, baseCollisionShapeIndex=col,
                                baseVisualShapeIndex=vis, basePosition=list(position))
        self.bodies[name] = uid
        return uid

    def create_open_box(self, name: str, centre: Sequence[float], inner: float, wall: float,
                        height: float, colour: Colour) -> int:
        """A static open container: a floor plate and four walls as one multibody."""
        c = self.client
        half_out = inner / 2 + wall
        parts = [((half_out, half_out, wall / 2), (0, 0, wall / 2))]
        for sx, sy in ((1, 0), (-1, 0), (0, 1), (0, -1)):
            if sx:
                half = (wall / 2, half_out, height / 2)
                pos = (sx * (inner / 2 + wall / 2), 0, height / 2)
            else:
                half = (half_out, wall / 2, height / 2)
                pos = (0, sy * (inner / 2 + wall / 2), height / 2)
            parts.append((half, pos))
        cols = [c.createCollisionShape(pb.GEOM_BOX, halfExtents=list(h)) for h, _ in parts]
        viss = [c.createVisualShape(pb.GEOM_BOX, halfExtents=list(h), rgbaColor=list(colour))
                for h, _ in parts]
        base_pos = [float(centre[0]), float(centre[1]), 0.0]
        uid = c.createMultiBody(
            baseMass=0.0, baseCollisionShapeIndex=-1, baseVisualShapeIndex=-1,
            basePosition=base_pos,
            linkMasses=[0.0] * len(parts), linkCollisionShapeIndices=cols,
            linkVisualShapeIndices=viss, linkPositions=[list(p) for _, p in parts],
            linkOrientations=[[0, 0, 0, 1]] * len(parts),
            linkInertialFramePositions=[[0, 0, 0]] * len(parts),
            linkInertialFrameOrientations=[[0, 0, 0, 1]] * len(parts),
            linkParentIndices=[0] * len(parts), linkJointTypes=[pb.JOINT_FIXED] * len(parts),
            linkJointAxis=[[0, 0, 1]] * len(parts))
        self.bodies[name] = uid
        return uid

    def create_plane(self, name: str, colour: Colour) -> int:
        return self.create_box(name, (10.0, 10.0, 0.01), (0.0, 0.0, -0.01), colour)

    def base_position(self, name: str) -> np.ndarray:
        return np.array(self.client.getBasePositionAndOrientation(self.uid(name))[0])

    def set_base_pose(self, name: str, position: Sequence[float], yaw: float = 0.0) -> None:
        c = self.client
        q = c.getQuaternionFromEuler([0.0, 0.0, float(yaw)])
        c.resetBasePositionAndOrientation(self.uid(name), list(position), q)
        c.resetBaseVelocity(self.uid(name), [0, 0, 0], [0, 0, 0])

    def move_base(self, name: str, position: Sequence[float]) -> None:
        """Re-pose a static body (scene reset)."""
        c = self.client
        uid = self.uid(name)
        orn = c.getBasePositionAndOrientation(uid)[1]
        c.resetBasePositionAndOrientation(uid, list(position), orn)

    # ----- sensing ------------------------------------------------------------------------
    def ray_batch(self, starts: np.ndarray, ends: np.ndarray) -> list[tuple[int, float]]:
        """(hit body id or -1, hit fraction) for each ray."""
        hits = self.client.rayTestBatch(starts.tolist(), ends.tolist())
        return [(h[0], h[2]) for h in hits]

    def friction_anchor(self, uid: int, links: Sequence[int]) -> None:
        """Bullet's friction anchor on ``links`` of body ``uid`` (-1: the base): a contact
        keeps its friction point instead of letting it drift, so a block pressed between the
        finger pads does not creep out of them while the base turns (issue 19 item 4,
        measured in docs/bullet.md; on the blocks - on the pads a released block could stay
        stuck to one of them)."""
        for link in links:
            self.client.changeDynamics(uid, int(link), frictionAnchor=1)

    def contact_normal_sum(self, body_a: int, link_a: int | None, exclude: int,
                           skip_links: Sequence[int] = ()) -> float:
        """Sum of contact-normal forces on ``link_a`` (None: every link but ``skip_links``) of
        ``body_a`` from bodies other than ``exclude`` (reference section 7: the best graded
        grip signal)."""
        c = self.client
        cps = (c.getContactPoints(bodyA=body_a) if link_a is None
               else c.getContactPoints(bodyA=body_a, linkIndexA=link_a))
        return float(sum(cp[9] for cp in cps if cp[2] != exclude and cp[3] not in skip_links))

    def rgbd(self, eye: Sequence[float], target: Sequence[float], up: Sequence[float],
             width: int, height: int, fov: float, near: float = 0.02,
             far: float = 6.0) -> RGBD:
        """One RGB-D frame (TinyRenderer, no shadow, no segmentation) with its matrices."""
        c = self.client
        view = c.computeViewMatrix(list(eye), list(target), list(up))
        proj = c.computeProjectionMatrixFOV(fov, width / height, near, far)
        _, _, rgba, depth, _ = c.getCameraImage(width, height, view, proj, shadow=0,
                                               renderer=pb.ER_TINY_RENDERER,
                                               flags=pb.ER_NO_SEGMENTATION_MASK)
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3]
        zbuf = np.asarray(depth, dtype=np.float64).reshape(height, width)
        return RGBD(rgb, zbuf, gl_matrix(view), gl_matrix(proj), near, far)

    def render(self, eye: Sequence[float], target: Sequence[float], up: Sequence[float],
               width: int, height: int, fov: float, near: float = 0.02,
               far: float = 6.0) -> tuple[np.ndarray, np.ndarray]:
        """RGB (h, w, 3) uint8 and linear depth (h, w) in metres (TinyRenderer, no shadow)."""
        frame = self.rgbd(eye, target, up, width, height, fov, near, far)
        return frame.rgb, frame.metric_depth()
