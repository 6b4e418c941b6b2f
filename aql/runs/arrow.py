"""Arrow arrays to and from numpy, built from their buffers, so that a run never imports pandas.

pyarrow imports pandas (0.2-0.4 s) the first time ``pa.array``,
``Array.to_numpy`` or ``pyarrow.dataset`` is used, to check whether its input
is a pandas object. The tables of a sweep hold only numbers, strings, nulls
and lists of numbers, which this module converts itself, with the types
``pa.array`` would infer (a test compares the two); anything else goes to
``pa.array``.
"""

from __future__ import annotations

import numpy as np
import pyarrow as pa

_NONE = type(None)
_INT64 = (-(2**63), 2**63 - 1)


def array(values) -> pa.Array:
    """An Arrow array of a 1-D numpy array, a list of Python scalars (bool, int, float, str,
    None: null) or a list of 1-D numpy arrays (a list column), typed as ``pa.array`` types it."""
    if isinstance(values, np.ndarray):
        if values.ndim == 1 and values.dtype.kind in "biuf":
            return _from_numpy(values)
        values = values.tolist()
    values = list(values)
    if values and all(type(v) is np.ndarray for v in values):
        return _list_array(values)
    kinds = {type(v) for v in values}
    present = kinds - {_NONE}
    if not present:
        return pa.nulls(len(values))
    if present <= {str}:
        return _strings(values)
    if present <= {bool, np.bool_}:
        return _with_nulls(values, np.bool_, False)
    if present <= {int, np.int64} and _fit_int64(values):
        return _with_nulls(values, np.int64, 0)
    if present <= {int, float, np.int64, np.float64} and present & {float, np.float64}:
        return _with_nulls(values, np.float64, 0.0)
    return pa.array(values)


def to_numpy(values) -> np.ndarray:
    """A numeric or boolean Arrow array (or one-column ChunkedArray) without nulls as numpy."""
    if isinstance(values, pa.ChunkedArray):
        values = values.combine_chunks()
    kind = values.type
    if values.null_count or not (pa.types.is_integer(kind) or pa.types.is_floating(kind)
                                 or pa.types.is_boolean(kind)):
        return values.to_numpy(zero_copy_only=False)
    data = values.buffers()[1]
    if pa.types.is_boolean(kind):
        bits = np.unpackbits(np.frombuffer(data, np.uint8), bitorder="little")
        return bits[values.offset:values.offset + len(values)].astype(bool)
    dtype = np.dtype(kind.to_pandas_dtype())
    return np.frombuffer(data, dtype, count=len(values), offset=values.offset * dtype.itemsize)


def list_offsets(values: pa.ListArray) -> np.ndarray:
    """The offsets of a list array without nulls, as int64: list i is values[o[i]:o[i + 1]]."""
    return to_numpy(values.offsets).astype(np.int64)


def list_values(values: pa.ListArray) -> pa.Array:
    """The values of a list array, concatenated (``values.flatten()``, which imports
    pyarrow.compute, 0.05-0.1 s)."""
    offsets = list_offsets(values)
    return values.values.slice(offsets[0], offsets[-1] - offsets[0])


def _from_numpy(values: np.ndarray, valid: np.ndarray | None = None) -> pa.Array:
    values = np.ascontiguousarray(values)
    if values.dtype.kind == "b":
        data = pa.py_buffer(np.packbits(values, bitorder="little"))
        kind = pa.bool_()
    else:
        data = pa.py_buffer(values)
        kind = pa.from_numpy_dtype(values.dtype)
    if valid is None or valid.all():
        return pa.Array.from_buffers(kind, len(values), [None, data], null_count=0)
    bitmap = pa.py_buffer(np.packbits(valid, bitorder="little"))
    return pa.Array.from_buffers(kind, len(values), [bitmap, data],
                                 null_count=int(len(valid) - valid.sum()))


def _with_nulls(values: list, dtype, fill) -> pa.Array:
    valid = np.array([v is not None for v in values], dtype=bool)
    filled = np.array([fill if v is None else v for v in values], dtype=dtype)
    return _from_numpy(filled, valid)


def _fit_int64(values: list) -> bool:
    low, high = _INT64
    return all(v is None or low <= v <= high for v in values)


def _strings(values: list) -> pa.Array:
    encoded = [b"" if v is None else v.encode() for v in values]
    lengths = np.fromiter((len(e) for e in encoded), dtype=np.int64, count=len(encoded))
    offsets = np.concatenate([[0], np.cumsum(lengths)])
    if offsets[-1] >= 2**31:
        return pa.array(values)
    valid = np.array([v is not None for v in values], dtype=bool)
    bitmap = None if valid.all() else pa.py_buffer(np.packbits(valid, bitorder="little"))
    return pa.Array.from_buffers(pa.string(), len(values),
                                 [bitmap, pa.py_buffer(offsets.astype(np.int32)),
                                  pa.py_buffer(b"".join(encoded))],
                                 null_count=int(len(valid) - valid.sum()))


def _list_array(arrays: list[np.ndarray]) -> pa.Array:
    dtypes = {a.dtype for a in arrays}
    if len(dtypes) != 1 or any(a.ndim != 1 for a in arrays) or next(iter(dtypes)).kind not in "biuf":
        return pa.array(arrays)
    lengths = np.fromiter((len(a) for a in arrays), dtype=np.int64, count=len(arrays))
    offsets = np.concatenate([[0], np.cumsum(lengths)])
    if offsets[-1] >= 2**31:
        return pa.array(arrays)
    flat = _from_numpy(np.concatenate(arrays))
    return pa.Array.from_buffers(pa.list_(flat.type), len(arrays),
                                 [None, pa.py_buffer(offsets.astype(np.int32))], children=[flat])


def strings_of_codes(codes: np.ndarray, names) -> pa.Array:
    """The string array ``names[codes]``, built without a Python loop over the rows."""
    encoded = np.array([name.encode() for name in names], dtype=bytes)
    width = max(encoded.itemsize, 1)
    lengths = np.char.str_len(encoded).astype(np.int64)[codes]
    offsets = np.concatenate([[0], np.cumsum(lengths)])
    if offsets[-1] >= 2**31:
        return pa.array(np.array(names, dtype=object)[codes])
    cells = np.frombuffer(encoded.astype(f"S{width}").tobytes(), np.uint8).reshape(-1, width)[codes]
    data = cells[np.arange(width) < lengths[:, None]]
    return pa.Array.from_buffers(pa.string(), len(codes),
                                 [None, pa.py_buffer(offsets.astype(np.int32)), pa.py_buffer(data)],
                                 null_count=0)


def nan_as_null(values: pa.Array) -> pa.Array:
    """A float array with every NaN a null, the nulls it had kept (numpy only, no
    pyarrow.compute): a run's NaN means "none", which every reader takes as missing only as a null."""
    if values.null_count:
        valid_bits = np.unpackbits(np.frombuffer(values.buffers()[0], dtype=np.uint8), bitorder="little")
        valid = valid_bits[values.offset:values.offset + len(values)].astype(bool)
    else:
        valid = np.ones(len(values), dtype=bool)
    data = np.frombuffer(values.buffers()[1], dtype=values.type.to_pandas_dtype())[
        values.offset:values.offset + len(values)]
    nan = np.isnan(data)
    if not nan.any():
        return values
    return _from_numpy(np.where(nan, 0.0, data).astype(data.dtype), valid & ~nan)
