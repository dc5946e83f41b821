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

The same library holds the tendon-force QP's active-set rounds
(mjfinger.dynamics.tendon_qp.TrajectoryQP; `iterate_active_sets` below): per frame the
KKT solution for its active set and the checks and set changes of the numpy rounds,
and the factorisation of a set not yet factorised - in numpy each round of a batch of
frames is a dozen array operations, each a Python call, and each new set another batch.
Floating-point order differs from numpy's, so the forces agree with the numpy rounds to
the solver's tolerance, not bit for bit (tests/test_compiled_loop.py); both are checked
against OSQP's optimum (tests/test_tendon_qp.py). Where the library is not built the
numpy rounds run; summary.json records which (solver.active_set_rounds).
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

/* The active-set iterations of TrajectoryQP._iterate (mjfinger.dynamics.tendon_qp) for
   each frame of `frames` in turn: the same round (the KKT solution for the frame's set,
   from the set's [P | Q] and U0) and the same rules for changing the set. A set not in
   the table (keys sorted, rows) is factorised here, as TrajectoryQP._sets does, into the
   caller's buffers (new_keys, new_PQ, new_U0: at most cap sets; *n_new counts them), which
   the caller adds to the table. State per frame, kept between calls: act (the set's
   bits), changes, rounds. status out: 0 converged (w written); 1 the buffers are full
   (call again once they are in the table); 2 not converged in max_rounds rounds, or an
   exactly singular system (OSQP takes the frame). */
static int find_set(const long long* keys, const int* rows, int ns, long long key) {
  int lo = 0, hi = ns - 1;
  while (lo <= hi) {
    int mid = (lo + hi) / 2;
    if (keys[mid] == key) return rows[mid];
    if (keys[mid] < key) lo = mid + 1; else hi = mid - 1;
  }
  return -1;
}

/* The inverse of the KKT block of active set `set` (the rows and columns of the inactive
   inequalities cut to z_i = 0), as TrajectoryQP._sets: [P | Q] = its first nw rows
   (nw, nu) and U0 (nu, 3) = KA [h, -GX0], KA its last m columns on the active rows.
   Gauss-Jordan with partial pivoting; 1 when exactly singular. */
static int factorise(int nw, int m, const double* base, const double* h, const double* GX0, double delta,
                     long long set, double* pq, double* U) {
  int nu = nw + m;
  static __thread double K[64][64], Kinv[64][64];
  double fa[64];
  for (int j = 0; j < m; j++) fa[j] = (double)((set >> j) & 1LL);
  for (int i = 0; i < nu; i++)
    for (int j = 0; j < nu; j++) {
      double x = base[i * nu + j];
      if (i < nw && j >= nw) x *= fa[j - nw];
      if (i >= nw && j < nw) x *= fa[i - nw];
      K[i][j] = x;
      Kinv[i][j] = i == j ? 1.0 : 0.0;
    }
  for (int j = 0; j < m; j++) K[nw + j][nw + j] = fa[j] > 0.0 ? -delta : 1.0;
  for (int c = 0; c < nu; c++) {
    int p = c;
    for (int r = c + 1; r < nu; r++) if (fabs(K[r][c]) > fabs(K[p][c])) p = r;
    if (K[p][c] == 0.0) return 1;
    if (p != c)
      for (int j = 0; j < nu; j++) {
        double t = K[c][j]; K[c][j] = K[p][j]; K[p][j] = t;
        t = Kinv[c][j]; Kinv[c][j] = Kinv[p][j]; Kinv[p][j] = t;
      }
    double inv = 1.0 / K[c][c];
    for (int j = 0; j < nu; j++) { K[c][j] *= inv; Kinv[c][j] *= inv; }
    for (int r = 0; r < nu; r++) {
      if (r == c || K[r][c] == 0.0) continue;
      double f = K[r][c];
      for (int j = 0; j < nu; j++) { K[r][j] -= f * K[c][j]; Kinv[r][j] -= f * Kinv[c][j]; }
    }
  }
  for (int k = 0; k < nw; k++)
    for (int j = 0; j < nu; j++) pq[k * nu + j] = Kinv[k][j];
  for (int i = 0; i < nu; i++) {
    double a = 0.0, b = 0.0, c = 0.0;
    for (int j = 0; j < m; j++) {
      double ka = Kinv[i][nw + j] * fa[j];
      a += ka * h[j];
      b += ka * GX0[j * 2];
      c += ka * GX0[j * 2 + 1];
    }
    U[i * 3] = a;
    U[i * 3 + 1] = -b;
    U[i * 3 + 2] = -c;
  }
  return 0;
}

