// Reading untrusted files: regular files only, bounded in size, inside
// allowed folders. Shared by the URDF and mesh loaders.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace formation::internal {

// Throws RobotError "PATH: WHAT ..." unless `path` is a regular file of at
// most max_bytes (a FIFO, a device, a folder: refused without blocking).
void CheckRegularFile(const std::string& path, std::size_t max_bytes, const char* what);

// The whole file, checked as above and read through the same descriptor
// (at most max_bytes, whatever the file turns into meanwhile).
std::string ReadRegularFile(const std::string& path, std::size_t max_bytes, const char* what);

// `path` with symbolic links resolved as far as it exists (lexically normal).
std::string RealPath(const std::string& path);

// True when `path` (links resolved) is one of `folders` or lies below one
// (each folder given with its links resolved).
bool InsideFolders(const std::string& path, const std::vector<std::string>& folders);

// "1.5 MiB" for messages.
std::string Bytes(std::size_t n);

}  // namespace formation::internal
