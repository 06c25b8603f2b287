"""Arguments bundled once for compiled calls that repeat: a model's batch kernel on its own
arrays, an env's whole control step.

A compiled call unboxes every array it is given, ~0.1 us each; the vertical model's kernel
takes ~40 (its state, vehicle, geometry, track and excitation tuples) and an env's step
~110, which cost more than the 20 physics steps' reward, actuator and observation work put
together. :class:`ArgBundle` (a numba structref holding one tuple of arguments) is unboxed
as one pointer instead. It holds the arrays themselves (references, not copies), so a
bundle stays right while its owner changes the arrays in place and must be rebuilt when the
owner rebinds one (:class:`BundleSlot`).

The models' batch kernels share one signature, ``kernel(n_steps, decimation, track_every,
dt, state, vehicle, geometry_or_contact, track, excitation, rec)``; each kernels module
registers its serial and parallel kernels by its ``BatchState`` class
(:func:`register_batch_kernels`), and :func:`run_model` / :func:`run_model_parallel`
(usable in compiled code) pick them by the bundled state's type, so the env's compiled step
calls whichever model it is given without the env naming it. The serial and parallel
callers are separate functions: a cached function that holds a parallel region crashes
when loaded into a process whose threads numba has not started, and only the parallel ones
need them (started by ``numba.get_num_threads()``).

numba's on-disk cache checks a cached function against its own source file only, so a
cached caller here (or in ``vtgym.envs.step_kernels``) keeps the kernels it was compiled
with after a kernels module is edited in a working copy: delete the package's
``__pycache__/*.nb?`` files after such an edit (an installed release is not affected).
"""

from __future__ import annotations

from numba import njit, types
from numba.experimental import structref
from numba.extending import overload

__all__ = ["ArgBundle", "BundleSlot", "bundle_args", "register_batch_kernels", "run_model",
           "run_model_parallel", "run_bundled", "run_bundled_parallel"]


@structref.register
class ArgBundleType(types.StructRef):
    def preprocess_fields(self, fields):
        return tuple((name, types.unliteral(t)) for name, t in fields)


class ArgBundle(structref.StructRefProxy):
    """One tuple of arguments (``args``) held for compiled code."""

    @property
    def args(self) -> tuple:
        """The tuple as Python sees it (arrays as new views of the same memory; checks)."""
        return _bundle_args_of(self)


structref.define_proxy(ArgBundle, ArgBundleType, ["args"])


@njit(cache=True)
def _bundle_args_of(bundle):
    return bundle.args


@njit(cache=True)
def bundle_args(args):
    """An :class:`ArgBundle` of the tuple ``args`` (compiled once per tuple type, cached)."""
    return ArgBundle(args)


class BundleSlot:
    """Where an owner keeps its bundle. ``get(build, over)`` returns the bundle, building
    it with ``build()`` (the argument tuple) when there is none or when ``over`` (another
    bundle whose arrays the tuple also holds, e.g. the model's under the env's) is not the
    one it was built over; the owner calls :meth:`clear` whenever it rebinds an attribute
    the tuple holds (in practice, on any attribute set but a few named hot ones: a stale
    bundle would compute on arrays the owner no longer uses, a spare rebuild only costs
    ~10 us). Not carried by copies or pickles: they build their own."""

    __slots__ = ("bundle", "over", "builds", "call")

    def __init__(self):
        self.bundle = None
        self.over = None
        self.builds = 0  # how many times it was built (for tests and benchmarks)
        self.call = None  # the owner's note of how it calls this bundle (dropped with it)

    def get(self, build, over=None):
        b = self.bundle
        if b is None or over is not self.over:
            b = self.bundle = bundle_args(build())
            self.over = over
            self.call = None
            self.builds += 1
        return b

    def clear(self) -> None:
        self.bundle = None
        self.over = None
        self.call = None

    def __reduce__(self):  # a copy or a pickle starts empty
        return (BundleSlot, ())


# ------------------------------------------------------------------------ model batch kernels
_BATCH_KERNELS: dict = {}  # BatchState class -> (serial kernel, parallel kernel)


def register_batch_kernels(state_class, serial, parallel) -> None:
    """Make :func:`run_model` run ``serial``/``parallel`` for arguments whose state is a
    ``state_class`` (a kernels module's ``BatchState`` named tuple)."""
    _BATCH_KERNELS[state_class] = (serial, parallel)


def run_model(args, n_steps, decimation, track_every, rec):
    """(compiled code only) The serial batch kernel of the model whose kernel arguments are
    ``args`` = (dt, state, vehicle, geometry_or_contact, track, excitation): ``n_steps``
    steps, every ``decimation``-th recorded into ``rec``, the track's channels on the rows
    of every ``track_every``-th step (0: none)."""
    raise TypeError("run_model is called from compiled code (numba)")


def run_model_parallel(args, n_steps, decimation, track_every, rec):
    """(compiled code only) :func:`run_model` with the runs over threads. A function
    calling it holds a parallel region, and numba starts its threads only for functions
    compiled parallel themselves: call ``numba.get_num_threads()`` (it starts them) before
    such a function's first call in a process, as ``CoupledModel.parallel_for`` does."""
    raise TypeError("run_model_parallel is called from compiled code (numba)")


def _kernels_for(args, which: int):
    kernels = _BATCH_KERNELS.get(getattr(args[1], "instance_class", None))
    return None if kernels is None else kernels[which]


@overload(run_model)
def _run_model(args, n_steps, decimation, track_every, rec):
    kernel = _kernels_for(args, 0)
    if kernel is None:
        return None

    def impl(args, n_steps, decimation, track_every, rec):
        dt, state, vehicle, geometry, track, excitation = args
        kernel(n_steps, decimation, track_every, dt, state, vehicle, geometry, track,
               excitation, rec)

    return impl


@overload(run_model_parallel)
def _run_model_parallel(args, n_steps, decimation, track_every, rec):
    kernel = _kernels_for(args, 1)
    if kernel is None:
        return None

    def impl(args, n_steps, decimation, track_every, rec):
        dt, state, vehicle, geometry, track, excitation = args
        kernel(n_steps, decimation, track_every, dt, state, vehicle, geometry, track,
               excitation, rec)

    return impl


@njit(cache=True)
def run_bundled(bundle, n_steps, decimation, track_every, rec):
    """:func:`run_model` on a model's bundled kernel arguments."""
    run_model(bundle.args, n_steps, decimation, track_every, rec)


@njit(cache=True)
def run_bundled_parallel(bundle, n_steps, decimation, track_every, rec):
    """:func:`run_model_parallel` on a model's bundled kernel arguments."""
    run_model_parallel(bundle.args, n_steps, decimation, track_every, rec)
