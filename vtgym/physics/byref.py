"""A tuple of arguments handed to a compiled function by reference.

numba passes a function's arguments flattened: every array is seven machine words (its
meminfo, parent, size, item size, data pointer, shape and strides), a tuple of arrays all of
theirs. The vertical force routine takes the run's state, scratch and the track's ~40
arrays, ~390 words, and a call writes them all onto the stack again on every physics step
(the callee may overwrite its stack arguments, so the caller cannot keep them there):
~750 instructions a step before the call, ~580 more before the recorder's. With
:func:`by_reference` the caller stores the tuple once, in its own stack frame, and passes
one pointer; :func:`dereference` in the callee loads it back, and LLVM keeps only the words
the callee uses.

A reference is only valid while the function that made it runs (the tuple lives in that
function's frame), and it counts no references: the arrays must be held by the caller, and
the callee must be compiled without reference counting (``_nrt=False``), which numba would
otherwise apply to the arrays it loads (two atomic operations each per call).
"""

from __future__ import annotations

from numba import types
from numba.core import cgutils
from numba.core.errors import TypingError
from numba.extending import intrinsic

__all__ = ["by_reference", "dereference"]


@intrinsic
def by_reference(typingctx, args):
    """A pointer to a copy of the tuple ``args`` in the calling function's stack frame."""
    if not isinstance(args, types.BaseTuple):
        raise TypingError(f"by_reference takes a tuple, not {args}")

    def codegen(context, builder, signature, llargs):
        model = context.data_model_manager[args]
        slot = cgutils.alloca_once(builder, model.get_data_type())  # in the entry block
        builder.store(model.as_data(builder, llargs[0]), slot)
        return slot

    return types.CPointer(args)(args), codegen


@intrinsic
def dereference(typingctx, ref):
    """The tuple that ``ref`` (from :func:`by_reference`) points to."""
    if not (isinstance(ref, types.CPointer) and isinstance(ref.dtype, types.BaseTuple)):
        raise TypingError(f"dereference takes a by_reference pointer, not {ref}")

    def codegen(context, builder, signature, llargs):
        model = context.data_model_manager[ref.dtype]
        return model.from_data(builder, builder.load(llargs[0]))

    return ref.dtype(ref), codegen
