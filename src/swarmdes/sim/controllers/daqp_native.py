"""DAQP's C functions, called from compiled code, for the one DAQP release whose layout
is written down here.

The ``daqp`` Python package is a Cython extension that links DAQP's C library in and
exports its C API (``nm -D`` on the module lists ``setup_daqp_main``,
``daqp_update_ldp``, ``daqp_solve``, ...). The MPC's compiled period
(:mod:`.mpc_native`) calls those functions directly instead of going through
:class:`daqp.Model` (whose Python layer is about half of the ~10 us an instance costs
in the mission run of issue 15). That needs the C structures DAQP's functions read and
write: the problem, the settings, the result and the workspace. They are declared in
:data:`DAQP_STRUCTS_C` from the public headers (``include/types.h``, ``include/api.h``)
of DAQP :data:`PINNED_VERSION` (the sources of the ``daqp`` 0.11.0 distribution on
PyPI; the release the project pins, pyproject.toml).

A layout that does not match the binary would corrupt memory, so the C path is used
only when (:func:`daqp_c_api`):

* the installed distribution's version is exactly :data:`PINNED_VERSION` (read from
  ``daqp.__version__`` if the module has one, else from the ``METADATA`` of its
  ``.dist-info`` next to the module file: ``importlib.metadata`` costs ~60 ms of CPU);
* a check QP set up and solved through the C functions finds every field it can test
  where the layout puts it (the workspace's sizes, problem and settings pointers, the
  iteration count and the fields a solve resets) and the same solution as
  :class:`daqp.Model` gives.

Otherwise the MPC solves through the Python wrapper as before
(:class:`.qp_daqp.DaqpInstances`).
"""

from __future__ import annotations

import ctypes
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ...foundation.extras import missing_extra, require

try:
    import numpy as np
except ImportError as _exc:  # pragma: no cover
    raise missing_extra("numpy", "sim") from _exc

if TYPE_CHECKING:
    from numpy.typing import NDArray

__all__ = [
    "PINNED_VERSION",
    "DAQP_C",
    "DaqpApi",
    "DaqpProblemStruct",
    "DaqpSettingsStruct",
    "daqp_version",
    "daqp_c_api",
]

#: The DAQP release the layout below was written for.
PINNED_VERSION = "0.11.0"

