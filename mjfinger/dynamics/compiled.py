"""The inverse-dynamics pass's frame loop in C: the same MuJoCo calls as the Python loop
of mjfinger.dynamics.inverse.record_motion, without Python between them.

Per frame the Python loop adds setting the state and copying the results - the ID
stage runs at 0.72 of a bare C loop of mj_inverse with it, 0.89 with this one - and for
the joint reactions five more MuJoCo calls and a numpy reduction of the paths, 2.3x
slower than here (benchmarks/peers-2026-12-18.json). This loop makes the very
calls in the very order - set qpos, qvel, qacc; mj_inverse; copy qfrc_inverse,
qfrc_passive, the tendon lengths and sparse Jacobian values, the load point and its
mj_jac; for the joint reactions mj_rnePostConstraint, mj_objectAcceleration of the four
segment bodies and the wrap paths - so its arrays are bit-identical to the Python
loop's (tests/test_compiled_loop.py compares them with np.array_equal). For the
reactions it also reduces each frame's paths to the pulls per newton of tension
(mjfinger.dynamics.reactions.ReactionSolver._unit_pulls, summed in the same order).

It is built on first use with the system C compiler against the headers and library
of the installed mujoco wheel, into the user's cache folder (keyed by mujoco's version
and this source), and loaded with ctypes, which releases the GIL during the call.
Without a compiler, headers or a writable cache - or with MJFINGER_COMPILED_LOOP=0 -
the Python loop runs instead; `loop_status()` says which, and why, and summary.json
records it (inverse_dynamics.loop).
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
import hashlib
import os
import shutil
import subprocess
from pathlib import Path

import mujoco
import numpy as np

from mjfinger.core.assets import cache_dir

ENV_SWITCH = "MJFINGER_COMPILED_LOOP"
"""Environment variable: '0' runs the Python loop (for comparison and debugging)."""

_SOURCE = r"""
#include <math.h>
#include <string.h>
#include <mujoco/mujoco.h>

/* Net force on each segment group (distal, middle, proximal) per newton of each tendon's
   tension, (ntendon, 3, 3), from the current paths: as ReactionSolver._unit_pulls, in its
   order of summation (each piece i -> i+1 of a path adds its unit vector to the group of
   its first point and, summed apart, to that of its second; the difference). Returns 1
   when the paths' sites are not the model's (the layout the site bodies describe). */
