"""Rewriting a zip file member by member, to make the files a loader must refuse."""

import zipfile


def rezipped(path, change) -> None:
    """Rewrite the zip ``path`` with ``change(name, data) -> (data, compression)`` per member."""
    with zipfile.ZipFile(path) as archive:
        members = {name: archive.read(name) for name in archive.namelist()}
    with zipfile.ZipFile(path, "w") as archive:
        for name, data in members.items():
            data, compression = change(name, data)
            archive.writestr(name, data, compress_type=compression)