#: DAQP 0.11.0's structures as C (field order and types as in its include/types.h and
#: include/api.h; the names are shortened), the update masks of its constants.h, and
#: the calls the compiled code makes (after <stdint.h>, <stdlib.h>, <string.h>).
DAQP_C = r"""
#define DAQP_UPDATE_V 4   /* the linear term changed */
#define DAQP_UPDATE_D 8   /* the bounds changed */

typedef struct {          /* DAQPProblem */
    int n, m, ms;         /* variables, constraints, of which simple bounds */
    double *H, *f, *A, *bupper, *blower;
    int *sense, *break_points;
    int nh, problem_type;
} DqProblem;

typedef struct {          /* DAQPSettings */
    double primal_tol, dual_tol, zero_tol, pivot_tol, progress_tol;
    int cycle_tol, iter_limit;
    double fval_bound, eps_prox, eta_prox, rho_soft, rel_subopt, abs_subopt;
    double sing_tol, refactor_tol, time_limit, w_soft;
    int eq_reduction, presolve;
} DqSettings;

typedef struct {          /* DAQPResult */
    double *x, *lam;
    double fval, soft_slack;
    int exitflag, iter, nodes;
    double solve_time, setup_time;
} DqResult;

typedef struct {          /* DAQPWorkspace (only allocated and passed back here) */
    void *qp;
    int n, m, ms;
    double *M, *dupper, *dlower, *Rinv, *v;
    int *sense;
    double *scaling, *RinvD, *x, *xold, *lam, *lam_star, *u;
    double fval;
    double *L, *D, *xldl, *zldl;
    int reuse_ind;
    int *WS;
    int n_active, iterations, sing_ind;
    int *prox_mask;
    int n_prox;
    double soft_slack;
    DqSettings *settings;
    void *bnb;
    int outer_iter;
    void *hierarchy, *avi, *eq, *timer;
    double *Mu, *rho_ls, *rho_us, *w_ls, *w_us;
    int state;
} DqWorkspace;

typedef struct {          /* the functions, from the daqp extension module */
    int (*setup)(DqProblem *, DqWorkspace *, double *, int);  /* setup_daqp_main */
    int (*update)(int, DqWorkspace *, DqProblem *);           /* daqp_update_ldp */
    void (*solve)(DqResult *, DqWorkspace *);                  /* daqp_solve */
    void (*alloc_settings)(DqWorkspace *);                     /* allocate_daqp_settings */
    void (*free_work)(DqWorkspace *);                          /* free_daqp_workspace */
    void (*free_ldp)(DqWorkspace *);                           /* free_daqp_ldp */
} DqApi;

static void dq_release(const DqApi *api, DqWorkspace *w) {
    api->free_work(w);
    api->free_ldp(w);
    free(w);
}

/* A fresh workspace for qp with settings into *slot (the old one freed), as
   daqp.Model().setup makes it: 0, or DAQP's negative flag (-100: out of memory). */
static int dq_setup(const DqApi *api, DqWorkspace **slot, DqProblem *qp,
                    const DqSettings *settings) {
    if (*slot) { dq_release(api, *slot); *slot = NULL; }
    /* the slack covers a trailing field the layout might lack */
    DqWorkspace *w = calloc(1, sizeof(DqWorkspace) + 256);
    if (!w) return -100;
    api->alloc_settings(w);
    if (!w->settings) { free(w); return -100; }
    DqSettings *own = w->settings;
    *own = *settings;
    double t = 0.0;
    int flag = api->setup(qp, w, &t, 0);
    if (flag < 0) {  /* DAQP dropped its pointer to the settings it did not allocate */
        free(own);
        free(w);
        return flag;
    }
    *slot = w;
    return 0;
}

/* Solve from the workspace's active set into out: DAQP's exit flag; adds the
   iterations to *iterations. */
static int dq_solve(const DqApi *api, DqWorkspace *w, double *out, int64_t *iterations) {
    DqResult r;
    memset(&r, 0, sizeof r);
    r.x = out;
    api->solve(&r, w);
    *iterations += r.iter;
    return r.exitflag;
}

/* The layout check (daqp_native._layout_holds): set up and solve one QP, reporting
   what the workspace holds where this layout puts it. info: n, m, ms; the problem and
   settings pointers; DAQP's default settings seen; the iteration count; outer_iter and
   nodes; the pointers a plain QP leaves NULL; the exit flag. */
int swarmdes_daqp_check(const DqApi *api, DqProblem *qp, const DqSettings *settings,
                        double *x, int32_t *info) {
    DqWorkspace *w = calloc(1, sizeof(DqWorkspace) + 256);
    if (!w) return -100;
    api->alloc_settings(w);
    if (!w->settings) { free(w); return -101; }
    info[4] = w->settings->primal_tol == 1e-6 && w->settings->iter_limit == 10000
              && w->settings->cycle_tol == 10 && w->settings->presolve == 1;
    DqSettings *own = w->settings;
    *own = *settings;
    double t = 0.0;
    int flag = api->setup(qp, w, &t, 0);
    if (flag < 0) { free(own); free(w); return flag; }
    info[0] = w->n; info[1] = w->m; info[2] = w->ms;
    info[3] = w->qp == (void *)qp && w->settings == own;
    DqResult r;
    memset(&r, 0, sizeof r);
    r.x = x;
    api->solve(&r, w);
    info[5] = r.iter == w->iterations;
    info[6] = w->outer_iter == 1 && r.nodes == 1;
    info[7] = !w->bnb && !w->hierarchy && !w->avi && !w->eq && !w->timer;
    info[8] = r.exitflag;
    dq_release(api, w);
    return 0;
}
"""

