"""Hand-made ``.npy`` and ``.npz`` files for the tests of bounded reads: members of any bytes,
headers that claim more than they hold."""

import io
import zipfile

import numpy as np


def npz_with(path, members: dict[str, bytes], compression=zipfile.ZIP_DEFLATED) -> None:
    """An ``.npz`` of the raw ``.npy`` members ``members`` (name -> bytes), deflated."""
    with zipfile.ZipFile(path, "w", compression) as archive:
        for name, data in members.items():
            archive.writestr(f"{name}.npy", data)


def npy(array: np.ndarray) -> bytes:
    buffer = io.BytesIO()
    np.save(buffer, array)
    return buffer.getvalue()


def npy_claiming(shape: tuple[int, ...], dtype=np.float64) -> bytes:
    """An ``.npy`` whose header declares ``shape`` but which holds a few bytes only."""
    buffer = io.BytesIO()
    header = {"descr": np.dtype(dtype).str, "fortran_order": False, "shape": shape}
    np.lib.format.write_array_header_1_0(buffer, header)
    return buffer.getvalue() + b"\0" * 64
