"""The Crazyflie 2.x quadrotor: physical parameters, flight limits and our URDF.

Every number is a physical fact with a source:

* [CF2X] gym-pybullet-drones, ``gym_pybullet_drones/assets/cf2x.urdf`` (utiasDSL,
  commit 19f3a9d) and ``cf2p.urdf``: mass 0.027 kg, arm 0.0397 m, kf = 3.16e-10 N/rpm^2,
  km = 7.94e-12 N m/rpm^2, thrust-to-weight 2.25, inertia diag(1.4e-5, 1.4e-5,
  2.17e-5) kg m^2, max speed 30 km/h, propeller radius 2.31348e-2 m, rotors on the
  diagonals of an "X": ``prop0`` at (+a, -a), ``prop1`` (-a, -a), ``prop2`` (-a, +a),
  ``prop3`` (+a, +a) with a = 0.028 m ~ arm/sqrt 2, and the yaw reaction torque
  ``-t0 + t1 - t2 + t3`` (``BaseAviary._physics``); the aerodynamic coefficients
  ``gnd_eff_coeff`` 11.36859, ``drag_coeff_xy`` 9.1785e-7, ``drag_coeff_z`` 10.311e-7
  N s/(m rad) and ``dw_coeff_1..3`` 2267.18, 0.16, -0.11 (used by
  ``BaseAviary._groundEffect``, ``_drag`` and ``_downwash``). The paper (Burns et al.,
  "A Case Study in Recovery of Drones using Discrete-Event Systems", arXiv 2604.21740,
  Sec. IV-C) flies its drones in gym-pybullet-drones, whose default drone model is this one.
* [Förster15] J. Förster, "System Identification of the Crazyflie 2.0 Nano
  Quadrocopter", BSc thesis, ETH Zürich, 2015: the source the URDF cites for kf, km and
  the inertia (thrust and drag torque proportional to rpm^2).
* [CFDOC] Bitcraze, "Crazyflie 2.X coordinate system" (bitcraze.io/documentation/
  system/platform/cf2-coordinate-system): body frame x forward, y left, z up.
* [CFFW] Bitcraze crazyflie-firmware, ``src/modules/src/power_distribution_quadrotor.c``
  (``powerDistributionForceTorque``, commit 2a18fc2): motor forces
  m1 = T - r - p - y, m2 = T - r + p + y, m3 = T + r + p - y, m4 = T + r - p + y for a
  roll torque r, pitch torque p and yaw torque y. With the body frame of [CFDOC] this
  puts M1 front-right, M2 rear-right, M3 rear-left, M4 front-left and makes M2 and M4
  react with +z torque (they spin clockwise seen from above) and M1 and M3 with -z
  (counter-clockwise) -- the same as [CF2X]'s prop0..prop3 and its yaw torque. Our
  rotor i is motor M(i+1).
* [Bitcraze] Bitcraze, "PWM to thrust" investigation (wiki.bitcraze.io/misc:
  investigations:thrust): a Crazyflie 2.0 with 4 motors at ~15 900 rpm lifts ~24 g,
  i.e. kf ~ 2.4e-10 N/rpm^2 per motor, the same order as [Förster15].

The maximum motor speed is not measured but derived, as gym-pybullet-drones does:
4 kf rpm_max^2 = thrust2weight * m g, i.e. rpm_max = sqrt(2.25 * 0.027 * 9.8 / (4 *
3.16e-10)) = 21 702 rpm (hover: 14 468 rpm).

This module is standard-library only, so parameters can be validated (and the CLI can
report bad ones) without loading NumPy.
"""

from __future__ import annotations

import hashlib
import math
import os
import stat
import tempfile
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from swarmdes.des.errors import ModelError

__all__ = [
    "ParameterError",
    "CrazyflieParams",
    "FlightLimits",
    "Effects",
    "EFFECTS",
    "check_positive",
    "urdf_text",
    "write_urdf",
]


class ParameterError(ModelError):
    """A physical parameter is out of range; ``str(err)`` is one line naming it and its value."""


