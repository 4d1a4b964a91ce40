"""Eight float32 lanes as a numba type: the vector unit of the classifier kernel, with no fused multiply-add.

:data:`f32x8` is an LLVM ``<8 x float>`` value that numba functions hold in local variables (so in registers);
the intrinsics load, store, broadcast and multiply-add it. Every lane is one output of its own: the kernel
vectorises across independent outputs and never reorders a sum, so the lanes' results are those of the scalar
loop, bit for bit, whatever the CPU's vector width (LLVM lowers ``<8 x float>`` to one AVX register, two SSE or
NEON registers, or eight scalars). :func:`muladd` is a multiplication and an addition, each rounded (LLVM only
fuses them under fast-math flags, which are never set here).
"""

from __future__ import annotations

from typing import Any

from llvmlite import ir
from numba import types
from numba.extending import intrinsic, models, register_model

#: Lanes of :data:`f32x8`.
LANES = 8
_FLOAT = ir.FloatType()
_VECTOR = ir.VectorType(_FLOAT, LANES)


class F32x8Type(types.Type):  # type: ignore[misc]
    """The numba type of an eight-lane float32 vector."""

    def __init__(self) -> None:
        super().__init__(name="f32x8")


f32x8 = F32x8Type()


@register_model(F32x8Type)
class _F32x8Model(models.PrimitiveModel):  # type: ignore[misc]
    def __init__(self, dmm: Any, fe_type: Any) -> None:
        super().__init__(dmm, fe_type, _VECTOR)  # type: ignore[no-untyped-call]


def _element_pointer(context: Any, builder: Any, array_type: Any, array: Any, index: Any) -> Any:
    data = context.make_array(array_type)(context, builder, array).data
    element = builder.gep(data, [index], inbounds=True, source_etype=_FLOAT)
    return builder.bitcast(element, _VECTOR.as_pointer())


def _load(typingctx: Any, array: Any, index: Any) -> Any:
    """``array[index : index + 8]`` of a C-contiguous 1-D float32 array as one vector (unaligned load)."""
    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        pointer = _element_pointer(context, builder, signature.args[0], args[0], args[1])
        return builder.load(pointer, align=4, typ=_VECTOR)
    return f32x8(array, index), codegen


def _store(typingctx: Any, array: Any, index: Any, vector: Any) -> Any:
    """Writes ``vector`` to ``array[index : index + 8]`` of a C-contiguous 1-D float32 array."""
    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        pointer = _element_pointer(context, builder, signature.args[0], args[0], args[1])
        builder.store(args[2], pointer, align=4)
        return context.get_dummy_value()
    return types.void(array, index, vector), codegen


def _splat(typingctx: Any, value: Any) -> Any:
    """A vector with ``value`` (float32) in every lane."""
    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        one = builder.insert_element(ir.Constant(_VECTOR, ir.Undefined), args[0], ir.Constant(ir.IntType(32), 0))
        zeros = ir.Constant(ir.VectorType(ir.IntType(32), LANES), [0] * LANES)
        return builder.shuffle_vector(one, ir.Constant(_VECTOR, ir.Undefined), zeros)
    return f32x8(types.float32), codegen


def _splat_at(typingctx: Any, array: Any, index: Any) -> Any:
    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        data = context.make_array(signature.args[0])(context, builder, args[0]).data
        value = builder.load(builder.gep(data, [args[1]], inbounds=True, source_etype=_FLOAT), align=4, typ=_FLOAT)
        one = builder.insert_element(ir.Constant(_VECTOR, ir.Undefined), value, ir.Constant(ir.IntType(32), 0))
        zeros = ir.Constant(ir.VectorType(ir.IntType(32), LANES), [0] * LANES)
        return builder.shuffle_vector(one, ir.Constant(_VECTOR, ir.Undefined), zeros)
    return f32x8(array, index), codegen


def _zero_where_not_positive(typingctx: Any, vector: Any, reference: Any) -> Any:
    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        zero = ir.Constant(_VECTOR, [0.0] * LANES)
        positive = builder.fcmp_ordered(">", args[1], zero)
        return builder.select(positive, args[0], zero)
    return f32x8(f32x8, f32x8), codegen


def _relu(typingctx: Any, vector: Any) -> Any:
    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        zero = ir.Constant(_VECTOR, [0.0] * LANES)
        negative = builder.fcmp_ordered("<", args[0], zero)
        return builder.select(negative, zero, args[0])
    return f32x8(f32x8), codegen


def _muladd(typingctx: Any, accumulator: Any, a: Any, b: Any) -> Any:
    """``accumulator + a * b`` per lane: the product rounded to float32, then the sum rounded (no fusion)."""
    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        return builder.fadd(args[0], builder.fmul(args[1], args[2]))
    return f32x8(f32x8, f32x8, f32x8), codegen


#: ``load(array, index)``: ``array[index : index + 8]`` of a C-contiguous 1-D float32 array as one vector.
load: Any = intrinsic(_load)
#: ``store(array, index, vector)``: writes the vector to ``array[index : index + 8]``.
store: Any = intrinsic(_store)
#: ``splat(value)``: a vector with the float32 ``value`` in every lane.
splat: Any = intrinsic(_splat)
#: ``splat_at(array, index)``: a vector with ``array[index]`` (1-D float32) in every lane.
splat_at: Any = intrinsic(_splat_at)
#: ``relu(vector)``: each lane ``0 if x < 0 else x`` (as the scalar rule: -0.0 and NaN are kept).
relu: Any = intrinsic(_relu)
#: ``zero_where_not_positive(vector, reference)``: each lane of ``vector``, or 0 where ``reference``'s lane is not
#: above 0 (the ReLU derivative's mask; NaN counts as not positive).
zero_where_not_positive: Any = intrinsic(_zero_where_not_positive)
#: ``muladd(accumulator, a, b)``: ``accumulator + a * b`` per lane, two roundings (no fusion).
muladd: Any = intrinsic(_muladd)
