"""The routes under another MuJoCo: tendon lengths and moment arms of both MJCF models
over the range-of-motion grid (7^4 postures), saved per engine version and compared.

    python models/engine_check.py save GRID.npz          # under each MuJoCo version
    python models/engine_check.py compare A.npz B.npz [--json OUT.json]

models/fingerprint.json is the check every load makes (a few postures, 1e-6 m); this is
the wider one behind the version pin in pyproject.toml (models/README.md).
"""

import argparse
import datetime
import json
import sys

import mujoco
import numpy as np

from mjfinger.model.finger import Finger
from mjfinger.output.opensim_export import rom_grid


def save(path: str) -> None:
    arrays = {}
    for source in ("mujoco", "fixed"):
        finger = Finger.load(source)
        lengths, arms = [], []
        for q in rom_grid(finger.model):
            finger.set_posture(q)
            lengths.append(finger.data.ten_length.copy())
            arms.append(-finger.tendon_jacobian())
        arrays[f"{source}_length_m"], arrays[f"{source}_arm_m"] = np.array(lengths), np.array(arms)
    np.savez(path, mujoco_version=mujoco.__version__, **arrays)
    print(f"saved {path} (MuJoCo {mujoco.__version__})")


def compare(a_path: str, b_path: str, out: str | None) -> None:
    a, b = np.load(a_path), np.load(b_path)
    report = {"date": datetime.date.today().isoformat(), "versions": [str(a["mujoco_version"]), str(b["mujoco_version"])],
              "postures": int(a["mujoco_length_m"].shape[0]),
              "max_difference_m": {k: float(np.max(np.abs(a[k] - b[k]))) for k in a.files if k != "mujoco_version"}}
    text = json.dumps(report, indent=1)
    print(text)
    if out:
        with open(out, "w") as f:
            f.write(text + "\n")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("save")
    s.add_argument("path")
    c = sub.add_parser("compare")
    c.add_argument("a")
    c.add_argument("b")
    c.add_argument("--json")
    args = ap.parse_args()
    save(args.path) if args.cmd == "save" else compare(args.a, args.b, args.json)
    sys.exit(0)
