"""Parameters of the built-in robots, with their sources.

The URDF files in ``models/urdf/`` are written from this table by :func:`write_urdfs`
(``python -c "from planner.robots.catalog import write_urdfs; write_urdfs('models/urdf')"``); a test checks that the committed files match it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from .._atomic import write_atomic
from .chain import serial_chain


@dataclass(frozen=True)
class Link:
    """One rigid link of a serial chain."""

    mass: float
    """[kg]"""
    length: float
    """Joint to next joint [m]."""
    com: float
    """Joint to center of mass, along the link [m]."""
    inertia: float
    """About the center of mass, about the joint axis [kg m^2]."""


@dataclass(frozen=True)
class BuiltinRobot:
    """A built-in robot: a serial chain from a seed, with its actuation and gravity."""

    name: str
    description: str
    source: str
    links: tuple[Link, ...]
    passive: tuple[int, ...]
    """Passive joints by number (1 = base joint)."""
    planar: bool
    """Horizontal plane (joint axes parallel to gravity) instead of vertical."""
    gravity: float
    """Gravity magnitude [m/s^2] the source uses (irrelevant for planar robots)."""
    carriages: tuple[float, ...] = ()
    """Masses [kg] of the prismatic x (and y) carriages under the links (see :func:`serial_chain`);
    the joints count them first."""

    @property
    def urdf_file(self) -> str:
        return f"{self.name}.urdf"

    def urdf(self) -> str:
        links = self.links
        return serial_chain(
            len(links),
            masses=[link.mass for link in links],
            lengths=[link.length for link in links],
            coms=[link.com for link in links],
            inertias=[link.inertia for link in links],
            passive=self.passive,
            planar=self.planar,
            name=self.name,
            source=f"{self.source}. {self.description}",
            carriages=self.carriages,
        )

    def book_coefficients(self, g: float | None = None) -> dict[str, float]:
        """Two-link coefficients a1..a5 of book (2.17) [kg m^2, kg m^2, kg m^2, J, J]."""
        if len(self.links) != 2:
            raise ValueError("book coefficients a1..a5 are defined for two-link robots")
        (m1, l1, c1, j1), (m2, _l2, c2, j2) = ((k.mass, k.length, k.com, k.inertia) for k in self.links)
        g = self.gravity if g is None else g
        return {
            "a1": m1 * c1**2 + m2 * l1**2 + j1,
            "a2": m2 * c2**2 + j2,
            "a3": m2 * l1 * c2,
            "a4": (m1 * c1 + m2 * l1) * g,
            "a5": m2 * c2 * g,
        }


def _rod(mass: float, length: float) -> Link:
    """A uniform rod: COM at the middle, J = m L^2 / 12."""
    return Link(mass, length, length / 2, mass * length**2 / 12)


_FOUR_LINK = (
    Link(1.250, 0.340, 0.170, 0.0121),
    Link(5.686, 0.290, 0.145, 0.0398),
    Link(2.162, 0.520, 0.260, 0.0487),
    Link(1.120, 0.540, 0.270, 0.0272),
)
"""Book Table 3.4 (the UTGR's links with link 1 of 1.250 kg instead of 1.258, and a fourth link)."""

BUILTIN: dict[str, BuiltinRobot] = {
    r.name: r
    for r in [
        BuiltinRobot(
            name="spong_acrobot",
            description="Spong's Acrobot, vertical, joint 1 passive, q = 0 straight up",
            source="book Table 3.1 (Acrobot row)",
            links=(Link(1.00, 1.00, 0.50, 8.33e-2), Link(1.00, 2.00, 1.00, 0.33)),
            passive=(1,),
            planar=False,
            gravity=9.8,
        ),
        BuiltinRobot(
            name="book_pendubot",
            description=(
                "the book's Pendubot as printed, vertical, joint 2 passive; the row is internally "
                "inconsistent (gives E0 = 4.12 J, not the printed 13.35 J), see models/README.md"
            ),
            source="book Table 3.1 (Pendubot row)",
            links=(Link(0.39, 0.20, 0.10, 4.23e-2), Link(1.59, 0.08, 0.04, 7.11e-2)),
            passive=(2,),
            planar=False,
            gravity=9.8,
        ),
        BuiltinRobot(
            name="book_acrobot_3_2",
            description="the small Acrobot of the rewinding method, vertical, joint 1 passive",
            source="book Table 3.2",
            links=(Link(0.105, 0.109, 0.073, 1.0396e-4), Link(0.080, 0.215, 0.1075, 3.0817e-4)),
            passive=(1,),
            planar=False,
            gravity=9.8,
        ),
        BuiltinRobot(
            name="book_utgr",
            description=(
                "the three-link gymnast robot (UTGR), vertical, joint 1 passive (the hands on the bar), "
                "joints 2 and 3 actuated"
            ),
            source="book Table 3.3, section 3.3",
            links=(
                Link(1.258, 0.34, 0.17, 0.0121),
                Link(5.686, 0.29, 0.145, 0.0398),
                Link(2.162, 0.52, 0.26, 0.0487),
            ),
            passive=(1,),
            planar=False,
            gravity=9.8,
        ),
        *(
            BuiltinRobot(
                name=f"book_four_link_passive{p}",
                description=(
                    f"the four-link vertical arm of section 3.4, joint {p} passive ({case}), "
                    "the others actuated"
                ),
                source=f"book Table 3.4, section 3.4 ({case})",
                links=_FOUR_LINK,
                passive=(p,),
                planar=False,
                gravity=9.81,
            )
            for p, case in ((1, "case 1"), (3, "case 2"))
        ),
        BuiltinRobot(
            name="planar_acrobot",
            description="planar Acrobot in a horizontal plane, joint 1 passive",
            source="book (4.61), section 4.2",
            links=(Link(1.0, 1.0, 0.5, 0.083), Link(1.0, 1.0, 0.5, 0.083)),
            passive=(1,),
            planar=True,
            gravity=0.0,
        ),
        BuiltinRobot(
            name="planar_paa",
            description="planar three-link PAA in a horizontal plane, joint 1 passive",
            source="book Table 4.1, section 4.3 (J = m L^2/12, Lc = L/2)",
            links=(Link(0.8, 0.8, 0.4, 0.04267), Link(1.2, 1.2, 0.6, 0.144), Link(1.0, 1.0, 0.5, 0.08333)),
            passive=(1,),
            planar=True,
            gravity=0.0,
        ),
        BuiltinRobot(
            name="planar_pa3",
            description=(
                "planar four-link PA^3 in a horizontal plane, joint 1 passive; four uniform 1 kg, 0.75 m "
                "rods (parameters chosen by planner: the book's 4.4 gives none in the file)"
            ),
            source="book section 4.4 (n = 4); parameters: planner's choice",
            links=(_rod(1.0, 0.75), _rod(1.0, 0.75), _rod(1.0, 0.75), _rod(1.0, 0.75)),
            passive=(1,),
            planar=True,
            gravity=0.0,
        ),
        BuiltinRobot(
            name="seed003_arm",
            description="gravity-free two-link arm, joint 1 active, joint 2 passive (with a brake)",
            source="seed 003, Table 1",
            links=(Link(0.994, 0.262, 0.108, 0.0270), Link(0.932, 0.464, 0.237, 0.0322)),
            passive=(2,),
            planar=True,
            gravity=0.0,
        ),
        BuiltinRobot(
            name="seed002_3r",
            description=(
                "3R arm in a horizontal plane, joints 1 and 2 active, joint 3 passive; link 3 a uniform "
                "1 kg, 1 m rod (center of percussion 2/3 m from joint 3); links 1 and 2 (1.5 m, masses "
                "not given by the seed) chosen as uniform 2 kg rods"
            ),
            source="seed 002, Table 1 (link 1 and 2 masses: planner's choice)",
            links=(_rod(2.0, 1.5), _rod(2.0, 1.5), _rod(1.0, 1.0)),
            passive=(3,),
            planar=True,
            gravity=0.0,
        ),
        BuiltinRobot(
            name="seed001_ppr",
            description=(
                "PPR arm in a horizontal plane: two actuated prismatic joints (x, then y, carriages of "
                "1 kg), a passive revolute joint carrying a 1 kg link with its COM 1 m from the joint "
                "(I3 = 0: the seed gives none; zero reproduces its printed chained-form states)"
            ),
            source="seed 001, section 2.2 (m1 = m2 = m3 = 1 kg, l = 1 m; I3 inferred)",
            links=(Link(1.0, 1.0, 1.0, 0.0),),
            passive=(3,),
            planar=True,
            gravity=0.0,
            carriages=(1.0, 1.0),
        ),
        BuiltinRobot(
            name="seed001_icebot",
            description=(
                "icebot: three equal bars (1 kg, 1 m, COM at the middle, J = m L^2/6) joined end to end "
                "by two actuated revolute joints, floating freely in a horizontal plane: the free end "
                "of bar 1 on massless passive x and y carriages, bar 1's angle a passive joint (the "
                "seed's theta), then the joint angles psi1, psi2"
            ),
            source=(
                "seed 001, section 3.2 (three equal bars; m = 1 kg and L = 1 m assumed, J = m L^2/6 "
                "inferred: it gives the seed's momentum function s2)"
            ),
            links=(Link(1.0, 1.0, 0.5, 1.0 / 6.0),) * 3,
            passive=(1, 2, 3),
            planar=True,
            gravity=0.0,
            carriages=(0.0, 0.0),
        ),
        BuiltinRobot(
            name="single_link",
            description=(
                "one uniform 1 kg, 1 m rod on an actuated joint, vertical, q = 0 straight up: the link "
                "of book Fig. 2.14 / (2.43), rigid here (a problem file's robot.flexible adds the "
                "motor and the spring); the book gives no numbers"
            ),
            source="book (2.43) and Fig. 2.14; parameters: planner's choice",
            links=(_rod(1.0, 1.0),),
            passive=(),
            planar=False,
            gravity=9.81,
        ),
        BuiltinRobot(
            name="inertia_wheel_pendulum",
            description=(
                "inertia-wheel pendulum, vertical: a 0.2 kg, 0.3 m rod (passive joint 1) carrying "
                "a 0.3 kg disc of radius 0.1 m (J = m r^2/2) on an actuated axle at its tip; "
                "parameters chosen by planner (the book gives none), model (2.11)"
            ),
            source="book (2.11); parameters: planner's choice",
            links=(_rod(0.2, 0.3), Link(0.3, 0.0, 0.0, 0.5 * 0.3 * 0.1**2)),
            passive=(1,),
            planar=False,
            gravity=9.81,
        ),
    ]
}


def write_urdfs(directory: str | Path) -> list[Path]:
    """Write every built-in robot's URDF into ``directory``; return the paths."""
    directory = Path(directory)
    paths = []
    for robot in BUILTIN.values():
        paths.append(write_atomic(directory / robot.urdf_file, robot.urdf()))
    return paths
