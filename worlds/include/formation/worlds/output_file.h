// Opening files for writing without following a planted link: every file
// the program writes (temporary files, lock files) is opened with
// O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC and checked, once open and before any
// byte of it changes, to be a regular file with no other hard link; so a
// symbolic link, a FIFO, a device or a second name of another file at the
// path is refused instead of being written through.
#pragma once

#include <cstdio>
#include <string>

namespace formation {

// Opens `path` for writing (read and write with `read_too`), created with
// mode 0644 if absent, truncated to 0 bytes when `truncate`. Returns the
// descriptor; throws std::runtime_error naming the path and the reason on
// one line ("PATH: is a symbolic link; refusing to write through it").
int OpenFileForWriting(const std::string& path, bool truncate = true, bool read_too = false);
// The same as a stdio stream ("wb").
std::FILE* OpenStreamForWriting(const std::string& path);

}  // namespace formation
