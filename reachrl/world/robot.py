"""A robot arm from URDF, computed by the Rust core:
forward kinematics, the hand's position Jacobian, damped least-squares IK
and collision tests against a :class:`~reachrl.world.scene.Scene`."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .. import _core
from .._arrays import Float, as_array, as_count
from .._defaults import DEFAULTS
from .._io import read_bounded
from .scene import Scene

URDFError = _core.URDFError

#: The largest URDF file read, bytes (robots' URDFs are kilobytes to a few megabytes).
MAX_URDF_BYTES = 64 << 20

_IK = DEFAULTS["ik"]
_IKP = DEFAULTS["ik_posture"]
_IKPOSE = DEFAULTS["ik_pose"]
#: The most iterations and restarts an IK call may ask for: a solve that has
#: not converged in 100 000 steps will not, and each restart repeats it.
MAX_IK_ITERATIONS = 100_000
MAX_IK_RESTARTS = 1_000


@dataclass(frozen=True)
class IKResult:
    """Outcome of :meth:`Robot.ik`: the configuration, whether the hand is
    within tolerance of the target, the remaining Cartesian distance (m),
    the iterations used and, for an orientation target, the angle (rad) of
    the rotation still between the hand's orientation and the target's."""

    q: Float
    reached: bool
    residual: float
    iterations: int
    angle_residual: float | None = None


class Robot:
    """A serial kinematic chain with collision shapes.

    Build one with :meth:`from_urdf` or :meth:`hoap3`. Configurations ``q``
    are arrays of ``dof`` joint values (radians or metres); methods whose name
    is plural or that take ``qs`` accept ``(M, dof)`` batches.
    """

    def __init__(self, core: _core.Robot, spec: tuple[Any, ...]) -> None:
        self._core = core
        # What built it: a robot travels to another process as its URDF text.
        self._spec = spec

    def __reduce__(self) -> tuple[object, tuple[object, ...]]:
        return (Robot.from_urdf_string, self._spec)

    @classmethod
    def from_urdf(
        cls,
        path: str | os.PathLike[str],
        base_link: str | None = None,
        tip_link: str | None = None,
        tip_offset: Sequence[float] = (0.0, 0.0, 0.0),
        ignore_meshes: bool = False,
        package_dirs: Sequence[str | os.PathLike[str]] = (),
        self_collision: bool = False,
        fixed_joints: Mapping[str, float] | None = None,
    ) -> Robot:
        """Load the chain from ``base_link`` (default: the root) to ``tip_link``
        (default: the one leaf of the tree) of a URDF file.

        The whole robot is collision-tested: links on branches off the chain
        (a gripper's fingers) move rigidly with the chain link they hang
        from, their joints held at ``fixed_joints``' values (default 0,
        clamped into the joint's limits; mimic joints follow the joint they
        mimic) and are listed in :attr:`attached_links`. Links fixed to the
        base never move, so they are never tested; :attr:`base_links` lists
        them and :meth:`base_touches` says which touch the scene.

        The hand point is the tip link's origin plus ``tip_offset`` (in the tip
        frame). Mesh collision geometry (STL, OBJ, COLLADA) is read and
        collision-tested as each mesh's convex hull: relative file names from
        the URDF's folder, ``package://NAME/...`` from a folder ``NAME`` inside
        one of ``package_dirs`` (as ROS tools and pinocchio resolve them). With
        ``ignore_meshes`` such links are not collision-tested and are listed in
        :attr:`ignored_mesh_links`. With ``self_collision`` the links are also
        tested against each other, except adjacent links, links the same
        joints move, and pairs that already touch at a rollout's start (links
        fixed to the base are not tested: put the base in the scene).

        Returns
        -------
        Robot

        Raises
        ------
        FileNotFoundError
            When the URDF file cannot be read.
        URDFError
            For a description that cannot be used, with the element named
            (including a missing or malformed mesh file).
        """
        try:
            text = read_bounded(path, "URDF", MAX_URDF_BYTES).decode("utf-8")
        except UnicodeDecodeError as exc:
            raise URDFError(f"URDF {os.fspath(path)!r} is not UTF-8 text ({exc.reason} at byte {exc.start})") from None
        except FileNotFoundError:
            raise
        except ValueError as exc:
            raise URDFError(str(exc)) from None
        folder = os.path.dirname(os.path.abspath(path))
        return cls.from_urdf_string(
            text, base_link, tip_link, tip_offset, ignore_meshes, folder, package_dirs, self_collision, fixed_joints
        )

    @classmethod
    def from_urdf_string(
        cls,
        text: str,
        base_link: str | None = None,
        tip_link: str | None = None,
        tip_offset: Sequence[float] = (0.0, 0.0, 0.0),
        ignore_meshes: bool = False,
        base_dir: str | os.PathLike[str] | None = None,
        package_dirs: Sequence[str | os.PathLike[str]] = (),
        self_collision: bool = False,
        fixed_joints: Mapping[str, float] | None = None,
    ) -> Robot:
        """Like :meth:`from_urdf`, from URDF text; relative mesh names are read
        from ``base_dir``.

        Returns
        -------
        Robot
        """
        off = as_array(tip_offset, "tip_offset", (3,))
        offset = (float(off[0]), float(off[1]), float(off[2]))
        folder = None if base_dir is None else os.fspath(base_dir)
        dirs = [os.fspath(d) for d in package_dirs]
        held = [(str(k), float(v)) for k, v in (fixed_joints or {}).items()]
        spec = (text, base_link, tip_link, offset, bool(ignore_meshes), folder, dirs, bool(self_collision), held)
        return cls(_core.Robot.from_urdf_string(*spec), spec)

    @classmethod
    def hoap3(cls) -> Robot:
        """The 4-DOF HOAP-3 right arm of the paper, shipped with reachrl.

        Base frame: the chest, x forward, y left, z up, origin between the
        shoulders at shoulder height.
        """
        return cls.from_urdf_string(_core.Robot.hoap3_urdf())

    @staticmethod
    def hoap3_urdf() -> str:
        """The text of the shipped HOAP-3 URDF."""
        return _core.Robot.hoap3_urdf()

    # -- description ---------------------------------------------------------
    @property
    def name(self) -> str:
        return self._core.name

    @property
    def dof(self) -> int:
        """Number of movable joints."""
        return self._core.dof

    @property
    def joint_names(self) -> list[str]:
        return list(self._core.joint_names)

    @property
    def link_names(self) -> list[str]:
        """Links of the chain, base first."""
        return list(self._core.link_names)

    @property
    def collision_links(self) -> list[str]:
        """The links that are collision-tested: every moving link of the chain
        with collision geometry, and the links off the chain it carries
        (:attr:`attached_links`)."""
        return list(self._core.collision_links)

    @property
    def attached_links(self) -> list[tuple[str, str, dict[str, float]]]:
        """Links off the chain that are collision-tested: ``(link, the chain
        link carrying it, {joint: held value})``."""
        return [(n, c, dict(j)) for n, c, j in self._core.attached_links]

    @property
    def base_links(self) -> list[str]:
        """Links fixed to the base that carry collision geometry: they never
        move, so they are not tested (see :meth:`base_touches`)."""
        return list(self._core.base_links)

    def base_touches(self, scene: Scene) -> list[tuple[str, str]]:
        """The ``(base link, obstacle)`` pairs in contact, the same at every
        configuration (an arm mounted on a table touches the table)."""
        return list(self._core.base_touches(_scene(scene)))

    @property
    def self_collision(self) -> bool:
        """Whether the links are also tested against each other."""
        return self._core.self_collision

    @property
    def ignored_mesh_links(self) -> list[str]:
        """Links whose mesh collision geometry is not tested."""
        return list(self._core.ignored_mesh_links)

    @property
    def joint_limits(self) -> Float:
        """``(dof, 2)`` array of ``[lower, upper]`` (infinite for continuous joints)."""
        return np.column_stack([self._core.lower, self._core.upper])

    @property
    def velocity_limits(self) -> Float:
        """Each joint's URDF ``<limit velocity>`` (rad/s or m/s; ``inf`` where none is given)."""
        return np.asarray(self._core.velocity_limits, dtype=np.float64)

    # -- kinematics ----------------------------------------------------------
    def _q(self, q: ArrayLike) -> Float:
        return as_array(q, "q", (self.dof,))

    def _qs(self, qs: ArrayLike) -> Float:
        arr = np.asarray(qs, dtype=np.float64)
        if arr.ndim == 1:
            arr = arr[None, :]
        return as_array(arr, "q", (None, self.dof))

    def fk(self, q: ArrayLike) -> Float:
        """The 4 x 4 pose of the hand frame at ``q``."""
        return self._core.fk(self._q(q))

    def link_poses(self, q: ArrayLike) -> Float:
        """``(n_links, 4, 4)`` world poses of every link of the chain, base first."""
        return self._core.link_poses(self._q(q))

    def hand_pose(self, q: ArrayLike) -> tuple[Float, Float]:
        """The hand point and the hand frame's orientation as a quaternion
        ``(x, y, z, w)`` at ``q``."""
        return quaternion_pose(self.fk(q))

    def hand_position(self, q: ArrayLike) -> Float:
        """The hand point at ``q``; ``(M, dof)`` input gives ``(M, 3)``."""
        arr = np.asarray(q, dtype=np.float64)
        out = self._core.hand_positions(self._qs(arr))
        return out[0] if arr.ndim == 1 else out

    def jacobian(self, q: ArrayLike) -> Float:
        """The ``(3, dof)`` position Jacobian of the hand point."""
        return self._core.jacobian(self._q(q))

    def ik(
        self,
        target: ArrayLike,
        q0: ArrayLike | None = None,
        tolerance: float = _IK["tolerance"],
        max_iterations: int = _IK["max_iterations"],
        damping: float = _IK["damping"],
        restarts: int = _IK["restarts"],
        orientation: ArrayLike | None = None,
        angle_tolerance: float = _IKPOSE["angle_tolerance"],
        orientation_weight: float = _IKPOSE["orientation_weight"],
        rest: ArrayLike | None = None,
        gain: float = _IKPOSE["gain"],
    ) -> IKResult:
        """Damped least-squares (Levenberg-Marquardt) IK of the hand to
        ``target`` from ``q0`` (default: the middle of the limits), within the
        joint limits.

        Parameters
        ----------
        target : (3,) array_like
            The hand point's position, metres, in the base frame.
        q0 : (dof,) array_like, optional
            Where the solve starts.
        tolerance : float
            Distance (m) that counts as reached.
        max_iterations, damping, restarts
            The solver's budget, its smallest damping ``lambda``, and how many
            deterministic seeds spread over the limits are tried when the
            solve from ``q0`` stalls (the best result is returned).
        orientation : (4,) array_like, optional
            The hand frame's orientation as a quaternion ``(x, y, z, w)`` (the
            order of ROS messages). Then position and orientation are solved
            together on the 6 x dof Jacobian, the orientation error (the
            rotation vector from the hand's to the target's) weighted by
            ``orientation_weight`` metres per radian.
        angle_tolerance : float
            The orientation error (rad) that counts as reached.
        orientation_weight : float
            Metres one radian of orientation error weighs as.
        rest : (dof,) array_like, optional
            With an orientation, a posture the solve drifts toward, by the
            null-space pull ``gain (rest - q)``, among the solutions.
        gain : float

        Returns
        -------
        IKResult
            ``reached`` tells whether it is within the tolerances.
        """
        tgt = as_array(target, "target", (3,))
        if q0 is None:
            lim = self.joint_limits
            q0 = np.where(np.isfinite(lim).all(axis=1), lim.mean(axis=1), 0.0)
        if orientation is None:
            if rest is not None:
                raise ValueError("rest needs an orientation target; for a position, use ik_posture")
            q, reached, residual, iterations = self._core.ik(
                tuple(tgt),
                self._q(q0),
                float(tolerance),
                as_count(max_iterations, "max_iterations", 1, MAX_IK_ITERATIONS),
                float(damping),
                as_count(restarts, "restarts", 0, MAX_IK_RESTARTS),
            )
            return IKResult(q, bool(reached), float(residual), int(iterations))
        quat = as_array(orientation, "orientation", (4,))
        q, reached, residual, angle, iterations = self._core.ik_pose(
            (float(tgt[0]), float(tgt[1]), float(tgt[2])),
            (float(quat[0]), float(quat[1]), float(quat[2]), float(quat[3])),
            self._q(q0),
            None if rest is None else self._q(rest),
            float(tolerance),
            float(angle_tolerance),
            float(orientation_weight),
            float(gain),
            as_count(max_iterations, "max_iterations", 1, MAX_IK_ITERATIONS),
            float(damping),
            as_count(restarts, "restarts", 0, MAX_IK_RESTARTS),
        )
        return IKResult(q, bool(reached), float(residual), int(iterations), float(angle))

    def ik_path(
        self,
        positions: ArrayLike,
        orientations: ArrayLike | None = None,
        q0: ArrayLike | None = None,
        rest: ArrayLike | None = None,
        max_jump: float = 0.5,
        **options: Any,
    ) -> Float:
        """Joint angles that follow a hand path, sample by sample.

        The first sample is solved from ``q0`` (with the restarts of
        :meth:`ik`), every later one from the previous solution without
        restarts, so that the joints move continuously on one branch.

        Parameters
        ----------
        positions : (n, 3) array_like
            The hand point along the path, metres.
        orientations : (n, 4) array_like, optional
            The hand frame's quaternions ``(x, y, z, w)``; without them only
            the position is followed (with ``rest``: by :meth:`ik_posture`).
        q0, rest : (dof,) array_like, optional
            The first solve's start, and the posture the redundancy settles toward.
        max_jump : float
            The largest change (rad or m) of a joint between two samples: a
            larger one means the solution flipped to another branch.
        **options
            Passed to :meth:`ik` (tolerance, angle_tolerance, ...).

        Returns
        -------
        (n, dof) ndarray

        Raises
        ------
        ValueError
            Naming the sample the arm cannot reach, or where it would jump.
        """
        p = as_array(positions, "positions", (None, 3))
        quats = None if orientations is None else as_array(orientations, "orientations", (len(p), 4))
        out = np.empty((len(p), self.dof))
        q = None if q0 is None else self._q(q0)
        for i in range(len(p)):
            more = {} if i == 0 else {"restarts": 0}
            if quats is None and rest is not None:
                seed = q if q is not None else self._q(rest)
                res = self.ik_posture(p[i], seed, rest, **{k: v for k, v in options.items() if k != "restarts"})
            else:
                res = self.ik(p[i], q, orientation=None if quats is None else quats[i], rest=rest, **{**options, **more})
            if not res.reached:
                angle = "" if res.angle_residual is None else f", {res.angle_residual:.3g} rad in orientation"
                raise ValueError(
                    f"sample {i}: the hand cannot reach {p[i].tolist()}"
                    + ("" if quats is None else f" with orientation {quats[i].tolist()}")
                    + f" ({1000 * res.residual:.3g} mm away{angle})"
                )
            if i and np.abs(res.q - out[i - 1]).max() > max_jump:
                j = int(np.argmax(np.abs(res.q - out[i - 1])))
                raise ValueError(
                    f"sample {i}: joint {self.joint_names[j]} would jump by {res.q[j] - out[i - 1, j]:.3g} "
                    f"(more than max_jump = {max_jump}): the path leaves the arm's branch (a singularity or a limit)"
                )
            out[i] = q = res.q
        return out

    def ik_posture(
        self,
        target: ArrayLike,
        q0: ArrayLike,
        rest: ArrayLike,
        gain: float = _IKP["gain"],
        tolerance: float = _IKP["tolerance"],
        max_iterations: int = _IKP["max_iterations"],
        damping: float = _IKP["damping"],
    ) -> IKResult:
        """IK that resolves the arm's redundancy toward the posture ``rest``:
        resolved-rate steps ``dq = J+ e + (I - J+ J) gain (rest - q)`` from
        ``q0``. Seeded with the previous sample of a hand path, it follows the
        path smoothly on one branch of the arm."""
        tgt = as_array(target, "target", (3,))
        q, reached, residual, iterations = self._core.ik_posture(
            tuple(tgt),
            self._q(q0),
            self._q(rest),
            float(gain),
            float(tolerance),
            as_count(max_iterations, "max_iterations", 1, MAX_IK_ITERATIONS),
            float(damping),
        )
        return IKResult(q, bool(reached), float(residual), int(iterations))

    # -- collision -----------------------------------------------------------
    def in_collision(self, q: ArrayLike, scene: Scene) -> bool | np.ndarray:
        """Whether a link touches an obstacle; a bool array for ``(M, dof)``."""
        arr = np.asarray(q, dtype=np.float64)
        out = self._core.in_collision(self._qs(arr), _scene(scene))
        return bool(out[0]) if arr.ndim == 1 else out

    def distance(self, q: ArrayLike, scene: Scene) -> float | np.ndarray:
        """Smallest link-obstacle distance (0 in contact); an array for ``(M, dof)``."""
        arr = np.asarray(q, dtype=np.float64)
        out = self._core.distance(self._qs(arr), _scene(scene))
        return float(out[0]) if arr.ndim == 1 else out

    def link_distances(self, qs: ArrayLike, scene: Scene) -> Float:
        """The distance of every tested link (:attr:`collision_links`) to
        every obstacle, each link's nearest shape, 0 in contact: an array
        ``(M, n_links, n_obstacles)`` for ``(M, dof)`` configurations."""
        return self._core.link_distances(self._qs(qs), _scene(scene))

    def hand_in_forbidden(self, q: ArrayLike, scene: Scene) -> bool | np.ndarray:
        """Whether the hand point is inside a forbidden volume."""
        arr = np.asarray(q, dtype=np.float64)
        out = self._core.hand_in_forbidden(self._qs(arr), _scene(scene))
        return bool(out[0]) if arr.ndim == 1 else out

    def touches(self, q: ArrayLike, scene: Scene) -> list[tuple[str, str]]:
        """The ``(link, obstacle)`` pairs in contact at ``q``."""
        return list(self._core.touches(self._q(q), _scene(scene)))

    def __repr__(self) -> str:
        return f"Robot({self.name!r}, dof={self.dof}, joints={self.joint_names})"


def quaternion_pose(pose: ArrayLike) -> tuple[Float, Float]:
    """A 4 x 4 homogeneous pose as its translation and its rotation's unit
    quaternion ``(x, y, z, w)``, ``w >= 0`` (SciPy's conversion)."""
    from scipy.spatial.transform import Rotation

    T = np.asarray(pose, dtype=float)
    q = Rotation.from_matrix(T[:3, :3]).as_quat()
    return T[:3, 3].copy(), q if q[3] >= 0 else -q


def _scene(scene: Scene) -> _core.Scene:
    if not isinstance(scene, Scene):
        raise ValueError(f"scene must be a reachrl.Scene, got {type(scene).__name__}")
    return scene._core
