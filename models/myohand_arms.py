"""Recompute the MyoHand index-finger moment arms that mjfinger/data/moment_arms.toml holds.

    python models/myohand_arms.py [--myo-sim PATH]

MyoHand 0.1.7 (MyoHub/myo_sim, Apache-2.0): models/myohand/ holds its two hand files,
verbatim from commit 2cef885 (hand/assets/myohand_assets.xml and myohand_body.xml, with
the licence); --myo-sim PATH reads them from a checkout of myo_sim instead. The script
wraps them as hand/myohand.xml does (without its scene), drops the mesh geoms and
textures (kinematics and tendons unchanged), and prints as TOML -dL/dq [mm] of the seven
index tendons (mjfinger's names: FDS2 -> FDS, FDP2 -> FDP, EDC2 -> EC, EIP -> EI, RI2 ->
RI, UI_UB2 -> UI, LU_RB2 -> LU), + = flexion / adduction, each joint swept alone from
the default posture:
- [myohand.mp_flex], [myohand.pip], [myohand.dip]: flexion, 0-90 deg (DIP 0-80);
- [myohand.mp_add]: MP ab/adduction at the straight finger, over MyoHand's own range
  (+-15 deg). Sign: mjfinger's adduction (+ = toward the middle finger, as
  docs/interface.md defines it) is MyoHand's `mcp2_abduction` reversed - checked here
  from the geometry, not assumed: a positive `mcp2_abduction` must move the index tip
  away from the middle finger's proximal phalanx (the script stops if it does not);
- [myohand.mp_add_over_flexion]: the same arm at adduction 0 as the MP flexes, about
  MyoHand's own abduction axis, which comes after its flexion and turns with the
  proximal phalanx - as the evidence model's does (its MP hinges in MyoHand's order,
  flexion first: mjfinger/model/routing.py);
- [myohand.mp_add_flexed]: the same, about an axis held in the metacarpal, as the Table
  2 models' ab/adduction hinge is (proximal to their flexion hinge). A hinge on MyoHand's
  abduction axis is put first in the proximal phalanx's body, where flexion does not
  turn it, and swept. At MP 0 the two axes coincide (the first row of both tables equals
  [myohand.mp_add] at 0).
- [myohand.mp_add_segment]: for each tendon whose path runs one straight segment from a
  site in the metacarpal to the proximal phalanx, across both MP hinges: where its ends
  lie along the bone from the abduction axis at the default posture (u_P, u_D [mm], +
  distal), and the slope of the ab/adduction arm such a segment gives, -u_P u_D / (u_D -
  u_P) [mm/rad], to set beside [myohand.mp_add]'s (docs/moment_arms.md, the flexors'
  ab/adduction miss).
Central differences of 1e-5 rad (truncation ~1e-10 mm). tests/test_evidence_arms.py runs
this and compares its output with moment_arms.toml.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import mujoco
import numpy as np

VENDORED = Path(__file__).resolve().parent / "myohand"
TENDONS = {"FDS": "FDS2", "FDP": "FDP2", "EC": "EDC2", "EI": "EIP", "RI": "RI2", "UI": "UI_UB2", "LU": "LU_RB2"}
FLEXION_LINE = '<joint axis="0.995013 0.09975 0" name="mcp2_flexion"'
FIXED_HINGE = '<joint axis="-0.054999 0.085899 0.994785" name="mcp2_abd_fixed" pos="0 0 0" range="-0.5 0.5"/>'
WRAPPER = ('<mujoco model="MyoHand_v0.1.7"><include file="myohand_assets.xml"/><compiler meshdir=".." texturedir=".."/>'
           '<worldbody><include file="myohand_body.xml"/></worldbody></mujoco>')
FLEXION_SWEEPS = {"mp_flex": ("mcp2_flexion", 90), "pip": ("pm2_flexion", 90), "dip": ("md2_flexion", 80)}
STEP = 1e-5


def fail(message: str) -> None:
    """One error line, exit 2 (bad input)."""
    print(f"error: {message}", file=sys.stderr)
    raise SystemExit(2)


def load(files: Path) -> mujoco.MjModel:
    """MyoHand with a metacarpal-held copy of its abduction hinge (module doc), meshes dropped.
    files: the folder holding myohand_assets.xml and myohand_body.xml."""
    assets, body = files / "myohand_assets.xml", files / "myohand_body.xml"
    if not assets.is_file() or not body.is_file():
        fail(f"{files}: expected myohand_assets.xml and myohand_body.xml (MyoHub/myo_sim hand/assets)")
    text = body.read_text()
    if text.count(FLEXION_LINE) != 1:
        fail(f"{body}: the mcp2_flexion joint line differs from commit 2cef885's")
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        (root / "myohand_assets.xml").write_text(assets.read_text())
        (root / "myohand_body.xml").write_text(text.replace(FLEXION_LINE, FIXED_HINGE + FLEXION_LINE))
        (root / "myohand.xml").write_text(WRAPPER)
        spec = mujoco.MjSpec.from_file(str(root / "myohand.xml"))
        for g in list(spec.geoms):
            if g.type == mujoco.mjtGeom.mjGEOM_MESH:
                spec.delete(g)
        for mat in spec.materials:
            mat.textures = [""] * len(mat.textures)
        for item in [*spec.meshes, *spec.textures]:
            spec.delete(item)
        return spec.compile()


class Arms:
    """-dL/dq [mm] of the seven index tendons in one MyoHand model."""

    def __init__(self, model: mujoco.MjModel):
        self.m, self.d = model, mujoco.MjData(model)
        self.tid = [model.tendon(f"{t}_tendon").id for t in TENDONS.values()]

    def pose(self, **q: float) -> None:
        self.d.qpos[:] = 0.0
        for name, value in q.items():
            self.d.qpos[self.m.joint(name).qposadr[0]] = value
        mujoco.mj_forward(self.m, self.d)

    def dL(self, joint: str, **q: float) -> np.ndarray:
        """dL/d(joint) [mm] (7,) at the posture q (rad, other joints 0)."""
        at = q.get(joint, 0.0)
        self.pose(**{**q, joint: at + STEP})
        up = self.d.ten_length[self.tid].copy()
        self.pose(**{**q, joint: at - STEP})
        return (up - self.d.ten_length[self.tid]) / (2 * STEP) * 1e3

    def body(self, name: str) -> np.ndarray:
        return self.d.xpos[self.m.body(name).id].copy()


def tables(arms: Arms) -> dict[str, tuple[str, np.ndarray, np.ndarray]]:
    """TOML table name -> (angle key, angles [deg] (A,), arms [mm] (A, 7)) (module doc)."""
    out = {}
    for joint, (name, top) in FLEXION_SWEEPS.items():
        deg = np.arange(0, top + 1, 10)
        out[f"myohand.{joint}"] = ("angle_deg", deg, np.array([-arms.dL(name, **{name: np.radians(a)}) for a in deg]))
    add = np.arange(-15, 16, 5)
    # mjfinger's adduction theta = -abduction, and W = dE/dtheta = -dL/dtheta = +dL/d(abduction)
    out["myohand.mp_add"] = ("angle_deg", add, np.array([arms.dL("mcp2_abduction", mcp2_abduction=-np.radians(a))
                                                         for a in add]))
    flex = np.arange(0, 91, 10)
    out["myohand.mp_add_over_flexion"] = ("mp_flex_deg", flex, np.array([arms.dL("mcp2_abduction",
                                                                                  mcp2_flexion=np.radians(f))
                                                                         for f in flex]))
    out["myohand.mp_add_flexed"] = ("mp_flex_deg", flex, np.array([arms.dL("mcp2_abd_fixed", mcp2_flexion=np.radians(f))
                                                                   for f in flex]))
    return out


def segment_ends(arms: Arms) -> dict[str, tuple[float, float, float]]:
    """Tendon -> (u_P, u_D [mm], -u_P u_D / (u_D - u_P) [mm/rad]) of its straight segment from
    a site in the metacarpal to the first path point in the proximal phalanx, at the default
    posture (module doc). A path that leaves the metacarpal from a wrap's tangent point (FDP2,
    RI2) is left out: that end slides as the joint turns, so the formula does not apply."""
    m, d = arms.m, arms.d
    arms.pose()
    j = m.joint("mcp2_abduction").id
    anchor, axis = d.xanchor[j].copy(), d.xaxis[j] / np.linalg.norm(d.xaxis[j])
    along = arms.body("midph2") - anchor
    along -= axis * (along @ axis)
    along /= np.linalg.norm(along)
    meta, prox = m.body("secondmc").id, m.body("proxph2").id
    out = {}
    for t, tid in zip(TENDONS, arms.tid):
        sites = iter(m.wrap_objid[k] for k in range(m.tendon_adr[tid], m.tendon_adr[tid] + m.tendon_num[tid])
                     if m.wrap_type[k] == mujoco.mjtWrap.mjWRAP_SITE)
        adr, num = d.ten_wrapadr[tid], d.ten_wrapnum[tid]
        objs, points = d.wrap_obj.ravel()[adr : adr + num], d.wrap_xpos.reshape(-1, 3)[adr : adr + num]
        # the body each path point is fixed in: a site's, or the wrapping geom's for a tangent point
        bodies = [m.site_bodyid[next(sites)] if obj < 0 else m.geom_bodyid[obj] for obj in objs]
        for k in range(num - 1):
            if bodies[k] == meta and bodies[k + 1] == prox and objs[k] < 0:  # from a site: fixed ends
                u_p, u_d = ((points[i] - anchor) @ along * 1e3 for i in (k, k + 1))
                out[t] = (float(u_p), float(u_d), float(-u_p * u_d / (u_d - u_p)))
    return out


def check_sign(arms: Arms) -> None:
    """A positive mcp2_abduction moves the index tip away from the middle finger (module doc)."""
    arms.pose()
    base, middle, tip0 = arms.body("proxph2"), arms.body("proxph3"), arms.body("distph2")
    axis = (tip0 - base) / np.linalg.norm(tip0 - base)
    toward = (middle - base) - axis * ((middle - base) @ axis)
    arms.pose(mcp2_abduction=1e-3)
    if (arms.body("distph2") - tip0) @ toward >= 0:
        print("error: MyoHand's +mcp2_abduction does not move the index tip away from the middle finger", file=sys.stderr)
        raise SystemExit(1)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--myo-sim", type=Path, help="a checkout of MyoHub/myo_sim (default: the files in models/myohand/)")
    args = ap.parse_args(argv)
    if args.myo_sim is not None and not (args.myo_sim / "hand" / "assets").is_dir():
        fail(f"--myo-sim {args.myo_sim}: expected a checkout of MyoHub/myo_sim (with hand/assets/)")
    arms = Arms(load(VENDORED if args.myo_sim is None else args.myo_sim / "hand" / "assets"))
    check_sign(arms)
    fmt = lambda rows: "[" + ", ".join(f"{v:.3f}" for v in rows) + "]"
    blocks = []
    for name, (key, deg, W) in tables(arms).items():
        lines = [f"[{name}]", f"{key} = [{', '.join(str(int(a)) for a in deg)}]"]
        lines += [f"{t} = {fmt(W[:, i] + 0.0)}" for i, t in enumerate(TENDONS)]  # + 0.0: no "-0.000"
        blocks.append("\n".join(lines))
    ends = segment_ends(arms)
    blocks.append("\n".join(["[myohand.mp_add_segment]", "quantity = [\"u_P_mm\", \"u_D_mm\", \"slope_mm_per_rad\"]"]
                            + [f"{t} = {fmt(v)}" for t, v in ends.items()]))
    print("\n\n".join(blocks))
    return 0


if __name__ == "__main__":
    sys.exit(main())