_D, _I, _P = ctypes.c_double, ctypes.c_int, ctypes.c_void_p


class DaqpProblemStruct(ctypes.Structure):
    """DAQPProblem of DAQP 0.11.0."""

    _fields_ = [
        ("n", _I), ("m", _I), ("ms", _I),
        *((name, _P) for name in ("H", "f", "A", "bupper", "blower", "sense", "break_points")),
        ("nh", _I), ("problem_type", _I),
    ]  # fmt: skip


#: The settings' names, as :attr:`daqp.Model.settings` spells them.
SETTING_NAMES = (
    "primal_tol", "dual_tol", "zero_tol", "pivot_tol", "progress_tol", "cycle_tol",
    "iter_limit", "fval_bound", "eps_prox", "eta_prox", "rho_soft", "rel_subopt",
    "abs_subopt", "sing_tol", "refactor_tol", "time_limit", "w_soft", "eq_reduction",
    "presolve",
)  # fmt: skip


#: The settings of C type int (the others are doubles).
_INT_SETTINGS = ("cycle_tol", "iter_limit", "eq_reduction", "presolve")


class DaqpSettingsStruct(ctypes.Structure):
    """DAQPSettings of DAQP 0.11.0."""

    _fields_ = [
        *((name, _I if name in _INT_SETTINGS else _D)
          for name in SETTING_NAMES),
    ]  # fmt: skip


class _ApiStruct(ctypes.Structure):
    _fields_ = [
        (name, _P)
        for name in ("setup", "update", "solve", "alloc_settings", "free_work", "free_ldp")
    ]


_SYMBOLS = {
    "setup": "setup_daqp_main",
    "update": "daqp_update_ldp",
    "solve": "daqp_solve",
    "alloc_settings": "allocate_daqp_settings",
    "free_work": "free_daqp_workspace",
    "free_ldp": "free_daqp_ldp",
}


class DaqpApi:
    """DAQP's C functions (:attr:`struct`, for the compiled code) and its settings."""

    Struct = _ApiStruct

    def __init__(self, module_file: str) -> None:
        lib = ctypes.CDLL(module_file)  # the loaded extension: dlopen returns its handle
        self._lib = lib
        self.struct = _ApiStruct()
        for field, symbol in _SYMBOLS.items():
            setattr(self.struct, field, ctypes.cast(getattr(lib, symbol), _P).value)
        self._defaults = lib.daqp_default_settings
        self._defaults.argtypes = [ctypes.POINTER(DaqpSettingsStruct)]
        self._defaults.restype = None

    def settings(self, values: dict[str, Any]) -> DaqpSettingsStruct:
        """DAQP's defaults, then ``values`` where they name a setting (other keys are
        ignored, and the integer ones truncated, as :attr:`daqp.Model.settings` does)."""
        s = DaqpSettingsStruct()
        self._defaults(ctypes.byref(s))
        for name in SETTING_NAMES:
            if name in values:
                value = values[name]
                setattr(s, name, int(value) if name in _INT_SETTINGS else float(value))
        return s


