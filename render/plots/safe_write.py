"""Writing files of a run folder without following a link planted at their
names; shared by the plot scripts beside this file."""
import os
import stat


def open_for_writing(path):
    """PATH for writing, never through a link planted at its name: opened
    with O_NOFOLLOW and checked to be a regular file of one name before it is
    truncated. Raises OSError naming the path."""
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_CLOEXEC, 0o644)
    info = os.fstat(fd)
    if not stat.S_ISREG(info.st_mode) or info.st_nlink > 1:
        os.close(fd)
        raise OSError("%s: not a regular file of one name; refusing to write to it" % path)
    os.set_blocking(fd, True)
    os.ftruncate(fd, 0)
    return os.fdopen(fd, "wb")
