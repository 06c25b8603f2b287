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

``compile_notice(what)`` tells the user, only when numba's on-disk cache for vtgym is
cold and once for each set of kernels, that the first run compiles kernels for a while, and
for how long it took on a cold cache here (``COLD_COMPILE_S``).

Only the standard library is imported at module level (numba lazily), so this module can
be imported first, before anything compiles.
"""

from __future__ import annotations

import math
import os
import sys
import threading
from collections import OrderedDict

__all__ = ["configure_threading", "parallel_allowed", "compile_notice", "cache_is_cold",
           "ParallelChoice", "parallel_mode", "set_parallel_mode",
           "notice_if_slow",
           "one_blas_thread", "single_blas_thread", "ProcessCache"]

_lock = threading.Lock()
_announced: set = set()  # ids of the dispatchers a compile notice has named
_generic_notice_shown = False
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


# ----------------------------------------------------------------------------- serial or parallel
PARALLEL_MODES = ("auto", "always", "never")
_parallel_mode = os.environ.get("VTGYM_PARALLEL", "auto")


def set_parallel_mode(mode: str) -> None:
    """How a batch of runs steps (the env's control step): ``auto`` (default) times the
    serial and the parallel kernel as it goes and runs the faster (:class:`ParallelChoice`);
    ``always`` / ``never`` force one (the environment variable ``VTGYM_PARALLEL`` sets it
    for a process)."""
    global _parallel_mode
    if mode not in PARALLEL_MODES:
        raise ValueError(f"parallel mode {mode!r}: allowed {', '.join(PARALLEL_MODES)} "
                         "(also VTGYM_PARALLEL)")
    _parallel_mode = mode


def parallel_mode() -> str:
    if _parallel_mode not in PARALLEL_MODES:
        raise ValueError(f"VTGYM_PARALLEL = {_parallel_mode!r}: allowed "
                         f"{', '.join(PARALLEL_MODES)}")
    return _parallel_mode


class ParallelChoice:
    """Serial or parallel, chosen by the measured wall time per call of each.

    An env's control step over a batch of runs is one parallel region of tens to hundreds
    of microseconds. On a quiet machine the threads share it; when a thread is descheduled
    (another process on the cores, a learner's own threads in the same process) the region
    waits for it, a scheduler time slice (milliseconds), and the batch runs slower than on
    one thread (measured: 650-9 800 env-steps/s against 19 700-23 300 on one thread,
    2 cores, one or two busy competitors). So each form's cost is tracked (an exponential
    mean over its calls, the mean being what throughput pays, tails included) and the
    cheaper one runs; the other is tried again once the time spent since its last trial
    reaches ``PROBE_SHARE``^-1 times its own last known cost, so that trials cost at most
    about ``PROBE_SHARE`` of the time whatever the ratio of the two, and a change of load is
    followed within about a second. Each form's first call is left out (compilation or the
    threads' start).
    """

    PROBE_SHARE = 0.02
    SMOOTHING = 0.1  # the exponential mean's weight of a new call

    def __init__(self):
        self.cost_s = [math.nan, math.nan]  # serial, parallel
        self._seen = [0, 0]
        self._since_probe_s = 0.0
        self.current = True  # start parallel (measured first, then serial)

    def choose(self) -> bool:
        """Whether the coming call runs parallel."""
        mode = parallel_mode()
        if mode != "auto":
            return mode == "always"
        for form in (1, 0):  # measure each form twice (the first call left out)
            if self._seen[form] < 2:
                return bool(form)
        best = int(self.cost_s[1] < self.cost_s[0])
        other = 1 - best
        if self._since_probe_s * self.PROBE_SHARE >= self.cost_s[other]:
            return bool(other)
        return bool(best)

    def record(self, parallel: bool, seconds: float) -> None:
        form = int(parallel)
        self._seen[form] += 1
        if self._seen[form] == 1:
            return  # compilation, the threads' start
        c, other = self.cost_s[form], self.cost_s[1 - form]
        # a trial of the form that is not the cheaper one
        probe = not (math.isnan(c) or math.isnan(other)) and (c > other)
        if math.isnan(c) or probe:
            # a trial of the form not running: its cost is this call's (the load may
            # have changed since its last trial; an exponential mean would lag by seconds)
            self.cost_s[form] = seconds
            self._since_probe_s = 0.0
        else:
            self.cost_s[form] = c + self.SMOOTHING * (seconds - c)
            self._since_probe_s += seconds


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


# Cold-cache compile times, measured 2026-12-24 on a 2-vCPU AMD EPYC Zen 3 VM shared with
# other work (NUMBA_CACHE_DIR an empty folder; from the start of the process to the end of
# its first env step or run): (low, high) over the runs, each run's wall time where the
# load was up to ~3.4 on the 2 vCPUs, else its CPU time (the wall time was then 2-5x
# longer; CPU time under load reads ~20 % above the wall time of a quieter run: the
# single vertical env 51 s against 43 s). What each compile notice quotes. Keys: (entry
# point, model).
COLD_COMPILE_MACHINE = "a 2-vCPU AMD EPYC Zen 3 VM"
COLD_COMPILE_S = {
    ("simulate", "vertical"): (37, 41),
    ("simulate", "spatial"): (76, 76),
    ("env", "vertical"): (43, 51),
    ("env", "spatial"): (100, 117),
    ("vector env", "vertical"): (63, 83),
    ("vector env", "spatial"): (115, 115),
    # a vector env in a process whose single env compiled the rest: its parallel step
    ("parallel step", "vertical"): (23, 27),
    ("parallel step", "spatial"): (49, 49),
    # the whole default sweep, of which ~14 s is the analysis itself once cached
    ("hunting", "spatial"): (138, 138),
}
_ENTRY_WORDS = {"simulate": "vtgym simulate of the {model} model",
                "env": "the single env of the {model} model",
                "vector env": "a vector env of the {model} model",
                "parallel step": ("a vector env's parallel step, after the single env of the "
                                  "{model} model compiled the rest,"),
                "hunting": "vtgym hunting's default sweep (~14 s once cached)"}


def _kernel_model(kernels) -> str | None:
    """The model whose physics package defines the kernels (vtgym.physics.<model>...)."""
    for k in kernels:
        parts = str(getattr(getattr(k, "py_func", None), "__module__", "")).split(".")
        if len(parts) > 2 and parts[:2] == ["vtgym", "physics"] and parts[2] != "bundle":
            return parts[2]
    return None


def _is_parallel_kernel(k) -> bool:
    name = getattr(getattr(k, "py_func", None), "__name__", "")
    return name.endswith("_parallel") or bool(getattr(k, "targetoptions", {}).get("parallel"))


def _cold_compile_entry(what: str, kernels, new) -> tuple | None:
    """(entry point, model) of ``COLD_COMPILE_S`` a notice is about, from its wording
    (simulation.py: "<model> model", envs/core.py: "environment", the CLI's "hunting
    analysis") and its kernels; None when not measured."""
    model = _kernel_model(kernels)
    if what == "hunting analysis":
        return ("hunting", "spatial")
    if what.endswith(" model"):
        return ("simulate", what[:-len(" model")])
    if what == "environment" and model is not None:
        if any(_is_parallel_kernel(k) for k in kernels):
            if new and all(_is_parallel_kernel(k) for k in new):
                return ("parallel step", model)
            return ("vector env", model)
        return ("env", model)
    return None


def _seconds(low_high) -> str:
    low, high = low_high
    return f"{low:.0f} s" if round(low) == round(high) else f"{low:.0f}-{high:.0f} s"


def cold_compile_estimate(what: str, kernels=(), new=None) -> str:
    """The time a compile notice quotes: the measured cold-cache figure of its entry point
    (``COLD_COMPILE_S``), else the general range."""
    key = _cold_compile_entry(what, tuple(kernels), tuple(kernels if new is None else new))
    measured = COLD_COMPILE_S.get(key) if key is not None else None
    if measured is None:
        return "first run only, ~20-60 s"
    entry = _ENTRY_WORDS[key[0]].format(model=key[1])
    return (f"first run only; from a cold cache {entry} took {_seconds(measured)} on "
            f"{COLD_COMPILE_MACHINE}")


def compile_notice(what: str, *kernels, stream=None) -> bool:
    """Print "vtgym: compiling <what> kernels (first run only; from a cold cache <entry
    point> took <measured time> on <machine>; cached afterwards)" to stderr (or
    ``stream``) when the kernels are not cached yet and no earlier notice named them all
    (an entry point without a measurement: "first run only, ~20-60 s"). Returns whether it
    printed.

    ``kernels``: the numba dispatchers the coming run compiles, for an exact answer (e.g.
    the batch kernel an environment adds to what ``simulate`` compiled: a vector env built
    after the single env, which compiles the parallel step alone, gets its own notice);
    without them, the notice shows, once, when no vtgym kernel imported so far has an
    on-disk cache, and names the cold ones imported so far.
    """
    global _generic_notice_shown
    if os.environ.get("NUMBA_DISABLE_JIT", "0") not in ("", "0"):
        return False
    new = ()
    if kernels:
        try:
            cold = [k for k in kernels if not _dispatcher_warm(k)]
        except Exception:  # internals of numba's cache: if in doubt, say so
            cold = list(kernels)
        with _lock:
            new = tuple(k for k in cold if id(k) not in _announced)
            if not new:
                return False
            _announced.update(id(k) for k in new)
    else:
        if _generic_notice_shown or not cache_is_cold():
            return False
        with _lock:
            if _generic_notice_shown:
                return False
            _generic_notice_shown = True
            try:
                _announced.update(id(d) for d in _vtgym_dispatchers()
                                  if not _dispatcher_warm(d))
            except Exception:
                pass
    global _compile_notices
    _compile_notices += 1
    try:
        print(f"vtgym: compiling {what} kernels ({cold_compile_estimate(what, kernels, new)}; "
              "cached afterwards)", file=stream if stream is not None else sys.stderr,
              flush=True)
    except Exception:  # a closed stream must not stop a run
        pass
    return True


_compile_notices = 0  # how many compile notices this process printed (notice_if_slow)


# --------------------------------------------------------------------------- BLAS threads
_blas = None


class notice_if_slow:  # noqa: N801 - used as a context manager, like contextlib's
    """``with notice_if_slow("building the spatial model for 8 runs"):`` prints "vtgym:
    <what> ..." to stderr if the block is still running after ``after_s`` seconds (and,
    at its end, how long it took), nothing if it finished sooner: set-up work whose length
    depends on the configuration and the machine's load (several contact tables, many
    runs' static solves) then never waits silently for long, and a quick one stays quiet.
    A timer thread prints; the block itself is not touched."""

    def __init__(self, what: str, after_s: float = 3.0, stream=None):
        self.what, self.after_s, self.stream = what, float(after_s), stream
        self._printed = False

    def _say(self) -> None:
        if _compile_notices != self._notices:  # a compile notice explains the wait
            return
        try:
            print(f"vtgym: {self.what} ...", file=self.stream or sys.stderr, flush=True)
            self._printed = True
        except (OSError, ValueError):  # a closed stream: stay quiet
            pass

    def __enter__(self):
        import time

        self._t0 = time.perf_counter()
        self._notices = _compile_notices
        self._timer = threading.Timer(self.after_s, self._say)
        self._timer.daemon = True
        self._timer.start()
        return self

    def __exit__(self, *exc) -> bool:
        import time

        self._timer.cancel()
        self._timer.join()
        if self._printed and exc[0] is None:
            try:
                print(f"vtgym: {self.what}: done in {time.perf_counter() - self._t0:.1f} s",
                      file=self.stream or sys.stderr, flush=True)
            except (OSError, ValueError):
                pass
        return False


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
