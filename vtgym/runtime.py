"""Process-wide runtime set-up: numba's threading layer across fork(), and the
first-compile notice.

On Linux numba's default threading layer is OpenMP (GNU libgomp), the fastest here for the
native batch (measured: 8 envs, 2 cores, 22 000 env-steps/s against 11 000-13 000 with the
fork-safe ``workqueue`` layer, whose per-launch cost is paid on every control step). GNU
OpenMP cannot be used in a forked child: numba kills a child of a process that already ran
a parallel kernel as soon as the child launches one ("Terminating: fork() called from a
process already using GNU OpenMP, this is unsafe."), e.g. ``AsyncVectorEnv`` workers forked
after the native batch ran. ``configure_threading()`` (called at ``import vtgym``) keeps the
fast layer and makes vtgym survive the fork instead: a fork hook marks the child, and in a
marked child :func:`parallel_allowed` is False, so vtgym's batch kernels run on the calling
thread (same results; the parallel speed-up is lost only in that child, with a one-line
note). A user's own choice (``NUMBA_THREADING_LAYER`` / ``NUMBA_THREADING_LAYER_PRIORITY``,
or ``numba.config.THREADING_LAYER`` set before ``import vtgym``) is left alone.

``compile_notice(what)`` tells the user, once per process and only when numba's on-disk
cache for vtgym is cold, that the first run compiles kernels for a while.

Only the standard library is imported at module level (numba lazily), so this module can
be imported first, before anything compiles.
"""

from __future__ import annotations

import os
import sys
import threading
from collections import OrderedDict

__all__ = ["configure_threading", "parallel_allowed", "compile_notice", "cache_is_cold",
           "one_blas_thread", "single_blas_thread", "ProcessCache"]

_lock = threading.Lock()
_notice_shown = False
_fork_hook_installed = False
_in_forked_omp_child = False
_serial_note_shown = False

_SERIAL_NOTE = (
    "vtgym: this process was forked from one that ran numba's OpenMP threading layer (GNU "
    "libgomp), which cannot run parallel kernels in a forked child: vtgym's batch kernels run "
    "on one thread here. For threads in workers, start them with 'spawn' or 'forkserver' "
    "(gymnasium.vector.AsyncVectorEnv(..., context='spawn')) or set "
    "NUMBA_THREADING_LAYER=workqueue; or use the native batch (gymnasium.make_vec).")


def _threads_launched() -> bool:
    """Whether numba already loaded a threading layer in this process (then it is fixed)."""
    mod = sys.modules.get("numba.np.ufunc.parallel")
    return bool(getattr(mod, "_is_initialized", False))


def _layer_in_use() -> str | None:
    if not _threads_launched():
        return None
    try:
        import numba

        return numba.threading_layer()
    except Exception:  # numba raises ValueError before any parallel run
        return None


def _after_fork_in_child() -> None:
    global _in_forked_omp_child
    if _in_forked_omp_child or (sys.platform == "linux" and _layer_in_use() == "omp"):
        _in_forked_omp_child = True


def _install_fork_hook() -> None:
    global _fork_hook_installed
    if not _fork_hook_installed and hasattr(os, "register_at_fork"):
        os.register_at_fork(after_in_child=_after_fork_in_child)
        _fork_hook_installed = True


def configure_threading() -> None:
    """Install the fork hook that lets vtgym's batch kernels survive a fork from a process
    that runs numba's OpenMP layer (see the module doc). Idempotent."""
    with _lock:
        _install_fork_hook()


def parallel_allowed() -> bool:
    """Whether this process may launch numba parallel kernels (False in a forked child of a
    process that ran the OpenMP layer; a note is printed the first time)."""
    global _serial_note_shown
    if not _in_forked_omp_child:
        return True
    if not _serial_note_shown:
        _serial_note_shown = True
        try:
            print(_SERIAL_NOTE, file=sys.stderr, flush=True)
        except Exception:  # a closed stream must not stop a run
            pass
    return False


# ----------------------------------------------------------------------------- compile notice
def _is_cached_dispatcher(obj) -> bool:
    cache = getattr(obj, "_cache", None)
    return (hasattr(obj, "py_func") and hasattr(obj, "targetctx")
            and getattr(cache, "_cache_file", None) is not None)


def _dispatcher_warm(disp) -> bool:
    """True when ``disp`` needs no compilation: already compiled in this process, or its
    on-disk index (numba's ``<module>.<function>-<line>.pyXY.nbi`` in ``__pycache__``, the
    user-wide cache or NUMBA_CACHE_DIR, wherever numba's locator put it) is fresh for the
    current source file and holds an entry for this CPU."""
    if getattr(disp, "signatures", None):
        return True
    cache = getattr(disp, "_cache", None)
    cache_file = getattr(cache, "_cache_file", None)
    if cache_file is None:
        return False  # not cached on disk: compiles in every process
    overloads = cache_file._load_index()  # {} when missing, stale or another numba version
    if not overloads:
        return False
    magic = disp.targetctx.codegen().magic_tuple()
    return any(isinstance(k, tuple) and len(k) > 1 and k[1] == magic for k in overloads)


def _vtgym_dispatchers() -> list:
    """The cached numba dispatchers defined in the vtgym modules imported so far."""
    out = []
    for name, mod in list(sys.modules.items()):
        if mod is None or not (name == "vtgym" or name.startswith("vtgym.")):
            continue
        for obj in list(vars(mod).values()):
            if _is_cached_dispatcher(obj) and getattr(obj.py_func, "__module__", "") == name:
                out.append(obj)
    return out