static int solve4(double M[4][4], double b[4]) { /* Gaussian elimination, partial pivoting */
  for (int c = 0; c < 4; c++) {
    int p = c;
    for (int r = c + 1; r < 4; r++) if (fabs(M[r][c]) > fabs(M[p][c])) p = r;
    if (M[p][c] == 0.0) return 1;
    if (p != c) {
      for (int j = 0; j < 4; j++) { double t = M[c][j]; M[c][j] = M[p][j]; M[p][j] = t; }
      double t = b[c]; b[c] = b[p]; b[p] = t;
    }
    for (int r = c + 1; r < 4; r++) {
      double f = M[r][c] / M[c][c];
      for (int j = c; j < 4; j++) M[r][j] -= f * M[c][j];
      b[r] -= f * b[c];
    }
  }
  for (int c = 3; c >= 0; c--) {
    for (int j = c + 1; j < 4; j++) b[c] -= M[c][j] * b[j];
    b[c] /= M[c][c];
  }
  return 0;
}

void mjf_active_sets(int n, const long long* frames, int nw, int m,
                     const double* At, const double* ct, const double* hz, const double* e1,
                     const double* Gz, const long long* keys, const int* rows, int ns,
                     const double* PQ, const double* U0, long long* act, long long* changes,
                     long long* rounds, const long long* alt, int multi_rounds, int max_rounds,
                     double tol, double tol_moment, double delta, double* w_out, int* status,
                     const double* base, const double* h, const double* GX0, long long* new_keys,
                     double* new_PQ, double* new_U0, int* n_new, int cap) {
  int nu = nw + m;
  double APQ[4][64], u0[64], u[64], add[64], drop[64], viol[64];
  for (int i = 0; i < n; i++) {
    long long f = frames[i];
    const double* A = At + (size_t)f * 4 * nw;
    const double* c = ct + (size_t)f * 4;
    const double* hf = hz + (size_t)f * m;
    const double* e = e1 + (size_t)f * 3;
    status[i] = 2;
    while (rounds[i] < max_rounds) {
      int g = find_set(keys, rows, ns, act[i]);
      const double *pq, *U;
      if (g >= 0) {
        pq = PQ + (size_t)g * nw * nu;
        U = U0 + (size_t)g * nu * 3;
      } else {
        int j = 0;
        while (j < *n_new && new_keys[j] != act[i]) j++;
        if (j == *n_new) {
          if (j == cap) { status[i] = 1; break; }
          if (factorise(nw, m, base, h, GX0, delta, act[i], new_PQ + (size_t)j * nw * nu, new_U0 + (size_t)j * nu * 3))
            break; /* exactly singular (never seen): OSQP */
          new_keys[j] = act[i];
          (*n_new)++;
        }
        pq = new_PQ + (size_t)j * nw * nu;
        U = new_U0 + (size_t)j * nu * 3;
      }
      rounds[i]++;
      for (int r = 0; r < 4; r++)
        for (int j = 0; j < nu; j++) {
          double s = 0.0;
          for (int k = 0; k < nw; k++) s += A[r * nw + k] * pq[k * nu + j];
          APQ[r][j] = s;
        }
      double M[4][4], lam[4];
      for (int r = 0; r < 4; r++)
        for (int s_ = 0; s_ < 4; s_++) {
          double s = 0.0;
          for (int k = 0; k < nw; k++) s += APQ[r][k] * A[s_ * nw + k];
          M[r][s_] = s + (r == s_ ? delta : 0.0);
        }
      for (int j = 0; j < nu; j++) u0[j] = U[j * 3] * e[0] + U[j * 3 + 1] * e[1] + U[j * 3 + 2] * e[2];
      for (int r = 0; r < 4; r++) {
        double s = 0.0;
        for (int k = 0; k < nw; k++) s += A[r * nw + k] * u0[k];
        lam[r] = s - c[r];
      }
      if (solve4(M, lam)) break; /* exactly singular: OSQP */
      double scale = 1.0;
      for (int j = 0; j < nu; j++) {
        u[j] = u0[j] - (lam[0] * APQ[0][j] + lam[1] * APQ[1][j] + lam[2] * APQ[2][j] + lam[3] * APQ[3][j]);
        if (j < nw && fabs(u[j]) > scale) scale = fabs(u[j]);
      }
      int any = 0, ok_active = 1;
      double tol_s = tol * scale, tol_m = tol_moment * scale, best_add = 0.0, best_drop = 0.0;
      int arg_add = -1, arg_drop = -1;
      for (int r = 0; r < m; r++) {
        double s = 0.0;
        for (int k = 0; k < nw; k++) s += Gz[r * nw + k] * u[k];
        viol[r] = s - hf[r];
        int on = (int)((act[i] >> r) & 1LL);
        add[r] = on ? 0.0 : viol[r];
        if (add[r] <= tol_s) add[r] = 0.0;
        drop[r] = on ? -u[nw + r] : 0.0;
        if (drop[r] <= tol_s) drop[r] = 0.0;
        if (on && fabs(viol[r]) > tol_m) ok_active = 0;
        if (add[r] > 0.0 || drop[r] > 0.0) any = 1;
        if (add[r] > best_add) { best_add = add[r]; arg_add = r; }
        if (drop[r] > best_drop) { best_drop = drop[r]; arg_drop = r; }
      }
      int ok_moment = 1;
      for (int r = 0; r < 4; r++) {
        double s = 0.0;
        for (int k = 0; k < nw; k++) s += A[r * nw + k] * u[k];
        if (fabs(s - c[r]) > tol_m) ok_moment = 0;
      }
      if (ok_moment && ok_active && !any) {
        for (int k = 0; k < nw; k++) w_out[(size_t)f * nw + k] = u[k];
        status[i] = 0;
        break;
      }
      long long tried = act[i], next = tried;
      if (changes[i] < multi_rounds) {
        for (int r = 0; r < m; r++) if (add[r] > 0.0 || drop[r] > 0.0) next ^= (1LL << r);
      } else if (arg_add >= 0) {
        next |= (1LL << arg_add);
      } else if (arg_drop >= 0) {
        next &= ~(1LL << arg_drop);
      } else {
        next = 0; /* only the moment equations failed: start afresh */
      }
      changes[i]++;
      if (rounds[i] == 1 && alt && alt[i] != tried) { next = alt[i]; changes[i]--; }
      act[i] = next;
    }
  }
}
"""

_FLAGS = ("-O2", "-ffp-contract=off", "-shared", "-fPIC")  # no fused multiply-add: sums round as numpy's elementwise ones

_state: dict[str, str] = {}
NEW_SETS_PER_CALL = 64  # active sets one call of the C rounds may factorise before the table takes them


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


def load_library(source: str, stem: str, declare, *, retry: bool = True) -> tuple[ctypes.CDLL | None, str]:
    """The C `source` built against the installed mujoco into the cache folder as
    `<stem>-<mujoco version>-<key>.so` (keyed by the version, the flags and the source) and
    loaded, `declare(lib)` setting its functions' types: (the library, 'compiled') or (None,
    'python (why)'). A cached library that does not load (damaged) is built again, once;
    MJFINGER_COMPILED_LOOP=0 asks for the Python loops. Every C loop of mjfinger loads here."""
    if os.environ.get(ENV_SWITCH, "1") == "0":
        return None, f"python ({ENV_SWITCH}=0)"
    tools = _toolchain()
    if isinstance(tools, str):
        return None, f"python ({tools})"
    key = hashlib.sha256((mujoco.__version__ + " ".join(_FLAGS) + source).encode()).hexdigest()[:16]
    folder = cache_dir()
    lib = folder / f"{stem}-{mujoco.__version__}-{key}.so"
    cached = lib.is_file()
    if not cached:
        try:
            folder.mkdir(parents=True, exist_ok=True)
            why = build_library(source, lib)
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
            return load_library(source, stem, declare, retry=False)
        return None, f"python (the built C loop does not load: {exc})"
    declare(loaded)
    return loaded, "compiled"


def _declare(loaded: ctypes.CDLL) -> None:
    """The argument types of the inverse-dynamics loop and the active-set rounds."""
    fn = loaded.mjf_record
    fn.restype = ctypes.c_int
    P, I = ctypes.c_void_p, ctypes.c_int
    fn.argtypes = [P, P, I, P, P, P, P, P, P, P, I, P, I, I, P, P, P, I, P, P, I, P, P, P, P, P, I, P]
    sets = loaded.mjf_active_sets
    sets.restype = None
    D = ctypes.c_double
    sets.argtypes = [I, P, I, I, P, P, P, P, P, P, P, I, P, P, P, P, P, P, I, I, D, D, D, P, P, P, P, P, P, P, P, P, I]


def _build() -> tuple[ctypes.CDLL | None, str]:
    """(the loaded library, 'compiled') or (None, why the Python loop runs)."""
    return load_library(_SOURCE, "inverse-loop", _declare)


@functools.cache
def _library() -> ctypes.CDLL | None:
    lib, why = _build()
    _state["status"] = why
    return lib


def loop_status() -> str:
    """'compiled', or 'python (why)': which frame loop record_motion runs."""
    _library()
    return _state["status"]


def rounds_status() -> str:
    """'compiled', or 'numpy (why)': where TrajectoryQP's active-set rounds run."""
    status = loop_status()
    return status if status == "compiled" else "numpy" + status[len("python"):]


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