static int unit_pulls(const mjModel* m, const mjData* d, mjtNum* P, const int* site_bodies, int nsite,
                      const int* group_index) {
  int site_k = 0;
  for (int t = 0; t < m->ntendon; t++) {
    mjtNum pos[4][3] = {{0}}, neg[4][3] = {{0}};
    int adr = d->ten_wrapadr[t], num = d->ten_wrapnum[t], gprev = 3;
    for (int j = 0; j < num; j++) {
      int w = adr + j, obj = d->wrap_obj[w], body = -1;
      if (obj == -1) {
        if (site_k >= nsite) return 1;
        body = site_bodies[site_k++];
      } else if (obj >= 0) {
        body = m->geom_bodyid[obj];
      }
      int g = body >= 0 ? group_index[body] : 3;
      if (g < 0) g = 3;
      if (j > 0) {
        const mjtNum* a = d->wrap_xpos + 3 * (w - 1);
        const mjtNum* b = d->wrap_xpos + 3 * w;
        mjtNum e[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
        mjtNum L = sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
        if (L > 1e-12) {
          mjtNum r = 1.0 / L;
          for (int c = 0; c < 3; c++) {
            pos[gprev][c] += e[c] * r;
            neg[g][c] += e[c] * r;
          }
        }
      }
      gprev = g;
    }
    for (int g = 0; g < 3; g++)
      for (int c = 0; c < 3; c++) P[(t * 3 + g) * 3 + c] = pos[g][c] - neg[g][c];
  }
  return site_k == nsite ? 0 : 1;
}

/* n frames of mj_inverse; every output pointer may be NULL (not recorded) except
   qfrc, len, tenJ and point. States (n, nv) in MuJoCo's DOF order (nq == nv). */
int mjf_record(const mjModel* m, mjData* d, int n,
               const mjtNum* q, const mjtNum* v, const mjtNum* a,
               mjtNum* qfrc, mjtNum* passive, mjtNum* len, mjtNum* tenJ, int nJ,
               mjtNum* point, int point_is_geom, int point_id,
               mjtNum* jacp, mjtNum* jacr, mjtNum* jacr_scratch, int body,
               mjtNum* acc, const int* acc_bodies, int nacc,
               int* wobj, mjtNum* wxpos, int* wnum,
               mjtNum* pulls, const int* site_bodies, int nsite, const int* group_index) {
  int nv = m->nv, nt = m->ntendon, nw = m->nwrap;
  for (int k = 0; k < n; k++) {
    mju_copy(d->qpos, q + (size_t)k * nv, nv);
    mju_copy(d->qvel, v + (size_t)k * nv, nv);
    mju_copy(d->qacc, a + (size_t)k * nv, nv);
    mj_inverse(m, d);
    mju_copy(qfrc + (size_t)k * nv, d->qfrc_inverse, nv);
    if (passive) mju_copy(passive + (size_t)k * nv, d->qfrc_passive, nv);
    mju_copy(len + (size_t)k * nt, d->ten_length, nt);
    mju_copy(tenJ + (size_t)k * nJ, d->ten_J, nJ);
    const mjtNum* p = point_is_geom ? d->geom_xpos + 3 * point_id : d->site_xpos + 3 * point_id;
    mju_copy(point + (size_t)k * 3, p, 3);
    if (jacp)
      mj_jac(m, d, jacp + (size_t)k * 3 * nv, jacr ? jacr + (size_t)k * 3 * nv : jacr_scratch, p, body);
    if (acc) {
      mj_rnePostConstraint(m, d);
      for (int i = 0; i < nacc; i++)
        mj_objectAcceleration(m, d, mjOBJ_BODY, acc_bodies[i], acc + ((size_t)k * nacc + i) * 6, 0);
      memcpy(wobj + (size_t)k * 2 * nw, d->wrap_obj, sizeof(int) * 2 * nw);
      mju_copy(wxpos + (size_t)k * 6 * nw, d->wrap_xpos, 6 * nw);
      memcpy(wnum + (size_t)k * nt, d->ten_wrapnum, sizeof(int) * nt);
    }
    if (pulls && unit_pulls(m, d, pulls + (size_t)k * nt * 9, site_bodies, nsite, group_index)) return 1;
  }
  return 0;
}
"""

_FLAGS = ("-O2", "-ffp-contract=off", "-shared", "-fPIC")  # no fused multiply-add: sums round as numpy's elementwise ones

_state: dict[str, str] = {}


def _toolchain() -> tuple[str, Path, Path] | str:
    """(the C compiler, the mujoco wheel's folder, its library) to build against, or why
    there is none."""
    root = Path(mujoco.__file__).parent
    header = root / "include" / "mujoco" / "mujoco.h"
    libs = sorted(root.glob("libmujoco.so*")) or sorted(root.glob("libmujoco*.dylib"))
    cc = shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc")
    if cc is None:
        return "no C compiler found"
    if not header.is_file() or not libs:
        return "the mujoco wheel has no C headers or library"
    return cc, root, libs[0]


def build_library(source: str, lib: Path) -> str | None:
    """Compile the C `source` against the installed mujoco (its headers and library, the
    flags above) into the shared library `lib`, atomically: a process beside this one sees
    the whole library or none. None when built, else why not; OSError when lib's folder
    cannot be written. (benchmarks/bench_peers.py builds its C loop here too.)"""
    tools = _toolchain()
    if isinstance(tools, str):
        return tools
    cc, root, libmujoco = tools
    src = lib.with_name(f"{lib.stem}.{os.getpid()}.c")
    tmp = lib.with_name(f"{lib.name}.{os.getpid()}.tmp")
    src.write_text(source)
    try:
        built = subprocess.run([cc, *_FLAGS, "-o", str(tmp), str(src), f"-I{root / 'include'}", str(libmujoco),
                                f"-Wl,-rpath,{root}"], capture_output=True, text=True, timeout=120)
    except subprocess.TimeoutExpired:
        return "the C compiler did not finish in 120 s"
    finally:
        src.unlink(missing_ok=True)
    if built.returncode != 0:
        tmp.unlink(missing_ok=True)
        last = (built.stderr.strip().splitlines() or [f"exit {built.returncode}"])[-1]
        return f"the C loop did not build: {last[:160]}"
    os.replace(tmp, lib)
    return None


def _build(*, retry: bool = True) -> tuple[ctypes.CDLL | None, str]:
    """(the loaded library, 'compiled') or (None, why the Python loop runs). A cached
    library that does not load (damaged) is built again, once."""
    if os.environ.get(ENV_SWITCH, "1") == "0":
        return None, f"python ({ENV_SWITCH}=0)"
    tools = _toolchain()
    if isinstance(tools, str):
        return None, f"python ({tools})"
    key = hashlib.sha256((mujoco.__version__ + " ".join(_FLAGS) + _SOURCE).encode()).hexdigest()[:16]
    folder = cache_dir()
    lib = folder / f"inverse-loop-{mujoco.__version__}-{key}.so"
    cached = lib.is_file()
    if not cached:
        try:
            folder.mkdir(parents=True, exist_ok=True)
            why = build_library(_SOURCE, lib)
        except OSError as exc:
            return None, f"python (the cache folder {folder} is not writable: {exc.strerror})"
        if why is not None:
            return None, f"python ({why})"
    try:
        loaded = ctypes.CDLL(str(lib))
    except OSError as exc:
        if cached and retry:  # a damaged library in the cache: build it again
            with contextlib.suppress(OSError):
                lib.unlink()
            return _build(retry=False)
        return None, f"python (the built C loop does not load: {exc})"
    fn = loaded.mjf_record
    fn.restype = ctypes.c_int
    P, I = ctypes.c_void_p, ctypes.c_int
    fn.argtypes = [P, P, I, P, P, P, P, P, P, P, I, P, I, I, P, P, P, I, P, P, I, P, P, P, P, P, I, P]
    return loaded, "compiled"


@functools.cache
def _library() -> ctypes.CDLL | None:
    lib, why = _build()
    _state["status"] = why
    return lib


def loop_status() -> str:
    """'compiled', or 'python (why)': which frame loop record_motion runs."""
    _library()
    return _state["status"]


def _ptr(x: np.ndarray | None) -> int | None:
    return None if x is None else x.ctypes.data


def record(model: mujoco.MjModel, data: mujoco.MjData, q: np.ndarray, v: np.ndarray, a: np.ndarray, out: dict,
           *, point_is_geom: bool, point_id: int, body: int, acc_bodies: list[int] | None = None,
           site_bodies: np.ndarray | None = None, group_index: np.ndarray | None = None) -> bool:
    """Run the C loop over the frames of q, v, a [(T, nv) C-contiguous float64, MuJoCo's
    DOF order] into the preallocated C-contiguous arrays of `out`: 'qfrc', 'len', 'tenJ',
    'point' (required), 'passive', 'jacp', 'jacr', and with acc_bodies 'acc', 'wobj' (int32),
    'wxpos', 'wnum' (int32) and 'pulls' (T, ntendon, 3, 3) - shapes as MotionRecord and
    PathRecord give them; the pulls need the paths' site bodies in path order and each
    body's segment group (ReactionSolver.path_layout). False (nothing written) when the C
    loop is unavailable or an array does not have the layout it writes: the caller then
    runs the Python loop. RuntimeError when the paths' sites are not the model's."""
    lib = _library()
    if lib is None:
        return False
    n = len(q)
    arrays = [q, v, a] + [x for x in out.values() if x is not None]
    if not all(x.flags.c_contiguous for x in arrays) or not all(x.dtype == np.float64 for x in (q, v, a)):
        return False
    if any(out.get(k) is not None and out[k].dtype != np.int32 for k in ("wobj", "wnum")):
        return False
    if acc_bodies is not None and (out["wobj"].size != n * 2 * model.nwrap or out["wxpos"].size != n * 6 * model.nwrap):
        return False
    pulls = out.get("pulls")
    if pulls is not None and (pulls.shape != (n, model.ntendon, 3, 3) or site_bodies is None or group_index is None):
        return False
    bodies = np.asarray(acc_bodies or [], dtype=np.int32)
    sites = np.ascontiguousarray(site_bodies if site_bodies is not None else [], dtype=np.int32)
    groups = np.ascontiguousarray(group_index if group_index is not None else [], dtype=np.int32)
    scratch = np.zeros(3 * model.nv)
    bad = lib.mjf_record(model._address, data._address, n, _ptr(q), _ptr(v), _ptr(a), _ptr(out["qfrc"]),
                         _ptr(out.get("passive")), _ptr(out["len"]), _ptr(out["tenJ"]), out["tenJ"].shape[1],
                         _ptr(out["point"]), int(point_is_geom), point_id, _ptr(out.get("jacp")), _ptr(out.get("jacr")),
                         _ptr(scratch), body, _ptr(out.get("acc")) if acc_bodies is not None else None, _ptr(bodies),
                         len(bodies), _ptr(out.get("wobj")), _ptr(out.get("wxpos")), _ptr(out.get("wnum")), _ptr(pulls),
                         _ptr(sites), len(sites), _ptr(groups))
    if bad:
        raise RuntimeError("tendon path layout differs from the model's sites")
    return True