def cache_is_cold(*kernels) -> bool:
    """Whether the next run will compile: any of ``kernels`` (numba dispatchers) lacks a
    usable on-disk cache, or, with no kernels given, none of the cached kernels of the vtgym
    modules imported so far has one (a fresh install, a cleared cache, a new numba, or
    edited sources). When in doubt (numba internals changed, nothing found) True."""
    try:
        if kernels:
            return not all(_dispatcher_warm(k) for k in kernels)
        found = _vtgym_dispatchers()
        if not found:
            return True
        return not any(_dispatcher_warm(d) for d in found)
    except Exception:  # internals of numba's cache: if in doubt, say so
        return True


def compile_notice(what: str, *kernels, stream=None) -> bool:
    """Print, once per process and only when the kernels are not cached yet,
    "vtgym: compiling <what> kernels (first run only, ~20-60 s; cached afterwards)" to
    stderr (or ``stream``). Returns whether it printed.

    ``kernels``: the numba dispatchers the coming run compiles, for an exact answer (e.g.
    the batch kernel an environment adds to what ``simulate`` compiled); without them, the
    notice shows when no vtgym kernel imported so far has an on-disk cache.
    """
    global _notice_shown
    if _notice_shown or os.environ.get("NUMBA_DISABLE_JIT", "0") not in ("", "0"):
        return False
    cold = cache_is_cold(*kernels)
    with _lock:
        if _notice_shown or not cold:
            return False
        _notice_shown = True
    try:
        print(f"vtgym: compiling {what} kernels (first run only, ~20-60 s; cached afterwards)",
              file=stream if stream is not None else sys.stderr, flush=True)
    except Exception:  # a closed stream must not stop a run
        pass
    return True


# --------------------------------------------------------------------------- BLAS threads
_blas = None


def one_blas_thread():
    """Context manager: BLAS/LAPACK on one thread inside (threadpoolctl). vtgym's set-up
    linear algebra (static solves, modes, flexibilities: matrices of a few hundred rows)
    runs under it, because a multithreaded BLAS splits its sums by the thread count and
    so gives results that differ in the last bits with the number of threads (measured:
    1e-11 of a benchmark's indices between a 2-thread driver and a 1-thread Ray worker).
    With it a run's numbers do not depend on where it runs; at these sizes one thread is
    no slower."""
    global _blas
    if _blas is None:
        from threadpoolctl import ThreadpoolController

        _blas = ThreadpoolController()
    return _blas.limit(limits=1, user_api="blas")


def single_blas_thread(fn):
    """Decorator: ``fn`` runs under :func:`one_blas_thread`."""
    import functools

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        with one_blas_thread():
            return fn(*args, **kwargs)

    return wrapper


# --------------------------------------------------------------------------- kernel calls
class KernelCall:
    """Calls a numba kernel through the compiled entry point of its overload, skipping
    the dispatcher's resolution of the argument types on every call.

    That resolution costs ~5 us for the models' nested named tuples of arrays (measured:
    a no-op kernel of the vertical model's arguments 7.1 us through the dispatcher, 1.8 us
    through its entry point), which an env step would pay on each of its compiled calls.
    A caller whose arguments keep their types (its own preallocated C-contiguous arrays, the
    model's state tuples) resolves them once per ``key`` (whatever else can change the types,
    e.g. whether ``rec`` is contiguous): the first call of a key goes through the dispatcher
    (compiling if need be), later ones straight to the same machine code. A caller that
    replaces an argument by one of another type calls :meth:`forget`.
    """

    __slots__ = ("kernel", "_entry")

    def __init__(self, kernel):
        self.kernel = kernel
        self._entry = {}

    def __call__(self, key, *args):
        entry = self._entry.get(key)
        if entry is not None:
            return entry(*args)
        out = self.kernel(*args)
        sig = tuple(self.kernel.typeof_pyval(a) for a in args)
        cres = self.kernel.overloads.get(sig)
        if cres is not None:
            self._entry[key] = cres.entry_point
        return out

    def forget(self) -> None:
        self._entry.clear()

    # a pickled call (a pickled env) resolves its types again where it is loaded
    def __getstate__(self):
        return self.kernel

    def __setstate__(self, kernel):
        self.kernel = kernel
        self._entry = {}

    def signature(self, *args) -> tuple:
        """The argument types the dispatcher would resolve ``args`` to (for checks)."""
        return tuple(self.kernel.typeof_pyval(a) for a in args)


class ProcessCache:
    """A process's store of set-up results that are pure functions of their key (tables a
    model is built from), the least recently used dropped beyond ``max_entries``. What it
    returns is the stored object itself: a caller that lets its user change it copies it."""

    def __init__(self, max_entries: int):
        self.max_entries = int(max_entries)
        self._entries: OrderedDict = OrderedDict()

    def __len__(self) -> int:
        return len(self._entries)

    def get(self, key, build):
        """The result for ``key``: kept, or ``build()`` now and kept."""
        hit = self._entries.get(key)
        if hit is None:
            hit = build()
            while len(self._entries) >= self.max_entries:
                self._entries.popitem(last=False)
            self._entries[key] = hit
        else:
            self._entries.move_to_end(key)
        return hit
