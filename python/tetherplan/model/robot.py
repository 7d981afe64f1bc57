"""tp.Robot: a URDF plus its robot description, with FK, IK and Jacobians
computed by the C++ core."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import _core
from ..errors import TaskError
from ..geometry import checks as check
from .allowed_collisions import adjacent_pairs
from .description import RobotDescription, load_description, resolve_description_path

IK_DEFAULTS = dict(
    max_attempts=100,
    max_iterations=40,
    position_tolerance=1e-5,
    rotation_tolerance=1e-4,
    time_limit=0.0,
)


class Robot:
    """A dual-arm (or any multi-arm) robot. Load it with ``Robot.load``."""

    def __init__(self, description: RobotDescription):
        self.description = description
        try:
            self._model = _core.RobotModel.from_urdf_file(str(description.urdf_path))
        except ValueError as exc:
            raise TaskError(str(exc)) from exc
        self._check_links_and_joints()
        self._check_joint_roles()
        self._sampled_allowed = self._read_allowed_collisions()
        for name, arm in description.arms.items():
            try:
                self._model.add_arm(name, arm.base_link, arm.tcp_link)
            except ValueError as exc:
                raise TaskError(f"{description.path}: arms.{name}: {exc}") from exc
            chain_joints = tuple(self._model.arm_joint_names(name))
            if chain_joints != arm.joints:
                raise TaskError(
                    f"{description.path}: arms.{name}.joints: the chain {arm.base_link} -> "
                    f"{arm.tcp_link} has joints {list(chain_joints)}, the description lists "
                    f"{list(arm.joints)}"
                )
            lo, hi = self._model.arm_urdf_limits(name)
            # The margin is an angle: continuous joints have no stops to keep
            # away from and prismatic joints are in metres, so both keep
            # their URDF range.
            angular = np.array([not (self._model.joint_info(j).continuous or
                                     self._model.joint_info(j).prismatic) for j in arm.joints])
            margin = description.planning_limit_margin
            lo_p, hi_p = lo + margin * angular, hi - margin * angular
            if np.any(lo_p > hi_p):
                j = int(np.argmax(lo_p > hi_p))
                raise TaskError(
                    f"{description.path}: planning_limit_margin: {margin} leaves no range for "
                    f"joint {arm.joints[j]} (URDF limits [{lo[j]}, {hi[j]}])"
                )
            self._model.set_planning_limits(name, lo_p, hi_p)
            home = np.asarray(arm.home)
            outside = (home < lo_p - 1e-12) | (home > hi_p + 1e-12)
            if outside.any():
                j = int(np.argmax(outside))
                raise TaskError(
                    f"{description.path}: home.{name}[{j}]: {home[j]} is outside the planning "
                    f"limits [{lo_p[j]:.6f}, {hi_p[j]:.6f}] of joint {arm.joints[j]}"
                )
        for joint, value in description.fixed_joints.items():
            try:
                self._model.set_joint_position(joint, value)
            except ValueError as exc:
                raise TaskError(f"{description.path}: fixed_joints.{joint}: {exc}") from exc
        # Fingers are not planned; they are held open so that collision
        # checks see the widest hand.
        for name, arm in description.arms.items():
            for joint in arm.gripper.joints if arm.gripper else ():
                try:
                    self._model.set_joint_position(joint, self._model.joint_info(joint).upper)
                except ValueError as exc:
                    raise TaskError(f"{description.path}: gripper.{name}.joints: {exc}") from exc

    def _check_links_and_joints(self) -> None:
        d = self.description
        for name, arm in d.arms.items():
            links = [("base_link", arm.base_link), ("tcp_link", arm.tcp_link)]
            if arm.gripper:
                links += [("finger_links", l) for l in arm.gripper.finger_links]
                links += [("body_links", l) for l in arm.gripper.body_links]
            for key, link in links:
                if not self._model.has_link(link):
                    where = f"arms.{name}.{key}" if key in ("base_link", "tcp_link") else f"gripper.{name}.{key}"
                    raise TaskError(
                        f"{d.path}: {where}: link {link!r} is not in the URDF {d.urdf_path}"
                    )
        movable = set(self._model.movable_joint_names())
        for joint in d.fixed_joints:
            if joint not in movable:
                raise TaskError(
                    f"{d.path}: fixed_joints.{joint}: no movable joint of that name in the URDF"
                )

    def _read_allowed_collisions(self) -> list[tuple[str, str]]:
        d = self.description
        raw = d.extra.get("allowed_collisions", []) or []
        if not isinstance(raw, list):
            raise TaskError(f"{d.path}: allowed_collisions: expected a list of [link, link, reason]")
        pairs = []
        for i, entry in enumerate(raw):
            if not isinstance(entry, list) or len(entry) < 2 or not all(isinstance(x, str) for x in entry[:2]):
                raise TaskError(f"{d.path}: allowed_collisions[{i}]: expected [link, link, reason], got {entry!r}")
            for link in entry[:2]:
                if not self._model.has_link(link):
                    raise TaskError(f"{d.path}: allowed_collisions[{i}]: link {link!r} is not in the URDF")
            pairs.append((entry[0], entry[1]))
        return pairs

    def _check_joint_roles(self) -> None:
        """A joint is planned by one arm, or held fixed, or a finger: never two
        of these, or the arms would disagree about where the links are."""
        d = self.description
        owner: dict[str, str] = {}
        for joint in d.fixed_joints:
            owner[joint] = "fixed_joints"
        for name, arm in d.arms.items():
            chain = self._chain_joints(arm.base_link, arm.tcp_link)
            roles = [(j, f"arms.{name}") for j in chain]
            roles += [(j, f"gripper.{name}.joints") for j in (arm.gripper.joints if arm.gripper else ())]
            for joint, role in roles:
                if joint in owner and owner[joint] != role:
                    raise TaskError(f"{d.path}: {role}: joint {joint} is also in {owner[joint]}")
                owner[joint] = role

    def _chain_joints(self, base: str, tip: str) -> list[str]:
        joints, link = [], tip
        movable = set(self._model.movable_joint_names())
        by_child = {self._model.joint_info(j).child_link: j for j in self._model.joint_names()}
        while link != base and link in by_child:
            joint = by_child[link]
            if joint in movable:
                joints.append(joint)
            link = self._model.joint_info(joint).parent_link
        return joints[::-1]

    @classmethod
    def load(cls, name_or_path: str | Path = "nextage") -> "Robot":
        """A built-in robot by name ("nextage") or a robot description YAML path."""
        if not isinstance(name_or_path, (str, Path)):
            raise TaskError(f"robot: expected a built-in robot name or a description path, got {name_or_path!r}")
        return cls(load_description(resolve_description_path(name_or_path)))

    # -- description -----------------------------------------------------
    @property
    def name(self) -> str:
        return self.description.name

    @property
    def urdf_path(self) -> str:
        return str(self.description.urdf_path)

    @property
    def core(self):
        """The compiled robot model (tetherplan._core.RobotModel) that the
        scene and the batched queries are built on."""
        return self._model

    @property
    def arms(self) -> tuple[str, ...]:
        return tuple(self.description.arms)

    def _arm(self, arm: str):
        try:
            return self.description.arms[arm]
        except (KeyError, TypeError):
            raise ValueError(f"arm: unknown arm {arm!r}; this robot has {list(self.arms)}") from None

    def dof(self, arm: str) -> int:
        return len(self._arm(arm).joints)

    def joint_names(self, arm: str) -> list[str]:
        return list(self._arm(arm).joints)

    def limits(self, arm: str) -> tuple[np.ndarray, np.ndarray]:
        """Planning limits (URDF limits shrunk by the description's margin)."""
        self._arm(arm)
        lo, hi = self._model.arm_limits(arm)
        return np.array(lo), np.array(hi)

    def urdf_limits(self, arm: str) -> tuple[np.ndarray, np.ndarray]:
        self._arm(arm)
        lo, hi = self._model.arm_urdf_limits(arm)
        return np.array(lo), np.array(hi)

    def tcp_link(self, arm: str) -> str:
        return self._arm(arm).tcp_link

    def base_link(self, arm: str) -> str:
        return self._arm(arm).base_link

    def home(self, arm: str) -> np.ndarray:
        return np.array(self._arm(arm).home)

    def gripper(self, arm: str):
        return self._arm(arm).gripper

    @property
    def fixed_joints(self) -> dict[str, float]:
        return dict(self.description.fixed_joints)

    def allowed_collisions(self) -> list[tuple[str, str]]:
        """Link pairs never checked against each other: the adjacent pairs
        plus the description's sampled `allowed_collisions`."""
        pairs = set(adjacent_pairs(self))
        for a, b in self._sampled_allowed:
            pairs.add(tuple(sorted((a, b))))
        return sorted(pairs)

    @property
    def link_names(self) -> list[str]:
        return list(self._model.link_names())

    # -- kinematics ------------------------------------------------------
    def fk(self, arm: str, q) -> np.ndarray:
        """4x4 pose of the arm's TCP link in the world frame."""
        q = check.joint_vector(q, self.dof(arm), "q")
        return self._model.fk(arm, q)

    def fk_batch(self, arm: str, qs) -> np.ndarray:
        """(N, dof) -> (N, 4, 4) TCP poses, in one call."""
        qs = check.joint_matrix(qs, self.dof(arm), "qs")
        return self._model.fk_batch(arm, qs)

    def jacobian(self, arm: str, q) -> np.ndarray:
        """6 x dof geometric Jacobian of the TCP in the world frame
        (rows: linear velocity, then angular velocity)."""
        q = check.joint_vector(q, self.dof(arm), "q")
        return self._model.jacobian(arm, q)

    def manipulability(self, arm: str, q, penalized: bool = False) -> float:
        """Yoshikawa's sqrt(det(J J^T)); with ``penalized`` times the
        joint-limit penalty of docs/kinematics.md."""
        q = check.joint_vector(q, self.dof(arm), "q")
        return float(self._model.manipulability(arm, q, bool(penalized)))

    def manipulability_batch(self, arm: str, qs, penalized: bool = False) -> np.ndarray:
        """(N,) manipulability of (N, dof) configurations in one core call."""
        qs = check.joint_matrix(qs, self.dof(arm), "qs")
        return np.asarray(self._model.manipulability_batch(arm, qs, bool(penalized)))

    def full_configuration(self, q_by_arm: dict[str, np.ndarray] | None = None,
                           joint_values: dict[str, float] | None = None) -> np.ndarray:
        """The vector of every movable URDF joint: fixed joints at their
        description values (or `joint_values`, e.g. a finger opening), arms
        at ``q_by_arm`` (home when omitted)."""
        names = self._model.movable_joint_names()
        q_full = np.array(self._model.joint_positions(), dtype=float)
        index = {n: i for i, n in enumerate(names)}
        for joint, value in (joint_values or {}).items():
            if joint not in index:
                raise ValueError(f"joint_values: no movable joint named {joint!r}")
            q_full[index[joint]] = float(value)
        q_by_arm = dict(q_by_arm or {})
        for arm in q_by_arm:
            self._arm(arm)
        for arm in self.arms:
            q = check.joint_vector(q_by_arm.get(arm, self.home(arm)), self.dof(arm), f"q_by_arm[{arm!r}]")
            for joint, value in zip(self.joint_names(arm), q):
                q_full[index[joint]] = value
        return q_full

    def link_poses(self, q_by_arm: dict[str, np.ndarray] | None = None,
                   joint_values: dict[str, float] | None = None) -> dict[str, np.ndarray]:
        """World pose of every URDF link for the given arm configurations."""
        poses = self._model.link_poses(self.full_configuration(q_by_arm, joint_values))
        return dict(zip(self._model.link_names(), poses))

    def ik(self, arm: str, pose, seed=None, rng_seed: int = 0, **options) -> np.ndarray | None:
        """Joint configuration (inside the planning limits) whose TCP reaches
        ``pose`` within 1e-5 m and 1e-4 rad, or None. With ``seed`` the
        solution nearest the seed wins. Deterministic for a given rng_seed."""
        q, _ = self.ik_with_info(arm, pose, seed=seed, rng_seed=rng_seed, **options)
        return q

    def ik_with_info(self, arm: str, pose, seed=None, rng_seed: int = 0, **options):
        dof = self.dof(arm)
        pose = check.pose(pose, "pose")
        if seed is not None:
            seed = check.joint_vector(seed, dof, "seed")
        return self._model.ik(arm, pose, seed, rng_seed_value(rng_seed), **ik_options(options))

    def ik_batch(self, arm: str, poses, seeds=None, rng_seed: int = 0, **options) -> np.ndarray:
        """(N, 4, 4) poses -> (N, dof) configurations, NaN rows where IK failed.
        One C++ call with the GIL released. ``seeds`` is one configuration for
        all poses or an (N, dof) array."""
        dof = self.dof(arm)
        poses = check.pose_stack(poses, "poses")
        if seeds is not None:
            seeds = (check.joint_vector(seeds, dof, "seeds") if np.ndim(seeds) == 1
                     else check.joint_matrix(seeds, dof, "seeds"))
            if seeds.ndim == 2 and seeds.shape[0] != poses.shape[0]:
                raise ValueError(f"seeds: expected {poses.shape[0]} rows (one per pose), got {seeds.shape[0]}")
        return self._model.ik_batch(arm, poses, seeds, rng_seed_value(rng_seed), **ik_options(options)).q

    def __repr__(self) -> str:
        return f"Robot({self.name!r}, urdf={self.urdf_path!r}, arms={self.arms})"


def rng_seed_value(value) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not 0 <= value < 2**64:
        raise ValueError(f"rng_seed: expected an integer in [0, 2**64), got {value!r}")
    return int(value)


def ik_options(options: dict) -> dict:
    unknown = set(options) - set(IK_DEFAULTS)
    if unknown:
        hint = " (the batch seeds argument is 'seeds')" if "seed" in unknown else ""
        raise ValueError(f"unknown IK option(s) {sorted(unknown)}; known: {sorted(IK_DEFAULTS)}{hint}")
    merged = {**IK_DEFAULTS, **options}
    for key in ("max_attempts", "max_iterations"):
        v = merged[key]
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not 1 <= v < 2**31:
            raise ValueError(f"{key}: expected an integer >= 1, got {v!r}")
        merged[key] = int(v)
    for key in ("position_tolerance", "rotation_tolerance", "time_limit"):
        v = merged[key]
        if isinstance(v, bool) or not isinstance(v, (int, float, np.floating)) or not np.isfinite(v) or v < 0 \
                or (v == 0 and key != "time_limit"):
            raise ValueError(f"{key}: expected a {'non-negative' if key == 'time_limit' else 'positive'} number, got {v!r}")
        merged[key] = float(v)
    return merged
