"""The exceptions voxpack raises.

Each carries the one-line message the command line prints for the same
error (its hints in Python's words: ``out=`` for ``--out``,
``voxpack.resume(...)`` for ``voxpack resume``), and two attributes:
``path`` (the file or folder at fault, or None) and ``key`` (the scene key
or setting at fault, or None).
"""


class VoxpackError(Exception):
    """Any error voxpack reports; the base of the classes below."""

    path = None
    key = None


class SceneError(VoxpackError, ValueError):
    """The scene is not valid TOML, has an unknown key, or a value outside
    what its key allows."""


class SettingError(VoxpackError, ValueError):
    """An argument (``threads``, ...) has a value outside what it allows."""


class RunFolderError(VoxpackError):
    """A run folder cannot be used: it holds another run, is locked by
    another process, is not a folder, or a checkpoint could not be
    written."""


class CorruptFileError(RunFolderError):
    """A file of a run folder is truncated, damaged, edited or not of this
    run."""


class TooLargeError(VoxpackError):
    """The box, the particle table or an array does not fit the memory or
    the disk it would live on."""


class FileError(VoxpackError, OSError):
    """A file could not be read, written or created."""