def daqp_version(module: Any) -> str | None:
    """The installed ``daqp``'s version: ``module.__version__``, else the ``Version:``
    line of the ``daqp-*.dist-info/METADATA`` of :data:`PINNED_VERSION` beside the
    module file (None if neither says)."""
    version = getattr(module, "__version__", None)
    if isinstance(version, str):
        return version
    path = getattr(module, "__file__", None)
    if not path:
        return None
    meta = Path(path).parent / f"daqp-{PINNED_VERSION}.dist-info" / "METADATA"
    try:
        with meta.open(encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("Version:"):
                    return line.split(":", 1)[1].strip()
                if not line.strip():  # the headers end at the first blank line
                    break
    except OSError:
        return None
    return None


_CHECKED: dict[str, DaqpApi | None] = {}


def generic_values(shape: tuple[int, ...], phase: float) -> NDArray[np.float64]:
    """Deterministic values in [-1, 1] with full mantissas (sines of an irrational
    progression): data for the checks without importing ``numpy.random``, which would
    cost a mission run about 8 ms of CPU."""
    size = int(np.prod(shape))
    values: NDArray[np.float64] = np.sin(np.arange(1, size + 1) * 2.718281828459045 + phase)
    return values.reshape(shape)


def daqp_c_api(lib: ctypes.CDLL) -> DaqpApi | None:
    """DAQP's C functions when the installed ``daqp`` is :data:`PINNED_VERSION` and its
    layout passes the check through ``lib`` (a library built with :data:`DAQP_C`, the
    MPC kernel's: its ``swarmdes_daqp_check``); else None. Checked once per process and
    module file.
    ``SWARMDES_DAQP_C=0`` in the environment turns the C path off."""
    if os.environ.get("SWARMDES_DAQP_C", "1") == "0":
        return None
    try:
        daqp = require("daqp", "sim")
    except ImportError:
        return None  # not cached: the package may be importable later (tests)
    key = str(getattr(daqp, "__file__", ""))
    if key in _CHECKED:
        return _CHECKED[key]
    api: DaqpApi | None = None
    try:
        if daqp_version(daqp) == PINNED_VERSION and key:
            candidate = DaqpApi(key)
            if _layout_holds(lib, candidate, daqp):
                api = candidate
    except (OSError, AttributeError):  # no such symbol, or the module cannot be opened
        api = None
    _CHECKED[key] = api
    return api


def _layout_holds(lib: ctypes.CDLL, api: DaqpApi, daqp: Any) -> bool:
    """Set up and solve one QP with active box and row constraints through ``api``:
    the workspace must hold what DAQP put there where the layout says, and the plan
    must be :class:`daqp.Model`'s."""
    n = 6
    m_half = generic_values((n, n), 0.7)
    hess = np.ascontiguousarray(m_half @ m_half.T + n * np.eye(n))
    f = np.ascontiguousarray(generic_values((n,), 1.9) * 8.0)
    a = np.ascontiguousarray(np.tril(np.ones((n, n))))
    upper = np.ascontiguousarray(np.r_[np.full(n, 0.5), np.full(n, 0.8)])
    lower = np.ascontiguousarray(-upper)
    sense = np.zeros(2 * n, dtype=np.intc)
    qp = DaqpProblemStruct()
    qp.n, qp.m, qp.ms = n, 2 * n, n
    qp.H, qp.f, qp.A = hess.ctypes.data, f.ctypes.data, a.ctypes.data
    qp.bupper, qp.blower, qp.sense = upper.ctypes.data, lower.ctypes.data, sense.ctypes.data
    settings = api.settings({"primal_tol": 1e-9})
    x = np.zeros(n)
    info = (ctypes.c_int32 * 9)()
    check = lib.swarmdes_daqp_check
    check.argtypes = [ctypes.POINTER(_ApiStruct), ctypes.POINTER(DaqpProblemStruct),
                      ctypes.POINTER(DaqpSettingsStruct), _P, _P]  # fmt: skip
    check.restype = ctypes.c_int
    if check(ctypes.byref(api.struct), ctypes.byref(qp), ctypes.byref(settings),
             x.ctypes.data, ctypes.addressof(info)) != 0:  # fmt: skip
        return False
    expected = [n, 2 * n, n, 1, 1, 1, 1, 1, 1]
    if list(info) != expected:
        return False
    model = daqp.Model()
    model.settings = {"primal_tol": 1e-9}
    flag, _ = model.setup(hess, f, a, upper, lower)
    if flag < 0:
        return False
    ref, _, exitflag, _ = model.solve()
    # the check has teeth: a box bound or a row bound is active at the optimum
    active = np.abs(ref).max() >= 0.5 - 1e-9 or np.abs(a @ ref).max() >= 0.8 - 1e-9
    return bool(exitflag == 1 and active and np.array_equal(x, ref))