def iterate_active_sets(qp, frames: np.ndarray, act: np.ndarray, At: np.ndarray, ct: np.ndarray, hz: np.ndarray,
                        e1: np.ndarray, w_out: np.ndarray, *, multi_rounds: int, max_rounds: int,
                        alt: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, int] | None:
    """TrajectoryQP._iterate (mjfinger.dynamics.tendon_qp) with its rounds in C: each frame
    iterated on its own, by the same round and the same rules for changing its set, until
    it converges or runs out of rounds; a set the solver's table lacks is factorised in C
    (as TrajectoryQP._sets does in numpy) and added to the table. Shapes as _iterate's:
    frames (B,) int, act (B, m) bool, At (T, 4, nw), ct (T, 4), hz (T, m), e1 (T, 3, 1),
    w_out (T, nw) written for the converged frames. Returns (final sets (B, m) bool, frames
    not converged, rounds: the most any frame took), or None when the C library is
    unavailable or the problem is larger than the C round's buffers (nw + m <= 64)."""
    lib = _library()
    m, nw = qp.m, qp.nw
    nu = nw + m
    if lib is None or nu > 64 or m > 62:
        return None
    arrays = [np.ascontiguousarray(x, dtype=np.float64) for x in (At, ct, hz, e1, qp.Gz)]
    consts = [np.ascontiguousarray(x, dtype=np.float64) for x in (qp._base, qp.h, qp._GX0_unit)]  # U0 at K = 1 (TrajectoryQP)
    bits = qp._bits
    n, cap = len(frames), NEW_SETS_PER_CALL
    state = {"frames": np.ascontiguousarray(frames, dtype=np.int64), "act": act.astype(np.int64) @ bits,
             "changes": np.zeros(n, np.int64), "rounds": np.zeros(n, np.int64), "status": np.zeros(n, np.int32),
             "alt": None if alt is None else np.ascontiguousarray(alt.astype(np.int64) @ bits)}
    new_keys, new_PQ, new_U0 = np.zeros(cap, np.int64), np.zeros((cap, nw, nu)), np.zeros((cap, nu, 3))
    n_new = np.zeros(1, np.int32)
    todo = np.arange(n)
    while len(todo):
        sub = {k: (None if v is None else np.ascontiguousarray(v[todo])) for k, v in state.items()}
        table = qp._table
        with table.lock:  # a consistent snapshot of the table (rows are only ever appended)
            keys = np.fromiter(table.index.keys(), np.int64, len(table.index))
            rows = np.fromiter(table.index.values(), np.int32, len(table.index))
            PQ, U0 = table.PQ, table.U0
        order = np.argsort(keys)
        keys, rows = np.ascontiguousarray(keys[order]), np.ascontiguousarray(rows[order])
        n_new[0] = 0
        lib.mjf_active_sets(len(todo), _ptr(sub["frames"]), nw, m, *(_ptr(x) for x in arrays), _ptr(keys), _ptr(rows),
                            len(keys), _ptr(PQ), _ptr(U0), _ptr(sub["act"]), _ptr(sub["changes"]), _ptr(sub["rounds"]),
                            _ptr(sub["alt"]), multi_rounds, max_rounds, qp.TOL, qp.TOL_MOMENT, qp.DELTA, _ptr(w_out),
                            _ptr(sub["status"]), *(_ptr(x) for x in consts), _ptr(new_keys), _ptr(new_PQ),
                            _ptr(new_U0), _ptr(n_new), cap)
        for k in ("act", "changes", "rounds", "status"):
            state[k][todo] = sub[k]
        if n_new[0]:
            with table.lock:  # another thread may have added some of them meanwhile
                fresh = [j for j in range(int(n_new[0])) if int(new_keys[j]) not in table.index]
                if fresh:
                    table.add(new_keys[fresh].tolist(), new_PQ[fresh], new_U0[fresh])
        todo = todo[sub["status"] == 1]
    final = ((state["act"][:, None] >> np.arange(m)) & 1).astype(bool)
    return final, frames[state["status"] != 0], int(state["rounds"].max(initial=0))