def check_positive(name: str, value: float) -> float:
    """Return ``value`` as float if finite and > 0, else raise :class:`ParameterError`."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name}={value!r} is not a number") from None
    if not math.isfinite(x) or x <= 0.0:
        raise ParameterError(f"{name}={value!r} must be a positive finite number")
    return x


@dataclass(frozen=True)
class CrazyflieParams:
    """Rigid-body and rotor parameters of a Crazyflie 2.x in the "X" configuration.

    Units: SI (kg, m, s, N), rotor speeds in revolutions per minute (rpm), as in [CF2X].
    Rotor ``i`` is the Crazyflie's motor M(i+1) [CFFW]: it sits at ``rotor_positions[i]``
    (body frame, x forward, y left, z up [CFDOC]), pushes ``kf * rpm_i**2`` along body +z
    and reacts with ``spin_directions[i] * km * rpm_i**2`` about body +z (+1: the rotor
    spins clockwise seen from above; M1 and M3 counter-clockwise, M2 and M4 clockwise).

    The aerodynamic coefficients are those of [CF2X]; which effects act is chosen by
    :class:`Effects`.
    """

    mass: float = 0.027  # kg [CF2X]
    arm: float = 0.0397  # m, centre of mass to rotor axis [CF2X]
    kf: float = 3.16e-10  # N/rpm^2, thrust coefficient [CF2X], [Förster15]
    km: float = 7.94e-12  # N m/rpm^2, drag-torque coefficient [CF2X], [Förster15]
    thrust_to_weight: float = 2.25  # max total thrust / weight [CF2X]
    ixx: float = 1.4e-5  # kg m^2 [CF2X], [Förster15]
    iyy: float = 1.4e-5  # kg m^2 [CF2X], [Förster15]
    izz: float = 2.17e-5  # kg m^2 [CF2X], [Förster15]
    gravity: float = 9.8  # m/s^2, the value gym-pybullet-drones uses
    prop_radius: float = 2.31348e-2  # m [CF2X] (cf2p.urdf)
    max_speed_kmh: float = 30.0  # km/h, rated top speed [CF2X] (cf2p.urdf)
    collision_radius: float = 0.06  # m, bounding cylinder [CF2X]
    collision_height: float = 0.025  # m [CF2X]
    spin_directions: tuple[int, int, int, int] = field(default=(-1, 1, -1, 1))  # [CFFW]
    ground_effect_coeff: float = 11.36859  # [CF2X] gnd_eff_coeff
    drag_coeff_xy: float = 9.1785e-7  # N s/(m rad) per unit of summed rotor rate [CF2X]
    drag_coeff_z: float = 10.311e-7  # N s/(m rad) [CF2X]
    downwash_coeff_1: float = 2267.18  # N, peak scale [CF2X] dw_coeff_1
    downwash_coeff_2: float = 0.16  # width growth with height, 1 [CF2X] dw_coeff_2
    downwash_coeff_3: float = -0.11  # m, width offset [CF2X] dw_coeff_3

    def __post_init__(self) -> None:
        for name in (
            "mass",
            "arm",
            "kf",
            "km",
            "thrust_to_weight",
            "ixx",
            "iyy",
            "izz",
            "gravity",
            "prop_radius",
            "max_speed_kmh",
            "collision_radius",
            "collision_height",
            "ground_effect_coeff",
            "drag_coeff_xy",
            "drag_coeff_z",
            "downwash_coeff_1",
            "downwash_coeff_2",
        ):
            object.__setattr__(self, name, check_positive(name, getattr(self, name)))
        if self.thrust_to_weight <= 1.0:
            raise ParameterError(
                f"thrust_to_weight={self.thrust_to_weight!r} must exceed 1 (the drone cannot hover)"
            )
        i = sorted((self.ixx, self.iyy, self.izz))
        if i[0] + i[1] < i[2] * (1.0 - 1e-9):
            raise ParameterError(
                f"inertia (ixx, iyy, izz)=({self.ixx}, {self.iyy}, {self.izz}) violates the "
                "triangle inequality of a rigid body"
            )
        spins = tuple(int(s) for s in self.spin_directions)
        if len(spins) != 4 or sorted(spins) != [-1, -1, 1, 1]:
            raise ParameterError(
                f"spin_directions={self.spin_directions!r} must hold two +1 and two -1"
            )
        object.__setattr__(self, "spin_directions", spins)
        d3 = float(self.downwash_coeff_3)
        if not math.isfinite(d3):
            raise ParameterError(f"downwash_coeff_3={self.downwash_coeff_3!r} must be finite")
        object.__setattr__(self, "downwash_coeff_3", d3)

    # --- derived quantities -----------------------------------------------------------
    @property
    def weight(self) -> float:
        """m g in N."""
        return self.mass * self.gravity

    @property
    def max_thrust(self) -> float:
        """Total thrust of four rotors at ``max_rpm``, N (= thrust_to_weight * m g)."""
        return self.thrust_to_weight * self.weight

    @property
    def max_rpm(self) -> float:
        """Rotor speed limit, rpm: 4 kf rpm_max^2 = max_thrust (about 21 702 rpm)."""
        return math.sqrt(self.max_thrust / (4.0 * self.kf))

    @property
    def hover_rpm(self) -> float:
        """Rotor speed at which four rotors carry the weight, rpm (about 14 468 rpm)."""
        return math.sqrt(self.weight / (4.0 * self.kf))

    @property
    def max_speed(self) -> float:
        """Rated top speed, m/s."""
        return self.max_speed_kmh / 3.6

    @property
    def yaw_coefficient(self) -> float:
        """km / kf in m: reaction torque per newton of rotor thrust."""
        return self.km / self.kf

    @property
    def rotor_positions(self) -> tuple[tuple[float, float, float], ...]:
        """Body-frame rotor centres, m, of motors M1..M4 [CFFW]: front-right, rear-right,
        rear-left, front-left (the order of [CF2X]'s prop0..prop3)."""
        d = self.arm / math.sqrt(2.0)
        return ((d, -d, 0.0), (-d, -d, 0.0), (-d, d, 0.0), (d, d, 0.0))

    def to_dict(self) -> dict[str, Any]:
        out = asdict(self)
        out["spin_directions"] = list(self.spin_directions)
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> CrazyflieParams:
        known = {f for f in cls.__dataclass_fields__}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ParameterError(f"unknown Crazyflie parameter {unknown[0]!r}")
        kwargs = dict(data)
        if "spin_directions" in kwargs:
            kwargs["spin_directions"] = tuple(kwargs["spin_directions"])
        return cls(**kwargs)


#: The aerodynamic effects the rigid-body plant can model, name -> one-line summary.
EFFECTS: dict[str, str] = {
    "drag": "rotor drag -C (sum of rotor rates) v, body frame [CF2X] (Foerster 2015)",
    "ground_effect": "extra thrust kf rpm^2 G (r / 4h)^2 per rotor near the floor [CF2X]",
    "downwash": "push down by a drone above: a (r / 4dz)^2 exp(-(dxy / b)^2 / 2) [CF2X]",
    "motor_lag": "rotor speed follows the command with first-order time constant tau",
}


@dataclass(frozen=True)
class Effects:
    """Which aerodynamic effects the rigid-body plant (PyBullet) models.

    * ``drag`` (default on): the force ``-diag(cxy, cxy, cz) * sum_i omega_i * R^T v``
      in the body frame, omega_i the rotor rates in rad/s ([CF2X] ``_drag``, after
      [Förster15]); about 0.21 m/s^2 at 1 m/s while hovering, a tenth of the default
      2 m/s^2 acceleration box.
    * ``ground_effect`` (default on): each rotor's thrust grows by
      ``kf rpm^2 * G * (r / (4 h))^2`` at rotor height ``h`` above the floor (clipped
      below as [CF2X] does), after the analytical model in G. Shi et al., "Neural
      Lander", ICRA 2019; at most +27 % (below 3.8 cm), +1 % at 0.2 m, +0.04 % at 1 m.
    * ``downwash`` (default off): a drone ``dz > 0`` below another, ``dxy`` aside,
      is pushed down by ``c1 (r / (4 dz))^2 exp(-(dxy / (c2 dz + c3))^2 / 2)`` N
      ([CF2X] ``_downwash``, from experiments at UTIAS DSL). It is an impulse-like
      force near the axis of the drone above, so it stays opt-in.
    * ``motor_time_constant`` (s, default 0 = off): the rotor speeds follow the
      commanded ones through a first-order lag, integrated exactly over each step.
      No source above gives a Crazyflie value; identify one (e.g. J. Eschmann et al.,
      "Data-Driven System Identification of Quadrotors Subject to Motor Delays",
      arXiv 2404.07837) and set it.

    The kinematic backend models none of them (it is the point mass of the paper's
    discrete analysis), so the kinematic Table I does not depend on these settings; the
    ``twin`` backend realises commands with the drag linearised at hover (and the
    identified inner-loop lag), the part of the rigid body's response that matters at
    the mission's scale (docs/simulation.md, "The rigid body's twin").
    """

    drag: bool = True
    ground_effect: bool = True
    downwash: bool = False
    motor_time_constant: float = 0.0

    def __post_init__(self) -> None:
        for name in ("drag", "ground_effect", "downwash"):
            if not isinstance(getattr(self, name), bool):
                raise ParameterError(f"effect {name}={getattr(self, name)!r} must be true or false")
        tau = self.motor_time_constant
        try:
            tau = float(tau)
        except (TypeError, ValueError):
            raise ParameterError(f"motor_time_constant={tau!r} is not a number") from None
        if not math.isfinite(tau) or tau < 0.0:
            raise ParameterError(f"motor_time_constant={tau!r} s must be >= 0")
        object.__setattr__(self, "motor_time_constant", tau)

    @classmethod
    def none(cls) -> Effects:
        """The ideal rigid body: no drag, ground effect, downwash or motor lag."""
        return cls(drag=False, ground_effect=False, downwash=False, motor_time_constant=0.0)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Effects:
        unknown = sorted(set(data) - set(cls.__dataclass_fields__))
        if unknown:
            raise ParameterError(f"unknown effect {unknown[0]!r}")
        return cls(**data)


@dataclass(frozen=True)
class FlightLimits:
    """Translational limits both controllers and the kinematic plant respect.

    Boxes per axis (x, y share the horizontal limits); accelerations exclude gravity, so
    ``max_accel_up`` is the climb acceleration on top of hovering. Defaults are gentle
    indoor values for a Crazyflie-class drone (1 m/s, 2 m/s^2, 30 degree tilt), well
    inside the envelope :meth:`validate` checks.
    """

    max_speed_xy: float = 1.0  # m/s
    max_speed_z: float = 0.5  # m/s
    max_accel_xy: float = 2.0  # m/s^2
    max_accel_up: float = 2.0  # m/s^2
    max_accel_down: float = 2.0  # m/s^2
    max_tilt: float = math.radians(30.0)  # rad
    # Fraction of the maximum total thrust that translation may use; the rest stays
    # available to the attitude loop so that it can still steer at full acceleration.
    thrust_margin: float = 0.85

    def __post_init__(self) -> None:
        for name in (
            "max_speed_xy",
            "max_speed_z",
            "max_accel_xy",
            "max_accel_up",
            "max_accel_down",
            "max_tilt",
            "thrust_margin",
        ):
            object.__setattr__(self, name, check_positive(name, getattr(self, name)))
        if self.max_tilt >= math.pi / 2:
            raise ParameterError(f"max_tilt={self.max_tilt!r} rad must be below pi/2")
        if self.thrust_margin > 1.0:
            raise ParameterError(f"thrust_margin={self.thrust_margin!r} must be in (0, 1]")

    def validate(self, params: CrazyflieParams) -> FlightLimits:
        """Check the limits against what the airframe can do; return ``self``.

        Raises :class:`ParameterError` (one line, naming the parameter) if a speed exceeds
        the rated top speed, if the downward acceleration exceeds gravity (rotors cannot
        pull down), if the worst-case commanded acceleration (the corner of the box)
        needs more than ``thrust_margin`` of the maximum thrust, or if the horizontal
        acceleration needs more tilt than ``max_tilt`` in level flight.
        """
        vmax = params.max_speed
        for name in ("max_speed_xy", "max_speed_z"):
            v = getattr(self, name)
            if v > vmax:
                raise ParameterError(
                    f"{name}={v!r} m/s exceeds the rated top speed {vmax:.3g} m/s "
                    f"({params.max_speed_kmh:g} km/h)"
                )
        g = params.gravity
        if self.max_accel_down >= g:
            raise ParameterError(
                f"max_accel_down={self.max_accel_down!r} m/s^2 must be below gravity "
                f"{g:g} m/s^2 (rotors cannot push the drone down)"
            )
        # Worst corner of the acceleration box: both horizontal axes and climb at once.
        need = params.mass * math.hypot(math.sqrt(2.0) * self.max_accel_xy, g + self.max_accel_up)
        have = self.thrust_margin * params.max_thrust
        if need > have:
            raise ParameterError(
                f"max_accel_xy={self.max_accel_xy!r}, max_accel_up={self.max_accel_up!r} m/s^2 "
                f"need {need:.4g} N of thrust but only {have:.4g} N is available "
                f"(thrust_margin {self.thrust_margin:g} of {params.max_thrust:.4g} N)"
            )
        tilt = math.atan2(math.sqrt(2.0) * self.max_accel_xy, g)
        if tilt > self.max_tilt:
            raise ParameterError(
                f"max_accel_xy={self.max_accel_xy!r} m/s^2 needs {math.degrees(tilt):.1f} deg "
                f"of tilt, more than max_tilt={math.degrees(self.max_tilt):.1f} deg"
            )
        return self

    def to_dict(self) -> dict[str, float]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> FlightLimits:
        unknown = sorted(set(data) - set(cls.__dataclass_fields__))
        if unknown:
            raise ParameterError(f"unknown flight limit {unknown[0]!r}")
        return cls(**data)


# --- URDF ------------------------------------------------------------------------------


def _f(x: float) -> str:
    return f"{x:.9g}"


def urdf_text(params: CrazyflieParams | None = None, *, visual: bool = True) -> str:
    """Our URDF of a Crazyflie 2.x: one rigid link (no rotor links).

    The rotors are not separate bodies: the backend applies each rotor's thrust to the
    base link at the rotor's body-frame position, which is equivalent for a rigid
    airframe and keeps the multibody small. The visual geometry (hub, two diagonal arms,
    four rotor discs) only serves the GUI; collision is the bounding cylinder of [CF2X].
    ``visual=False`` leaves it out: a headless run loads a body in about 0.2 ms instead
    of 1.4 ms, with bitwise the same dynamics (tests/sim/test_pybullet_native.py).
    """
    p = params or CrazyflieParams()
    if not visual:
        return _strip_visuals(urdf_text(p))
    arm_len = 2.0 * p.arm
    rotors = "\n".join(
        f"""    <visual>
      <origin xyz="{_f(x)} {_f(y)} 0.006" rpy="0 0 0"/>
      <geometry><cylinder radius="{_f(p.prop_radius)}" length="0.001"/></geometry>
      <material name="{"front" if x > 0 else "rear"}"/>
    </visual>"""
        for (x, y, _z) in p.rotor_positions
    )
    return f"""<?xml version="1.0"?>
<!-- swarmdes Crazyflie 2.x model, generated by swarmdes.sim.crazyflie.urdf_text.
     Mass, inertia and geometry: gym-pybullet-drones cf2x.urdf / Foerster (2015). -->
<robot name="cf2x_swarmdes">
  <material name="body"><color rgba="0.25 0.25 0.28 1"/></material>
  <material name="front"><color rgba="0.85 0.2 0.2 0.6"/></material>
  <material name="rear"><color rgba="0.2 0.4 0.85 0.6"/></material>
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="{_f(p.mass)}"/>
      <inertia ixx="{_f(p.ixx)}" ixy="0" ixz="0" iyy="{_f(p.iyy)}" iyz="0" izz="{_f(p.izz)}"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.03 0.03 0.008"/></geometry>
      <material name="body"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.002" rpy="0 0 {_f(math.pi / 4)}"/>
      <geometry><box size="{_f(arm_len)} 0.005 0.003"/></geometry>
      <material name="body"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.002" rpy="0 0 {_f(-math.pi / 4)}"/>
      <geometry><box size="{_f(arm_len)} 0.005 0.003"/></geometry>
      <material name="body"/>
    </visual>
{rotors}
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="{_f(p.collision_radius)}" length="{_f(p.collision_height)}"/>
      </geometry>
    </collision>
  </link>
</robot>
"""


def _strip_visuals(text: str) -> str:
    """``text`` without its ``<visual>`` elements (and their lines)."""
    out: list[str] = []
    inside = False
    for line in text.splitlines(keepends=True):
        if "<visual>" in line:
            inside = True
        if not inside:
            out.append(line)
        if "</visual>" in line:
            inside = False
    return "".join(out)


#: A fresh private directory, made once per process when the usual cache is not safe.
_FALLBACK_DIR: list[Path] = []


def _private_dir(path: Path) -> bool:
    """Make ``path`` (mode 0700) if missing; True when it is a directory that only we own.

    A symlink, another user's directory or a non-directory is refused (False); a
    directory of ours with loose permissions is tightened to 0700.
    """
    try:
        os.mkdir(path, 0o700)
    except FileExistsError:
        pass
    except OSError:
        return False
    st = os.lstat(path)
    uid = os.getuid() if hasattr(os, "getuid") else st.st_uid
    if not stat.S_ISDIR(st.st_mode) or st.st_uid != uid:
        return False
    if stat.S_IMODE(st.st_mode) & 0o077:
        os.chmod(path, 0o700)
    return True


def _cache_dir() -> Path:
    """The per-user URDF cache: ``<tmp>/swarmdes-<uid>/urdf``, both levels private (0700).

    The path is predictable, so it is used only when both levels are directories owned
    by this user; otherwise a fresh ``mkdtemp`` directory (always 0700) serves the
    process.
    """
    uid = os.getuid() if hasattr(os, "getuid") else 0
    top = Path(tempfile.gettempdir()) / f"swarmdes-{uid}"
    base = top / "urdf"
    if _private_dir(top) and _private_dir(base):
        return base
    if not _FALLBACK_DIR or not _private_dir(_FALLBACK_DIR[0]):
        _FALLBACK_DIR[:] = [Path(tempfile.mkdtemp(prefix="swarmdes-urdf-"))]
    return _FALLBACK_DIR[0]


def _holds(path: Path, text: str) -> bool:
    """True when ``path`` is a regular file (not a symlink) whose content is ``text``."""
    flags = os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0)
    try:
        fd = os.open(path, flags)
    except OSError:
        return False
    with os.fdopen(fd, "rb") as fh:
        if not stat.S_ISREG(os.fstat(fh.fileno()).st_mode):
            return False
        return fh.read(len(text.encode()) + 1) == text.encode()


def write_urdf(
    params: CrazyflieParams | None = None,
    directory: str | os.PathLike[str] | None = None,
    *,
    visual: bool = True,
) -> Path:
    """Write :func:`urdf_text` to a content-addressed file and return its path.

    The default directory is a per-user cache under the system temp dir, private to
    the user (mode 0700, owned by them; otherwise a fresh private one). The file name holds a
    hash of the text, so differently parameterised drones never collide, and a file
    already there is reused only when its content is exactly the text (a symlink or an
    edited file is replaced, atomically). ``visual``: as :func:`urdf_text`.
    """
    text = urdf_text(params, visual=visual)
    digest = hashlib.sha1(text.encode()).hexdigest()[:12]
    if directory is None:
        base = _cache_dir()
    else:
        base = Path(directory)
        base.mkdir(mode=0o700, parents=True, exist_ok=True)
    path = base / f"cf2x_swarmdes_{digest}.urdf"
    if not _holds(path, text):
        fd, tmp = tempfile.mkstemp(dir=base, suffix=".urdf.tmp")
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, path)
    return path
